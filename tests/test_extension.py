"""The public extension point: the README's example controller
(examples/joint_pd.py) through simulate, compare and a 2-run sweep, from
the CLI as a user runs it, and from Python."""

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from drake_smpc.closed_loop import registry
from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.registry import (
    controller_entries,
    controller_names,
    mpc_variants,
    register_controller,
    unregister_controller,
)
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import (
    load_controller_params,
    load_scenario,
    load_scenario_file,
)
from drake_smpc.config.params import ControllerParams
from drake_smpc.reporting.styles import OTHER_COLORS, controller_style
from drake_smpc.systems.contract import ControllerEntry, check_port_contract

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
DURATION = "0.4"


def test_the_guide_shows_the_example_file_verbatim():
    page = (ROOT / "docs" / "guide" / "controllers.md").read_text()
    code = re.search(r"```python\n(.*?)```", page, re.DOTALL)[1]
    assert code == (EXAMPLES / "joint_pd.py").read_text()


def _run(run_cli, command: str, out: Path, *options: str) -> None:
    """``drake-smpc COMMAND --plugin joint_pd`` for DURATION s, exit 0."""
    completed = run_cli(
        [command, "--duration", DURATION, "--quiet", "--out", out, *options]
        + ["--plugin", "joint_pd"],
        cwd=ROOT,
        path=[EXAMPLES],
    )
    assert completed.returncode == 0, completed.stderr


@pytest.mark.slow
def test_example_runs_through_simulate_compare_and_sweep(tmp_path, run_cli):
    _run(run_cli, "simulate", tmp_path / "simulate", "--controller", "joint-pd")
    metrics = json.loads((tmp_path / "simulate/metrics.json").read_text())
    assert metrics["controller"] == "joint-pd"
    assert metrics["status"] == "ok"
    # A PD loop that works: the 0.15 rad start errors shrink.
    with np.load(tmp_path / "simulate/log.npz") as log:
        error = np.abs(log["q"] - log["q_d"])
    assert np.all(error[:, -1] < 0.5 * error[:, 0])

    _run(
        run_cli, "compare", tmp_path / "compare", "--controllers", "joint-pd,pd"
    )
    table = json.loads((tmp_path / "compare/comparison.json").read_text())
    assert set(table["nominal"]) == {"joint-pd", "pd"}

    _run(
        run_cli,
        "sweep",
        tmp_path / "sweep",
        "--runs",
        "2",
        "--controller",
        "joint-pd",
        "--workers",
        "1",
    )
    records = sorted((tmp_path / "sweep/runs/joint-pd").glob("run-*.json"))
    assert len(records) == 2
    for record in records:
        assert json.loads(record.read_text())["metrics"]["status"] == "ok"


def test_an_unknown_plugin_is_one_line(run_cli):
    completed = run_cli(["controllers", "--plugin", "no_such_module"])
    assert completed.returncode == 2
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and "no_such_module" in lines[0]


class _Silent(LeafSystem):
    def __init__(self, n, extra_input=False, actuation_size=None):
        super().__init__()
        self.DeclareVectorInputPort("estimated_state", 2 * n)
        if extra_input:
            self.DeclareVectorInputPort("payload_estimate", 1)
        self.DeclareVectorOutputPort(
            "actuation",
            actuation_size or n,
            lambda context, output: output.SetFromVector(
                np.zeros(output.size())
            ),
        )


@pytest.fixture
def registered():
    names = []

    def register(name, build, **options):
        names.append(name)
        return register_controller(name, build, **options)

    yield register
    for name in names:
        unregister_controller(name)


def test_registered_controller_runs_from_python(registered):
    registered("zero-torque", lambda setting: _Silent(setting.num_joints))
    params = load_controller_params()
    assert controller_names()[-1] == "zero-torque"
    result = simulate(
        load_scenario("nominal"),
        params,
        duration_s=0.1,
        controller="zero-torque",
    )
    assert np.all(result.logs["actuation"] == 0.0)
    assert result.metrics["nn_nodes"] is None


@pytest.mark.parametrize(
    "system, message",
    [
        (lambda n: _Silent(n, extra_input=True), "payload_estimate"),
        (lambda n: _Silent(n, actuation_size=n + 1), "'actuation' has size 4"),
    ],
)
def test_a_controller_off_the_contract_is_rejected(system, message, registered):
    registered("off-contract", lambda setting: system(setting.num_joints))
    with pytest.raises(ValueError, match=message):
        build_closed_loop(
            load_scenario("nominal"),
            load_controller_params(),
            controller="off-contract",
        )
    with pytest.raises(ValueError, match="no input port 'estimated_state'"):
        check_port_contract(LeafSystem(), "empty", 3)


def test_built_in_names_cannot_be_taken():
    with pytest.raises(ValueError, match="built-in"):
        register_controller("pd", lambda setting: None)


def test_each_built_in_entry_carries_its_identity():
    """One entry per controller, declared beside its system: label,
    summary (distinct: the CMPC variants say what they change), whether it
    is a tube MPC (Fig. 7); reporting gives each a distinct colour."""
    entries = controller_entries()
    assert list(entries) == [entry.name for entry in registry.BUILT_IN]
    colors = [controller_style(name)[1] for name in entries]
    assert all(colors) and len(set(colors)) == len(colors)
    assert not set(colors) & set(OTHER_COLORS)
    assert all(entry.label for entry in entries.values())
    summaries = [entry.summary for entry in entries.values()]
    assert all(summaries) and len(set(summaries)) == len(summaries)
    assert mpc_variants() == ["sm-atmpc", "cmpc", "cmpc-2", "cmpc-3"]
    sections = {field.name for field in dataclasses.fields(ControllerParams)}
    for name, entry in entries.items():
        assert controller_style(name)[0] == entry.label
        assert entry.sections and set(entry.sections) <= sections


def test_the_controllers_command_lists_each_with_what_it_reads(run_cli):
    completed = run_cli(["controllers"])
    assert completed.returncode == 0
    lines = completed.stdout.splitlines()
    assert [line.split()[0] for line in lines] == controller_names()
    assert lines[1].split(maxsplit=1)[1] == "PD baseline (parameters: pd)"
    assert "(parameters: hofa, mpc, auxiliary, cmpc)" in lines[5]


def _validate_hold(params, num_joints: int) -> None:
    params.pd.validate(num_joints)


# A new built-in controller as its own module would declare it.
HOLD_ENTRY = ControllerEntry(
    "hold-still",
    lambda setting: _Silent(setting.num_joints),
    label="hold still",
    summary="zero torque (the firmware's gravity feed-forward holds it)",
    validate=_validate_hold,
)


def test_a_new_built_in_controller_is_one_entry_and_one_registry_line(
    monkeypatch, tmp_path
):
    """Declared once (``HOLD_ENTRY``) and listed in ``BUILT_IN`` (the
    registry line), it is known everywhere: by name, to the figures, to a
    scenario file's ``controller:`` block, to ``simulate``; its name is
    taken; its validation runs."""
    monkeypatch.setattr(registry, "BUILT_IN", (*registry.BUILT_IN, HOLD_ENTRY))
    assert controller_names()[-1] == "hold-still"
    assert controller_style("hold-still") == ("hold still", OTHER_COLORS[0])
    with pytest.raises(ValueError, match="built-in"):
        register_controller("hold-still", lambda setting: None)
    path = tmp_path / "hold.yaml"
    path.write_text("controller: {name: hold-still}\n")
    result = simulate(load_scenario_file(path), duration_s=0.1)
    assert result.metrics["controller"] == "hold-still"
    assert np.all(result.logs["actuation"] == 0.0)
    path.write_text(
        "controller: {name: hold-still, params: {pd: {kp: [1.0]}}}\n"
    )
    with pytest.raises(ValueError, match="pd.kp has 1 entries"):
        simulate(load_scenario_file(path), duration_s=0.1)


def test_a_registered_controller_gets_its_own_style(registered):
    def build(setting):
        return _Silent(setting.num_joints)

    registered("styled", build, label="my controller", color="#000000")
    registered("plain", build)
    assert controller_style("styled") == ("my controller", "#000000")
    label, color = controller_style("plain")
    assert (label, color) == ("plain", OTHER_COLORS[0])
    entries = controller_entries()
    others = {controller_style(name)[1] for name in entries if name != "plain"}
    assert color not in others


def test_a_controller_with_set_initial_state_is_refused():
    from pydrake.systems.framework import LeafSystem

    from drake_smpc.errors import ConfigError
    from drake_smpc.systems.contract import check_port_contract

    class OldStyle(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("estimated_state", 2)
            self.DeclareVectorOutputPort("actuation", 1, lambda c, o: None)

        def set_initial_state(self, context, state):
            pass

    with pytest.raises(ConfigError, match="defines set_initial_state"):
        check_port_contract(OldStyle(), "old", 1)


def test_a_registered_controllers_sections_must_be_the_tables(registered):
    def build(setting):
        return _Silent(setting.num_joints)

    entry = registered("reads-pd", build, sections=("pd",))
    assert entry.sections == ("pd",)
    for wrong in ("pd", ("pdd",)):
        with pytest.raises(ValueError, match="sections must be a tuple"):
            register_controller("wrong-sections", build, sections=wrong)
