"""Building the diagram the way a Drake user would."""

import gc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.config.loading import load_controller_params, load_scenario

EXPECTED_SYSTEMS = {
    "plant",
    "scene_graph",
    "sm_atmpc",
    "desired_trajectory",
    "actuation_sum",
    "firmware_gravity_model",
    "firmware_gravity_compensation",
    "state_logger",
    "actuation_logger",
    "deviation_logger",
    "tube_radius_logger",
    "node_counts_logger",
    "solver_statistics_logger",
}
INSIDE_SM_ATMPC = (
    "hofa_nominal_model",
    "sliding_mode_mpc",
    "auxiliary_controller",
)


def test_user_can_build_simulate_and_draw_the_diagram():
    closed_loop = build_closed_loop(
        load_scenario("nominal"), load_controller_params()
    )
    gc.collect()  # the trajectory clones must outlive Python's references
    simulator = Simulator(closed_loop.diagram, closed_loop.create_context())
    simulator.AdvanceTo(0.2)
    context = simulator.get_context()
    plant_context = closed_loop.plant.GetMyContextFromRoot(context)
    state = closed_loop.plant.GetPositionsAndVelocities(plant_context)
    assert np.all(np.isfinite(state))
    names = {system.get_name() for system in closed_loop.diagram.GetSystems()}
    assert EXPECTED_SYSTEMS <= names
    inside = {s.get_name() for s in closed_loop.controller_system.GetSystems()}
    assert set(INSIDE_SM_ATMPC) == inside
    outline = closed_loop.diagram.GetGraphvizString(max_depth=1)
    detail = closed_loop.diagram.GetGraphvizString(max_depth=2)
    for name in INSIDE_SM_ATMPC:
        assert name not in outline
        assert name in detail


def test_the_reference_flows_into_the_controller_through_ports():
    """The MPC reads q_d through the reference_trajectory port (the arrow
    reference → controller a design review must see)."""
    closed_loop = build_closed_loop(
        load_scenario("nominal"), load_controller_params()
    )
    controller = closed_loop.controller_system
    desired = closed_loop.diagram.GetSubsystemByName("desired_trajectory")
    connections = closed_loop.diagram.connection_map()
    port = controller.GetInputPort("reference_trajectory")
    source = connections[(controller, port.get_index())]
    assert source == (
        desired,
        desired.GetOutputPort("reference_trajectory").get_index(),
    )
    inner = controller.connection_map()
    mpc = controller.GetSubsystemByName("sliding_mode_mpc")
    hofa = controller.GetSubsystemByName("hofa_nominal_model")
    assert inner[(mpc, mpc.GetInputPort("nominal_state").get_index())] == (
        hofa,
        hofa.get_output_port().get_index(),
    )


@pytest.mark.parametrize("qp_solver", ["osqp", "osqp-workspace"])
def test_fresh_context_means_a_fresh_run(qp_solver):
    """Also with one OSQP workspace kept by the MPC across runs: its ρ,
    duals and scaling carry nothing from one run to the next."""
    params = load_controller_params()
    params.mpc.qp_solver = qp_solver
    closed_loop = build_closed_loop(load_scenario("noise"), params)
    finals = []
    for _ in range(2):
        simulator = Simulator(closed_loop.diagram, closed_loop.create_context())
        simulator.AdvanceTo(0.3)
        finals.append(
            simulator.get_context().get_continuous_state_vector().CopyToVector()
        )
    np.testing.assert_array_equal(finals[0], finals[1])


def test_controllers_break_the_loop_where_drake_needs_it():
    closed_loop = build_closed_loop(
        load_scenario("nominal"), load_controller_params()
    )
    mpc, hofa = closed_loop.mpc, closed_loop.hofa_model
    assert not mpc.HasDirectFeedthrough(0, 0)
    assert not mpc.HasDirectFeedthrough(0, 1)
    assert not hofa.HasDirectFeedthrough(0, 0)


@pytest.mark.parametrize(
    "change, message",
    [
        (
            lambda s: setattr(s.constraints, "position_rad", [2.5, 2.0, 2.0]),
            "leave the model.s joint ranges: joint 2 ",
        ),
        (lambda s: setattr(s.plant, "model", "kuka"), "plant.model 'kuka'"),
    ],
)
def test_inconsistent_scenarios_are_rejected_at_build_time(change, message):
    scenario = load_scenario("nominal")
    change(scenario)
    with pytest.raises(ValueError, match=message):
        build_closed_loop(scenario, load_controller_params())


def test_horizon_must_be_whole_number_of_periods():
    params = load_controller_params()
    params.mpc.horizon_s = 0.055
    with pytest.raises(ValueError, match="whole number"):
        build_closed_loop(load_scenario("nominal"), params)
