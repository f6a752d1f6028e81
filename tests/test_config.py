"""Typed configuration: tagged unions, Drake's SimulatorConfig, defaults."""

import re
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.simulation import make_simulator, simulate
from drake_smpc.config.loading import (
    PARAMS_DIRECTORY,
    controller_params_for,
    load_controller_params,
    load_scenario,
    load_scenario_file,
    selected_controller,
)
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import (
    QuinticWaypoints,
    Sinusoid,
)
from drake_smpc.config.schema import read_yaml
from drake_smpc.config.simulator import (
    default_simulator_config,
    simulator_config_choice,
)
from drake_smpc.errors import ConfigError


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
    simulator = make_simulator(loop, scenario.chosen_simulator_config())
    integrator = simulator.get_integrator()
    assert type(integrator).__name__.startswith("RungeKutta2Integrator")
    assert integrator.get_maximum_step_size() == 0.001
    simulator.AdvanceTo(0.01)
    assert integrator.get_num_steps_taken() == 10


def _steps_of(scenario, duration_s: float) -> tuple[str, int, float, bool]:
    loop = build_closed_loop(scenario, load_controller_params(), "pd")
    simulator = make_simulator(loop, scenario.chosen_simulator_config())
    simulator.AdvanceTo(duration_s)
    integrator = simulator.get_integrator()
    return (
        type(integrator).__name__,
        integrator.get_num_steps_taken(),
        integrator.get_maximum_step_size(),
        integrator.get_fixed_step_mode(),
    )


@pytest.mark.parametrize(
    "held, expected_step_s",
    [
        ("disturbance: {amplitude_nm: 0.5}\n", 0.001),
        ("observation_noise: {relative: 0.001, period_s: 0.0005}\n", 0.0005),
        # a long hold period is cut into equal steps ≤ 2 ms
        ("disturbance: {amplitude_nm: 0.5, period_s: 0.005}\n", 0.005 / 3),
    ],
)
def test_a_scenario_without_simulator_config_steps_at_its_hold_period(
    tmp_path, held, expected_step_s
):
    path = tmp_path / "held.yaml"
    path.write_text(held)
    scenario = load_scenario_file(path)
    assert scenario.simulator_config is None
    name, steps, step, fixed = _steps_of(scenario, 0.01)
    assert name.startswith("RungeKutta2Integrator") and fixed
    assert step == pytest.approx(expected_step_s, rel=1e-12)
    assert steps == round(0.01 / expected_step_s)
    assert "derived: fixed-step runge_kutta2" in simulator_config_choice(
        scenario
    )


def test_a_scenario_without_held_signals_gets_the_default_integrator(tmp_path):
    path = tmp_path / "smooth.yaml"
    path.write_text("duration_s: 1.0\n")
    scenario = load_scenario_file(path)
    name, _, step, fixed = _steps_of(scenario, 0.01)
    assert name.startswith("RungeKutta3Integrator") and not fixed
    assert step == default_simulator_config().max_step_size
    assert "default" in simulator_config_choice(scenario)


def test_a_written_simulator_config_wins_over_the_derived_one(tmp_path):
    path = tmp_path / "own.yaml"
    path.write_text(
        "disturbance: {amplitude_nm: 0.5}\n"
        "simulator_config: {integration_scheme: runge_kutta3}\n"
    )
    scenario = load_scenario_file(path)
    name, _, step, fixed = _steps_of(scenario, 0.01)
    assert name.startswith("RungeKutta3Integrator") and not fixed
    assert step == default_simulator_config().max_step_size  # merged
    assert simulator_config_choice(scenario) == (
        "the scenario's simulator_config"
    )


def test_a_params_file_states_only_what_differs_from_the_scenarios(tmp_path):
    # A scenario naming a per-joint table (the 7-joint design before
    # any-arm.yaml, whose k2 has 7 entries).
    seven = load_scenario("seven-joint")
    seven.controller_params = "controllers_7dof.yaml"
    seven.controller = None  # a loaded file's selection holds its table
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


def test_the_scenario_selects_and_parameterises_its_controller(tmp_path):
    path = tmp_path / "pd-run.yaml"
    path.write_text("controller: {name: pd, params: {pd: {kp: [30, 12, 18]}}}")
    scenario = load_scenario_file(path)
    assert selected_controller(scenario) == "pd"
    params = controller_params_for(scenario)
    assert params.pd.kp == [30.0, 12.0, 18.0]
    assert params.pd.kq == load_controller_params().pd.kq  # from the table
    result = simulate(scenario, duration_s=0.05)
    assert result.metrics["controller"] == "pd"
    assert result.metrics["scenario"] == "pd-run"
    # The gains reached the block: τ = Kp z2 − z1 + Kq q̇ at t = 0.
    logs = result.logs
    z1 = logs["q_d"][:, 0] - logs["q"][:, 0]
    k1 = 2.0 * (1.0 + 3.0 * np.exp(-5.0 * np.linalg.norm(z1)))
    z2 = logs["v_d"][:, 0] + k1 * z1 - logs["v"][:, 0]
    expected = np.array([30.0, 12.0, 18.0]) * z2 - z1
    np.testing.assert_allclose(logs["actuation"][:, 0], expected, rtol=1e-9)


def test_a_cmpc_choice_keeps_its_variants_table_values(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        "controller:\n"
        "  name: cmpc-3\n"
        "  params: {cmpc: {cmpc-3: {input_weight: 0.02}}}\n"
    )
    scenario = load_scenario_file(path)
    assert selected_controller(scenario) == "cmpc-3"
    cost = controller_params_for(scenario).cmpc["cmpc-3"]
    assert cost.input_weight == 0.02
    assert cost.horizon_s == 0.08  # the table's cmpc-3 horizon, kept


def test_the_guides_scenario_file_loads_and_builds(tmp_path):
    guide = Path(__file__).resolve().parent.parent / "docs" / "guide"
    text = (guide / "cli.md").read_text()
    section = text.split("Everything it can say:", 1)[1]
    text = re.search(r"```yaml\n(.*?)```", section, re.DOTALL)[1]
    path = tmp_path / "readme.yaml"
    path.write_text(text)
    scenario = load_scenario_file(path)
    assert scenario.name == "my-run"
    assert selected_controller(scenario) == "sm-atmpc"
    assert controller_params_for(scenario).mpc.max_nominal_input == 10.0
    build_closed_loop(scenario, controller_params_for(scenario))


def test_one_yaml_path_reads_anchors_floats_and_merges_the_choice(tmp_path):
    """Files are read by Drake's loader alone (yaml_load_typed; the
    schema check words its errors): root-level private keys hold anchors,
    1e2 is a number, and the controller block keeps the table's other
    gains."""
    path = tmp_path / "anchored.yaml"
    path.write_text(
        "_arm: &arm {mass_scale: 1.2, payload_kg: 0.5}\n"
        "plant: *arm\n"
        "duration_s: 1e0\n"
        "controller: {name: pd, params: {pd: {kp: [100.0, 100.0, 1e2]}}}\n"
    )
    scenario = load_scenario_file(path)
    assert (scenario.plant.mass_scale, scenario.plant.payload_kg) == (1.2, 0.5)
    assert scenario.duration_s == 1.0
    assert scenario.controller.params.pd.kp == [100.0, 100.0, 100.0]
    table = load_controller_params()
    assert scenario.controller.params.pd.kq == table.pd.kq
    path.write_text("controller: {params: {pd: {kp: [1.0, 2.0, two]}}}\n")
    with pytest.raises(
        ConfigError, match=r"'controller.params.pd.kp\[2\]' must be a"
    ):
        load_scenario_file(path)


@pytest.mark.parametrize(
    "text, message",
    [
        ('duration_s: "five"\n', r"'duration_s' must be a number, got 'five'"),
        ("controller: {name: pd, kp: 1}\n", "unknown field 'controller.kp'"),
        ("controller: {name: [pd\n", r"not valid YAML \(line 2\)"),
        ("initial_offset: [0, .nan, 0]", r"'initial_offset\[1\]' must be fin"),
    ],
)
def test_what_is_not_a_number_or_a_tag_is_named(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_scenario_file(path)


def test_a_file_read_again_is_a_fresh_copy_of_its_current_text(tmp_path):
    """Parsed files are kept per text (Drake's loaders parse in Python):
    what a caller changes stays its own, and a file changed on disk (or
    made invalid) is read as it is now."""
    first = load_controller_params()
    first.mpc.max_nominal_input = 99.0
    first.auxiliary.k2[0] = -1.0
    again = load_controller_params()
    assert again.mpc.max_nominal_input != 99.0
    assert again.auxiliary.k2[0] > 0.0

    path = tmp_path / "overlay.yaml"
    path.write_text("mpc:\n  max_nominal_input: 7.0\n")
    assert load_controller_params(path).mpc.max_nominal_input == 7.0
    path.write_text("mpc:\n  max_nominal_input: 8.0\n")
    assert load_controller_params(path).mpc.max_nominal_input == 8.0
    path.write_text("mpc:\n  max_nominal_inputs: 8.0\n")
    for _ in range(2):  # an error is raised each time, not kept
        with pytest.raises(ConfigError, match="max_nominal_inputs"):
            load_controller_params(path)

    data = read_yaml("a: {b: [1, 2]}\n", path)
    data["a"]["b"].append(3)
    assert read_yaml("a: {b: [1, 2]}\n", path) == {"a": {"b": [1, 2]}}

    scenario_path = tmp_path / "mine.yaml"
    scenario_path.write_text("duration_s: 3.0\n")
    scenario = load_scenario_file(scenario_path)
    scenario.duration_s = 9.0
    assert load_scenario_file(scenario_path).duration_s == 3.0


def _count_calls(monkeypatch, owner, name: str) -> list:
    calls = []
    original = getattr(owner, name)

    def counted(*args, **kwargs):
        calls.append((args, kwargs))
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, counted)
    return calls


@pytest.mark.parametrize(
    "scenario, files", [("nominal", 1), ("seven-joint", 2)]
)
def test_one_simulate_types_each_file_once_and_validates_once(
    monkeypatch, tmp_path, scenario, files
):
    """``simulate`` from the CLI: Drake's typed loader once per file (the
    scenario; seven-joint's table too), no plain-data parse, and each
    setting validated once."""
    from drake_smpc.cli import main
    from drake_smpc.config import loading, schema
    from drake_smpc.config.params import ControllerParams
    from drake_smpc.config.scenario import PlantOptions, Scenario

    typed = _count_calls(monkeypatch, loading, "yaml_load_typed")
    plain = _count_calls(monkeypatch, schema, "yaml_load_data")
    scenario_checks = _count_calls(monkeypatch, Scenario, "validate")
    plant_checks = _count_calls(monkeypatch, PlantOptions, "validate")
    params_checks = _count_calls(
        monkeypatch, ControllerParams, "validate_tube_mpc"
    )
    out = tmp_path / "run"
    arguments = ["simulate", "--scenario", scenario, "--duration", "0.02"]
    assert main([*arguments, "--no-figures", "--out", str(out)]) == 0
    assert [kwargs["schema"] for _, kwargs in typed] == [Scenario] + [
        ControllerParams
    ] * (files - 1)
    assert plain == []
    assert (len(scenario_checks), len(plant_checks)) == (1, 1)
    assert len(params_checks) == 1


def test_the_default_table_is_controllers_yaml():
    """A scenario that names no table runs ``ControllerParams()``; the
    shipped ``controllers.yaml`` states the same values with their
    sources."""
    assert load_controller_params() == ControllerParams()


@pytest.mark.parametrize(
    "text, message",
    [
        ("[]\n", "the file must be a mapping of fields"),
        ("false\n", "the file must be a mapping of fields"),
        (
            "controller: {name: cmpc-3, params: {cmpc: {cmpc3: {}}}}\n",
            "unknown CMPC variant 'cmpc.cmpc3'",
        ),
        ("controller: {params: {cmpc: []}}\n", "'controller.params.cmpc' must"),
        ("seed: true\n", "'seed' must be a whole number, got True"),
    ],
)
def test_what_drakes_loader_would_take_silently_is_refused(
    tmp_path, text, message
):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_scenario_file(path)


def test_a_loaded_scenario_always_has_its_controller(tmp_path):
    """With a simulator_config block (typed twice) too."""
    path = tmp_path / "s.yaml"
    path.write_text("simulator_config: {max_step_size: 0.001}\n")
    scenario = load_scenario_file(path)
    assert scenario.controller.name == "sm-atmpc"
    assert scenario.controller.params == ControllerParams()
    assert scenario.simulator_config.accuracy == 1e-4
