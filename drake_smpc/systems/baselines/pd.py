"""The PD baseline."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context

from drake_smpc.config.params import ControllerParams, PdParams
from drake_smpc.systems.checks import require_finite
from drake_smpc.systems.contract import ControllerEntry, ControllerSetting
from drake_smpc.systems.leaf_systems import LeafSystemWithoutContinuousState


class PdController(LeafSystemWithoutContinuousState):
    """Backstepping-style PD (docs/method.md §7.1, gains as printed).

    z1 = q_d − q, α1 = q̇_d + K1 z1, z2 = α1 − q̇, K1 = k1 K1f I with
    k1 = 1 + 3 e^{−5‖z1‖}; τ = Kp z2 − z1 + Kq q̇, saturated at the effort
    limits.

    Inputs:
        estimated_state: measured [q; q̇], size 2n [rad, rad/s].
        desired_state: [q_d; q̇_d], size 2n.
    Outputs:
        actuation: τ, size n [N·m].
    """

    def __init__(self, params: PdParams, effort_limit_nm: np.ndarray) -> None:
        super().__init__()
        n = len(effort_limit_nm)
        self._num_joints = n
        self._params = params
        self._kp = np.asarray(params.kp, dtype=float)
        self._kq = np.asarray(params.kq, dtype=float)
        self._effort_limit = np.asarray(effort_limit_nm, dtype=float)
        self._estimated_state_port = self.DeclareVectorInputPort(
            "estimated_state", 2 * n
        )
        self._desired_state_port = self.DeclareVectorInputPort(
            "desired_state", 2 * n
        )
        self.DeclareVectorOutputPort(
            "actuation",
            n,
            self._calc_actuation,
            prerequisites_of_calc={
                self._estimated_state_port.ticket(),
                self._desired_state_port.ticket(),
            },
        )

    def _calc_actuation(self, context: Context, output) -> None:
        n, params = self._num_joints, self._params
        state = require_finite(
            self._estimated_state_port.Eval(context),
            "estimated_state",
            "pd_controller",
        )
        desired = require_finite(
            self._desired_state_port.Eval(context),
            "desired_state",
            "pd_controller",
        )
        z1 = desired[:n] - state[:n]
        gain = params.k1_base * (
            1.0
            + params.k1_boost
            * np.exp(-params.k1_boost_rate * np.linalg.norm(z1))
        )
        alpha1 = desired[n:] + gain * z1
        z2 = alpha1 - state[n:]
        torque = (
            self._kp * z2
            + params.position_error_sign * z1
            + self._kq * state[n:]
        )
        output.SetFromVector(
            np.clip(torque, -self._effort_limit, self._effort_limit)
        )


def build_pd(setting: ControllerSetting) -> PdController:
    """PD baseline (docs/method.md §7.1)."""
    return PdController(setting.params.pd, setting.limits.effort_nm)


def _validate_pd(params: ControllerParams, num_joints: int) -> None:
    params.pd.validate(num_joints)


PD_ENTRY = ControllerEntry(
    "pd",
    build_pd,
    label="PD",
    summary="PD baseline",
    validate=_validate_pd,
    sections=("pd",),
)
