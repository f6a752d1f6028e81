"""Baselines: each runs through the common builder; the paper's ordering."""

import numpy as np
import pytest

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.registry import controller_names
from drake_smpc.config.loading import load_controller_params, load_scenario
from drake_smpc.systems.baselines.annc import annc_centers
from drake_smpc.systems.baselines.pd import PdController

PAPER_BASELINES = ("pd", "annc", "cmpc", "cmpc-2", "cmpc-3")
ALL_CONTROLLERS = ("sm-atmpc", *PAPER_BASELINES, "computed-torque")


def test_every_controller_is_registered():
    assert tuple(controller_names()) == (
        ALL_CONTROLLERS
    )


@pytest.mark.parametrize("controller", ALL_CONTROLLERS)
def test_controller_runs_through_the_common_builder(
    controller, short_nominal_run
):
    result = short_nominal_run(controller)
    torque = result.logs["actuation"]
    assert torque.shape == (3, len(result.logs["time"]))
    assert np.all(np.isfinite(torque))
    assert np.any(torque != 0.0)
    assert result.metrics["controller"] == controller
    has_mpc = controller in ("sm-atmpc", "cmpc", "cmpc-2", "cmpc-3")
    assert (result.metrics["mpc_solve_time_s"] is None) == (not has_mpc)
    assert (result.metrics["tube_violation_fraction"] is None) == (not has_mpc)


def test_unknown_controller_is_rejected_at_build_time():
    with pytest.raises(ValueError, match="unknown controller 'lqr'"):
        build_closed_loop(
            load_scenario("nominal"),
            load_controller_params(),
            controller="lqr",
        )


def test_pd_torque_is_the_printed_law():
    params = load_controller_params().pd
    effort = np.array([150.0, 80.0, 40.0])
    pd = PdController(params, effort)
    context = pd.CreateDefaultContext()
    state = np.array([0.4, 0.1, -0.3, 0.2, -0.1, 0.05])
    desired = np.array([0.5, 0.0, -0.2, 0.1, 0.1, 0.0])
    pd.GetInputPort("estimated_state").FixValue(context, state)
    pd.GetInputPort("desired_state").FixValue(context, desired)
    torque = pd.GetOutputPort("actuation").Eval(context)
    z1 = desired[:3] - state[:3]
    k1 = 2.0 * (1.0 + 3.0 * np.exp(-5.0 * np.linalg.norm(z1)))
    z2 = desired[3:] + k1 * z1 - state[3:]
    expected = (
        np.array([25.0, 10.0, 18.0]) * z2
        - z1
        + np.array([18.0, 8.0, 10.0]) * state[3:]
    )
    np.testing.assert_allclose(torque, expected)


def test_annc_has_the_64_fixed_centers():
    centers = annc_centers(3)
    assert centers.shape == (64, 12)
    assert len({tuple(c) for c in centers}) == 64
    np.testing.assert_array_equal(np.abs(centers[:, :3]), 1.0)
    np.testing.assert_array_equal(centers[:, 3:6], 0.0)
    np.testing.assert_array_equal(np.abs(centers[:, 6:9]), 1.0)
    np.testing.assert_array_equal(centers[:, 9:], 0.0)


def _metrics(scenario_run, controller):
    return scenario_run("nominal", controller).metrics


@pytest.mark.parametrize("baseline", PAPER_BASELINES)
def test_sm_atmpc_is_most_precise_and_fastest(scenario_run, baseline):
    ours = _metrics(scenario_run, "sm-atmpc")
    theirs = _metrics(scenario_run, baseline)
    assert np.all(np.array(ours["rmse_steady_rad"]) < theirs["rmse_steady_rad"])
    assert np.all(
        np.array(ours["settling_time_s"]) <= theirs["settling_time_s"]
    )


def test_cmpc_variants_order_as_in_the_paper(scenario_run):
    cmpc = np.array(_metrics(scenario_run, "cmpc")["rmse_steady_rad"])
    larger_input_weight = np.array(
        _metrics(scenario_run, "cmpc-2")["rmse_steady_rad"]
    )
    longer_horizon = np.array(
        _metrics(scenario_run, "cmpc-3")["rmse_steady_rad"]
    )
    assert np.all(larger_input_weight > cmpc)
    assert np.all(longer_horizon < cmpc)


def test_longer_horizon_means_a_bigger_qp(scenario_run):
    # The per-solve time is measured by `drake-smpc compare` (not asserted
    # here: timing is no pass/fail test); its cause, the problem size, is.
    short = scenario_run("nominal", "cmpc").closed_loop.mpc.qp
    long = scenario_run("nominal", "cmpc-3").closed_loop.mpc.qp
    assert (short.num_steps, long.num_steps) == (5, 8)
    assert long.num_inputs > short.num_inputs
    assert long.prediction_forced.shape[0] > short.prediction_forced.shape[0]


def test_pd_keeps_a_clear_steady_state_error(scenario_run):
    pd = _metrics(scenario_run, "pd")
    ours = _metrics(scenario_run, "sm-atmpc")
    assert max(pd["max_abs_error_steady_rad"]) > 0.05
    assert np.all(
        np.array(pd["rmse_steady_rad"]) > 10 * np.array(ours["rmse_steady_rad"])
    )


def test_node_counts(scenario_run):
    assert _metrics(scenario_run, "annc")["nn_nodes"] == {"f": 64, "b": None}
    assert _metrics(scenario_run, "sm-atmpc")["nn_nodes"]["f"] <= 32


# The paper's Fig. 6 claim, in numbers.
def test_reference_change_torques_vary_less_than_anncs(scenario_run):
    ours = scenario_run("reference-change", "sm-atmpc").metrics
    theirs = scenario_run("reference-change", "annc").metrics
    assert np.all(
        np.array(ours["torque_total_variation_nm"])
        < theirs["torque_total_variation_nm"]
    )


def test_reference_change_settles_no_later_than_annc(scenario_run):
    ours = scenario_run("reference-change", "sm-atmpc").metrics
    theirs = scenario_run("reference-change", "annc").metrics
    assert np.all(
        np.array(ours["settling_time_s"]) <= theirs["settling_time_s"]
    )
