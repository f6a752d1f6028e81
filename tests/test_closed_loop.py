"""SM-ATMPC closed loop on the 3-joint arm (issue #2 acceptance)."""

import numpy as np
import pytest

from drake_smpc.config.loading import load_scenario

TOLERANCE_RAD = 0.01


def _assert_settles_and_stays(result, by_s, tolerance=TOLERANCE_RAD):
    logs = result.logs
    after = logs["time"] >= by_s
    error = np.abs(logs["q"] - logs["q_d"])[:, after]
    assert error.max() <= tolerance, (
        f"max |e| after {by_s} s is {error.max(axis=1)}"
    )
    assert all(t <= by_s for t in result.metrics["settling_time_s"])


def _assert_limits_and_tube(result):
    metrics = result.metrics
    scenario = load_scenario(metrics["scenario"])
    logs = result.logs
    position_limit = np.asarray(scenario.constraints.position_rad)[:, None]
    velocity_limit = np.asarray(scenario.constraints.velocity_rad_s)[:, None]
    assert np.all(np.abs(logs["q"]) <= position_limit)
    assert np.all(np.abs(logs["v"]) <= velocity_limit)
    assert metrics["max_position_violation_rad"] == 0.0
    assert metrics["max_velocity_violation_rad_s"] == 0.0
    # Strictly inside the tube, and never clipped by the artanh guard.
    assert np.all(np.abs(logs["deviation"]) < logs["tube_radius"][None, :])
    assert not np.any(logs["tube_clipped"])
    assert metrics["tube_violation_fraction"] == 0.0


def test_nominal_scenario_settles_by_1_2_seconds(scenario_run):
    result = scenario_run("nominal")
    assert result.metrics["duration_s"] == 10.0
    _assert_settles_and_stays(result, by_s=1.2)
    _assert_limits_and_tube(result)
    assert result.metrics["mpc_failures"] == 0
    assert np.all(result.logs["mpc_success"][1:] == 1.0)
    # The F̂ network grew from its 8 initial nodes, within capacity.
    assert 8 < result.metrics["nn_nodes"]["f"] <= 40
    assert result.metrics["nn_nodes"]["b"] >= 2


def test_nominal_follows_the_reference_closely_in_steady_state(scenario_run):
    metrics = scenario_run("nominal").metrics
    # docs/method.md §11 prototype: 1.4e-3 / 6.9e-4 / 1.5e-4 rad for t ≥ 3 s.
    assert max(metrics["rmse_steady_rad"]) <= 1e-3


def test_torque_stays_within_effort_limits(scenario_run):
    result = scenario_run("nominal")
    effort = result.closed_loop.limits.effort_nm[:, None]
    assert np.all(np.isfinite(result.logs["actuation"]))
    assert np.all(np.abs(result.logs["actuation"]) <= effort)


@pytest.mark.parametrize(
    "name, steady_max_rad", [("disturbance", 0.01), ("noise", 0.02)]
)
def test_robustness_scenarios(scenario_run, name, steady_max_rad):
    result = scenario_run(name)
    _assert_settles_and_stays(result, by_s=2.5, tolerance=TOLERANCE_RAD)
    assert max(result.metrics["max_abs_error_steady_rad"]) <= steady_max_rad
    _assert_limits_and_tube(result)
    assert result.metrics["mpc_failures"] == 0


def test_disturbance_and_noise_are_really_applied(scenario_run):
    nominal = scenario_run("nominal").logs["actuation"]
    disturbed = scenario_run("disturbance").logs["actuation"]
    # The controller had to fight something: torques differ visibly.
    assert np.abs(disturbed - nominal).max() > 0.5


def test_without_gravity_compensation_the_loop_stays_bounded(scenario_run):
    result = scenario_run("no-gravity-compensation")
    metrics = result.metrics
    assert np.all(np.isfinite(result.logs["q"]))
    assert max(metrics["max_abs_error_steady_rad"]) < 0.1
    assert metrics["max_position_violation_rad"] == 0.0
    assert metrics["tube_violation_fraction"] == 0.0
    assert metrics["mpc_failures"] == 0


def test_without_gravity_compensation_the_velocity_limit_holds(
    scenario_run,
):
    # Fixed by the prediction-error adaptation (v1 broke the limit by
    # 0.092 rad/s: reconstruction-v1.yaml).
    metrics = scenario_run("no-gravity-compensation").metrics
    assert metrics["max_velocity_violation_rad_s"] == 0.0
    assert metrics["max_position_violation_rad"] == 0.0
    assert max(metrics["settling_time_s"]) <= 2.5


def test_payload_settles_by_two_seconds(scenario_run):
    _assert_settles_and_stays(scenario_run("payload"), by_s=2.0)


def test_payload_keeps_limits_and_tube(scenario_run):
    _assert_limits_and_tube(scenario_run("payload"))


def _random_signals(controller):
    """The disturbance and noise sources' first samples in a fresh
    context of a scenario with both, for ``controller``."""
    from drake_smpc.closed_loop.diagram import build_closed_loop
    from drake_smpc.config.loading import controller_params_for

    scenario = load_scenario("disturbance")
    scenario.observation_noise.relative = 0.02
    closed_loop = build_closed_loop(
        scenario, controller_params_for(scenario), controller=controller
    )
    context = closed_loop.create_context()
    samples = {}
    for name in ("disturbance_source", "observation_noise_source"):
        source = closed_loop.diagram.GetSubsystemByName(name)
        samples[name] = source.get_output_port().Eval(
            source.GetMyContextFromRoot(context)
        )
    return samples


def test_every_controller_meets_the_same_disturbance_and_noise():
    """The sources are seeded from the scenario's seed alone: a controller
    that draws random numbers of its own (the SM-ATMPC block's
    LinearSystem does) does not change their realization."""
    reference = _random_signals("pd")
    for controller in ("sm-atmpc", "cmpc", "annc", "computed-torque"):
        samples = _random_signals(controller)
        for name, values in reference.items():
            np.testing.assert_array_equal(samples[name], values, err_msg=name)
