"""Typed configuration: tagged unions, Drake's SimulatorConfig, defaults."""

import numpy as np

from drake_smpc.config import (
    PARAMS_DIRECTORY,
    QuinticWaypoints,
    Sinusoid,
    controller_params_for,
    load_controller_params,
    load_scenario,
    load_scenario_file,
)
from drake_smpc.diagram import build_closed_loop
from drake_smpc.simulation import make_simulator


def test_a_scenario_file_without_name_is_named_after_its_stem(tmp_path):
    path = tmp_path / "my-arm.yaml"
    path.write_text("duration_s: 1.0\n")
    assert load_scenario_file(path).name == "my-arm"
    path.write_text("name: named\n")
    assert load_scenario_file(path).name == "named"


def test_the_reference_is_a_tagged_union(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        "reference: !QuinticWaypoints\n"
        "  waypoints: [[0.5, 0.3, -0.2], [0.7, 0.3, -0.2]]\n"
        "  segment_duration_s: 1.0\n"
    )
    scenario = load_scenario_file(path)
    assert isinstance(scenario.reference, QuinticWaypoints)
    loop = build_closed_loop(scenario, load_controller_params(), "pd")
    np.testing.assert_allclose(
        loop.reference.value(5.0)[:, 0], [0.7, 0.3, -0.2]
    )
    path.write_text("reference: {frequency_hz: 0.1}\n")  # untagged: Sinusoid
    reference = load_scenario_file(path).reference
    assert isinstance(reference, Sinusoid)
    assert reference.frequency_hz == 0.1
    assert reference.offset == Sinusoid().offset  # the rest from defaults


def test_the_scenarios_simulator_config_drives_the_simulator(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        "simulator_config:\n"
        "  integration_scheme: runge_kutta2\n"
        "  max_step_size: 0.001\n"
        "  use_error_control: false\n"
    )
    scenario = load_scenario_file(path)
    assert scenario.simulator_config.accuracy == 1e-4  # the default kept
    loop = build_closed_loop(scenario, load_controller_params(), "pd")
    simulator = make_simulator(loop, scenario.simulator_config)
    integrator = simulator.get_integrator()
    assert type(integrator).__name__.startswith("RungeKutta2Integrator")
    assert integrator.get_maximum_step_size() == 0.001
    simulator.AdvanceTo(0.01)
    assert integrator.get_num_steps_taken() == 10


def test_a_params_file_states_only_what_differs_from_the_scenarios(tmp_path):
    seven = load_scenario("seven-joint")
    table = load_controller_params(PARAMS_DIRECTORY / "controllers_7dof.yaml")
    path = tmp_path / "p.yaml"
    path.write_text("mpc: {max_nominal_input: 8.0}\n")
    params = controller_params_for(seven, path)
    assert params.mpc.max_nominal_input == 8.0
    assert params.mpc.default_sliding_gain == table.mpc.default_sliding_gain
    assert params.auxiliary.k2 == table.auxiliary.k2  # 7 entries, kept
    assert len(params.auxiliary.k2) == 7
    assert (
        params.auxiliary.f_network.learning_rate
        == table.auxiliary.f_network.learning_rate
    )
    assert set(params.cmpc) == {"cmpc", "cmpc-2", "cmpc-3"}
