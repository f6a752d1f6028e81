"""The full 7-joint arm: the controller is generic in n."""

import numpy as np

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario


def test_seven_joint_arm_settles_and_keeps_limits_and_tube():
    scenario = load_scenario("seven-joint")
    result = simulate(scenario, duration_s=2.5)
    logs, metrics = result.logs, result.metrics
    assert logs["q"].shape[0] == 7
    after = logs["time"] >= 2.0
    error = np.abs(logs["q"] - logs["q_d"])[:, after]
    assert error.max() <= 0.01, error.max(axis=1)
    assert metrics["max_position_violation_rad"] == 0.0
    assert metrics["max_velocity_violation_rad_s"] == 0.0
    assert np.all(np.abs(logs["deviation"]) < logs["tube_radius"][None, :])
    assert metrics["tube_violation_fraction"] == 0.0
    assert metrics["mpc_failures"] == 0
    assert result.closed_loop.mpc.qp.num_inputs == 7 * 5
