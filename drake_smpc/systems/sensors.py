"""Measurement model of the joint encoders (docs/method.md §8, robustness
test 2).
"""

from __future__ import annotations

from pydrake.systems.framework import Context

from drake_smpc.systems.checks import require_finite
from drake_smpc.systems.leaf_systems import LeafSystemWithoutContinuousState


class NoisyPositionSensor(LeafSystemWithoutContinuousState):
    """q_meas = q ⊙ (1 + relative ξ); the velocity is passed through.

    Inputs:
        state: true x = [q; q̇], size 2n [rad, rad/s].
        uniform_sample: ξ' ~ U(0, 1) per joint (Drake ``RandomSource``),
            size n; ξ = 2ξ' − 1.
    Outputs:
        measured_state: [q_meas; q̇], size 2n.
    """

    def __init__(self, num_joints: int, relative: float) -> None:
        super().__init__()
        self._num_joints = num_joints
        self._relative = float(relative)
        self._state_port = self.DeclareVectorInputPort("state", 2 * num_joints)
        self._sample_port = self.DeclareVectorInputPort(
            "uniform_sample", num_joints
        )
        self.DeclareVectorOutputPort(
            "measured_state",
            2 * num_joints,
            self._calc_measured_state,
            prerequisites_of_calc={
                self._state_port.ticket(),
                self._sample_port.ticket(),
            },
        )

    def _calc_measured_state(self, context: Context, output) -> None:
        state = require_finite(
            self._state_port.Eval(context), "state", "position_sensor"
        ).copy()
        noise = 2.0 * self._sample_port.Eval(context) - 1.0
        state[: self._num_joints] *= 1.0 + self._relative * noise
        output.SetFromVector(state)
