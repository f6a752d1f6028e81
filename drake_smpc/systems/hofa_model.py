"""HOFA nominal model, the MPC's predictive model (docs/method.md §2, eqs 6–8).

The arm closed by the high-order fully actuated (HOFA) controller is the
linear second-order system q̄̈ + A1 q̄̇ + A0 q̄ = τ̄ (6), in state-space form
x̄̇ = Ā x̄ + B̄ τ̄ (7) with x̄ = [q̄; q̄̇], Ā = [0 I; −A0 −A1], B̄ = [0; I].
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.framework import Context
from pydrake.systems.primitives import LinearSystem

from drake_smpc.errors import ConfigError
from drake_smpc.systems.leaf_systems import (
    LeafSystemWithoutContinuousState,
    first_tick,
)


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

    Drake's ``DiscreteTimeApproximation`` of the linear system: one matrix
    exponential of the augmented matrix [[Ā, B̄], [0, 0]]·Δ.
    """
    states, inputs = b_bar.shape
    continuous = LinearSystem(
        a_bar, b_bar, np.zeros((0, states)), np.zeros((0, inputs))
    )
    discrete = DiscreteTimeApproximation(continuous, interval_s)
    return discrete.A(), discrete.B()


class HofaNominalModel(LinearSystem):
    """The nominal arm q̄̈ + A1 q̄̇ + A0 q̄ = τ̄ (docs/method.md eq 6), as
    Drake's ``LinearSystem`` (evaluated in C++) with C = I, D = 0.

    Inputs:
        u0: τ̄, the HOFA virtual input, size n [rad/s²]
            (``get_input_port(0)``; the SM-ATMPC block names it
            ``nominal_input`` where it exports it).
        estimated_state: the measured [q; q̇], size 2n, read only at
            initialization (no feedthrough); optional.
    Outputs:
        y0: x̄ = [q̄; q̄̇], size 2n [rad, rad/s] (``get_output_port()``;
            exported as ``nominal_state``).
    State:
        continuous x̄ = [q̄; q̄̇], size 2n. An initialization event sets
        x̄(0) = x(0) from ``estimated_state`` when it is connected
        (docs/method.md §4.1); ``set_initial_state`` sets it by hand.
    """

    def __init__(self, a0: np.ndarray, a1: np.ndarray) -> None:
        a0 = np.asarray(a0, dtype=float)
        a1 = np.asarray(a1, dtype=float)
        if a0.shape != a1.shape or a0.ndim != 1:
            raise ConfigError(
                f"a0 and a1 must be vectors of one size, got "
                f"{a0.shape} and {a1.shape}"
            )
        a_bar, b_bar = hofa_state_space(a0, a1)
        states, inputs = b_bar.shape
        super().__init__(
            a_bar, b_bar, np.eye(states), np.zeros((states, inputs))
        )
        self._a0, self._a1 = a0, a1
        self._num_joints = inputs
        self._estimated_state_port = self.DeclareVectorInputPort(
            "estimated_state", states
        )
        self.DeclareInitializationUnrestrictedUpdateEvent(
            self._start_at_measured_state
        )

    @property
    def num_joints(self) -> int:
        return self._num_joints

    def get_input_port(self, port_index: int = 0):
        """The port ``port_index``; without one, τ̄ (``u0``), as before the
        model had its ``estimated_state`` input."""
        return super().get_input_port(port_index)

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """Ā and B̄ of eq (7)."""
        return hofa_state_space(self._a0, self._a1)

    def _start_at_measured_state(self, context: Context, state) -> None:
        """x̄(0) = the measured x(0) (nothing if it is not connected)."""
        if self._estimated_state_port.HasValue(context):
            state.get_mutable_continuous_state().SetFromVector(
                self._estimated_state_port.Eval(context)
            )

    def set_initial_state(
        self, context: Context, nominal_state: np.ndarray
    ) -> None:
        """Sets x̄ in this system's context."""
        context.SetContinuousState(np.asarray(nominal_state, dtype=float))


class SampledHofaModel(LeafSystemWithoutContinuousState):
    """The HOFA nominal model (6)–(7) at the servo period T, by its exact
    ZOH discretisation x̄_(k+1) = Φ x̄_k + Γ τ̄_k (``zero_order_hold``): for
    a τ̄ held over each period it equals ``HofaNominalModel`` at the ticks.

    Why not Drake's discrete ``LinearSystem``: its update also runs at
    t = 0, which would advance x̄(0) by a period before the first one;
    here the update at t = 0 does nothing. And the MPC, whose update at t_k
    Drake evaluates before this model's, reads x̄(t_k) from
    ``state_at_tick`` (Φ x̄ + Γ τ̄ of the period ending at t_k), not the
    value held since t_(k−1).

    Inputs:
        u0: τ̄, size n [rad/s²] (``get_input_port(0)``).
        estimated_state: the measured [q; q̇], size 2n, read only at
            initialization (no feedthrough); optional.
    Outputs:
        y0: x̄(t_k) = [q̄; q̄̇] held over [t_k, t_(k+1)), size 2n
            (``get_output_port()``; exported as ``nominal_state``).
        state_at_tick: Φ x̄ + Γ τ̄, size 2n: at a tick, before the update,
            the x̄ that the update is about to write (the MPC's input);
            x̄(0) itself before the first update (t < T).
    State:
        discrete x̄, size 2n; x̄(0) = x(0) from ``estimated_state`` (a
        discrete initialization event, after the servo sensor's sample).
    """

    def __init__(self, a0: np.ndarray, a1: np.ndarray, period_s: float) -> None:
        super().__init__()
        a0 = np.asarray(a0, dtype=float)
        a1 = np.asarray(a1, dtype=float)
        self._a0, self._a1 = a0, a1
        self._num_joints = n = len(a0)
        self._period = period_s
        self._transition, self._input_map = zero_order_hold(
            *hofa_state_space(a0, a1), period_s
        )
        self._input_port = self.DeclareVectorInputPort("u0", n)
        self._estimated_state_port = self.DeclareVectorInputPort(
            "estimated_state", 2 * n
        )
        self._state_index = self.DeclareDiscreteState(2 * n)
        self.DeclareStateOutputPort("y0", self._state_index)
        self.DeclareVectorOutputPort(
            "state_at_tick",
            2 * n,
            self._calc_state_at_tick,
            prerequisites_of_calc={
                self.time_ticket(),
                self.xd_ticket(),
                self._input_port.ticket(),
            },
        )
        self.DeclareInitializationDiscreteUpdateEvent(
            self._start_at_measured_state
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period_s, offset_sec=0.0, update=self._advance
        )

    @property
    def num_joints(self) -> int:
        return self._num_joints

    def get_output_port(self, port_index: int = 0):
        """The port ``port_index``; without one, x̄ (``y0``), as
        ``HofaNominalModel``'s."""
        return super().get_output_port(port_index)

    def get_input_port(self, port_index: int = 0):
        """The port ``port_index``; without one, τ̄ (``u0``)."""
        return super().get_input_port(port_index)

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """Ā and B̄ of eq (7) (the continuous model this one samples)."""
        return hofa_state_space(self._a0, self._a1)

    def _next(self, context: Context) -> np.ndarray:
        state = context.get_discrete_state(self._state_index).value()
        nominal_input = self._input_port.Eval(context)
        return self._transition @ state + self._input_map @ nominal_input

    def _calc_state_at_tick(self, context: Context, output) -> None:
        if first_tick(context, self._period):
            output.SetFromVector(
                context.get_discrete_state(self._state_index).value()
            )
            return
        output.SetFromVector(self._next(context))

    def _advance(self, context: Context, discrete_state) -> None:
        if first_tick(context, self._period):
            return  # x̄(0) stands until the first period has passed
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            self._next(context)
        )

    def _start_at_measured_state(self, context: Context, discrete_state):
        if self._estimated_state_port.HasValue(context):
            discrete_state.get_mutable_vector(
                self._state_index
            ).SetFromVector(self._estimated_state_port.Eval(context))

    def set_initial_state(
        self, context: Context, nominal_state: np.ndarray
    ) -> None:
        """Sets x̄ in this system's context."""
        context.SetDiscreteState(
            self._state_index, np.asarray(nominal_state, dtype=float)
        )
