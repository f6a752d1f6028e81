"""HOFA nominal model, the MPC's predictive model (docs/method.md §2, eqs 6–8).

The arm closed by the high-order fully actuated (HOFA) controller is the
linear second-order system q̄̈ + A1 q̄̇ + A0 q̄ = τ̄ (6), in state-space form
x̄̇ = Ā x̄ + B̄ τ̄ (7) with x̄ = [q̄; q̄̇], Ā = [0 I; −A0 −A1], B̄ = [0; I].
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, LeafSystem
from scipy.linalg import expm

from drake_smpc.checks import require_finite
from drake_smpc.errors import ConfigError


def hofa_state_space(
    a0: np.ndarray, a1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Ā, B̄ of eq (7) for diagonal A0 = diag(a0), A1 = diag(a1)."""
    n = len(a0)
    eye = np.eye(n)
    a_bar = np.block([[np.zeros((n, n)), eye], [-np.diag(a0), -np.diag(a1)]])
    b_bar = np.vstack([np.zeros((n, n)), eye])
    return a_bar, b_bar


def zero_order_hold(
    a_bar: np.ndarray, b_bar: np.ndarray, interval_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretisation: Φ = e^{ĀΔ}, Γ = ∫₀^Δ e^{Ās} ds B̄.

    One matrix exponential of the augmented matrix [[Ā, B̄], [0, 0]]·Δ.
    """
    states, inputs = b_bar.shape
    augmented = np.zeros((states + inputs, states + inputs))
    augmented[:states, :states] = a_bar
    augmented[:states, states:] = b_bar
    exponential = expm(augmented * interval_s)
    return exponential[:states, :states], exponential[:states, states:]


class HofaNominalModel(LeafSystem):
    """The nominal arm q̄̈ + A1 q̄̇ + A0 q̄ = τ̄ (docs/method.md eq 6).

    Inputs:
        nominal_input: τ̄, the HOFA virtual input, size n [rad/s²].
    Outputs:
        nominal_state: x̄ = [q̄; q̄̇], size 2n [rad, rad/s].
    State:
        continuous x̄ = [q̄; q̄̇], size 2n. Set it to the arm's initial state
        (x̄(0) = x(0), docs/method.md §4.1) with ``set_initial_state``.
    """

    def __init__(self, a0: np.ndarray, a1: np.ndarray) -> None:
        super().__init__()
        self._a0 = np.asarray(a0, dtype=float)
        self._a1 = np.asarray(a1, dtype=float)
        if self._a0.shape != self._a1.shape or self._a0.ndim != 1:
            raise ConfigError(
                f"a0 and a1 must be vectors of one size, got "
                f"{self._a0.shape} and {self._a1.shape}"
            )
        self._num_joints = len(self._a0)
        self._nominal_input_port = self.DeclareVectorInputPort(
            "nominal_input", self._num_joints
        )
        state_index = self.DeclareContinuousState(
            self._num_joints, self._num_joints, 0
        )
        self.DeclareStateOutputPort("nominal_state", state_index)

    @property
    def num_joints(self) -> int:
        return self._num_joints

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """Ā and B̄ of eq (7)."""
        return hofa_state_space(self._a0, self._a1)

    def set_initial_state(
        self, context: Context, nominal_state: np.ndarray
    ) -> None:
        """Sets x̄ in this system's context."""
        context.SetContinuousState(np.asarray(nominal_state, dtype=float))

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        state = context.get_continuous_state_vector().CopyToVector()
        positions = state[: self._num_joints]
        velocities = state[self._num_joints :]
        nominal_input = require_finite(
            self._nominal_input_port.Eval(context),
            "nominal_input",
            "hofa_nominal_model",
        )
        acceleration = (
            nominal_input - self._a1 * velocities - self._a0 * positions
        )
        derivatives.get_mutable_vector().SetFromVector(
            np.concatenate([velocities, acceleration])
        )
