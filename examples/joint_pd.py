"""A joint-space PD controller as a drake_smpc plugin.

Importing this module registers the controller "joint-pd"; then

    drake-smpc simulate --plugin joint_pd --controller joint-pd --out out/pd
    drake-smpc compare --plugin joint_pd --controllers sm-atmpc,joint-pd ...
    drake-smpc sweep --plugin joint_pd --controller joint-pd --runs 2 ...

(with this folder on PYTHONPATH), or ``import joint_pd`` in Python and pass
``controller="joint-pd"`` to ``simulate``.
"""

import numpy as np
from pydrake.systems.framework import Context, LeafSystem

from drake_smpc import ControllerSetting, register_controller


class JointPd(LeafSystem):
    """τ = Kp (q_d − q) + Kd (q̇_d − q̇), saturated at the effort limits.

    Inputs:
        estimated_state: measured [q; q̇], size 2n [rad, rad/s].
        desired_state: [q_d; q̇_d], size 2n.
    Outputs:
        actuation: τ, size n [N·m].
    """

    def __init__(
        self, kp: np.ndarray, kd: np.ndarray, effort_limit_nm: np.ndarray
    ) -> None:
        super().__init__()
        n = len(effort_limit_nm)
        self._kp, self._kd, self._limit = kp, kd, effort_limit_nm
        self._state = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._desired = self.DeclareVectorInputPort("desired_state", 2 * n)
        self.DeclareVectorOutputPort(
            "actuation",
            n,
            self._calc_actuation,
            prerequisites_of_calc={
                self._state.ticket(),
                self._desired.ticket(),
            },
        )

    def _calc_actuation(self, context: Context, output) -> None:
        n = len(self._limit)
        error = self._desired.Eval(context) - self._state.Eval(context)
        torque = self._kp * error[:n] + self._kd * error[n:]
        output.SetFromVector(np.clip(torque, -self._limit, self._limit))


def build_joint_pd(setting: ControllerSetting) -> JointPd:
    """Gains for ~15 rad/s on the shoulder's ~2 kg·m² (the firmware feeds
    gravity forward)."""
    n = setting.num_joints
    return JointPd(
        kp=np.full(n, 400.0),
        kd=np.full(n, 40.0),
        effort_limit_nm=setting.limits.effort_nm,
    )


register_controller(
    "joint-pd", build_joint_pd, summary="example plugin: joint-space PD"
)
