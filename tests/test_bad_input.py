"""Every bad input and output path gives one clear line (exit 2); bugs
keep their traceback (exit 1); Ctrl-C is one line (exit 130).

Each row of ``CASES`` is one line of the issue that asked for this: the
files it writes, the command, and what stderr must say.
"""

import json
import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCENARIO = "scenario.yaml"
PARAMS = "params.yaml"
BROKEN_PLUGIN = """
import numpy as np
from pydrake.systems.framework import LeafSystem
from drake_smpc import register_controller


class Broken(LeafSystem):
    def __init__(self, n):
        super().__init__()
        self.DeclareVectorInputPort("estimated_state", 2 * n)
        self.DeclareVectorOutputPort("actuation", n, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(np.ones(3) @ np.ones((4, 3)))  # a shape bug


register_controller("broken", lambda setting: Broken(setting.num_joints))
"""


def _run(tmp_path, arguments, files=None, timeout=300):
    """A real ``python -m drake_smpc`` process: for what only a process
    shows (a traceback's exit status, signals)."""
    for name, text in (files or {}).items():
        (tmp_path / name).write_text(text)
    environment = dict(os.environ, PYTHONPATH=str(tmp_path))
    return subprocess.run(
        [sys.executable, "-m", "drake_smpc", *arguments],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=environment,
        timeout=timeout,
    )


def _simulate(*extra):
    return ["simulate", "--quiet", "--duration", "0.05", "--out", "out", *extra]


CASES = [
    # A misspelt name gets the closest known one.
    (
        "misspelt scenario",
        {},
        _simulate("--scenario", "nomnal"),
        "unknown scenario 'nomnal'; did you mean 'nominal'? choose one of:",
    ),
    (
        "misspelt controller",
        {},
        _simulate("--controller", "sm-atmcp"),
        "unknown controller 'sm-atmcp'; did you mean 'sm-atmpc'?",
    ),
    (
        "misspelt field",
        {SCENARIO: "plant: {paylod_kg: 1.0}\n"},
        _simulate("--config", SCENARIO),
        f"{SCENARIO}: unknown field 'plant.paylod_kg'; did you mean "
        "'payload_kg'? allowed:",
    ),
    (
        "unrelated field",
        {SCENARIO: "zzz: 1\n"},
        _simulate("--config", SCENARIO),
        "unknown field 'zzz'; allowed: name,",
    ),
    # Tracebacks that were (exit 1) are now one line.
    (
        "scalar for a list",
        {SCENARIO: "initial_offset: 0.1\n"},
        _simulate("--config", SCENARIO),
        "'initial_offset' must be a list, got 0.1",
    ),
    (
        "empty section",
        {SCENARIO: "reference:\n"},
        _simulate("--config", SCENARIO),
        "reference must be a mapping of fields",
    ),
    (
        "number for a section",
        {SCENARIO: "plant: 1.5\n"},
        _simulate("--config", SCENARIO),
        "plant must be a mapping of fields (model, payload_kg",
    ),
    (
        "scalar gain for a list",
        {PARAMS: "pd: {kp: 25.0}\n"},
        _simulate("--controller", "pd", "--params", PARAMS),
        "'pd.kp' must be a list, got 25.0",
    ),
    ("negative seed", {}, _simulate("--seed", "-3"), "--seed must be in"),
    (
        "--out is a file (simulate)",
        {"taken": "x"},
        ["simulate", "--duration", "0.05", "--out", "taken"],
        "--out taken exists and is not a folder",
    ),
    (
        "--out under a file (compare)",
        {"taken": "x"},
        ["compare", "--duration", "0.05", "--out", "taken/compare"],
        "--out taken/compare: taken is not a folder",
    ),
    (
        "--out is a file (diagram)",
        {"taken": "x"},
        ["diagram", "--out", "taken"],
        "--out taken exists and is not a folder",
    ),
    (
        "--out is a file (sweep)",
        {"taken": "x"},
        ["sweep", "--runs", "1", "--duration", "0.05", "--out", "taken"],
        "--out taken exists and is not a folder",
    ),
    (
        "--out is a folder (modes)",
        {},
        ["modes", "--times", "0.1", "--out", "."],
        "--out . is a folder; give a file name",
    ),
    (
        "--out under a file (bench)",
        {"taken": "x"},
        ["bench", "--quick", "--out", "taken/bench.json"],
        "taken is not a folder",
    ),
    (
        "--out in a place nobody may write",
        {},
        ["simulate", "--duration", "0.05", "--out", "/proc/drake-smpc"],
        "--out /proc/drake-smpc: cannot write in /proc",
    ),
    (
        "--meshcat-html is a folder",
        {},
        _simulate("--meshcat-html", "."),
        "--meshcat-html . is a folder",
    ),
    (
        "no scheduler answers",
        {},
        ["sweep", "--runs", "1", "--scheduler", "tcp://127.0.0.1:1"]
        + ["--out", "sweep"],
        "no Dask scheduler answered within 5 s",
    ),
    (
        "unknown draw model",
        {},
        ["sweep", "--runs", "1", "--uncertainty", "fulll", "--out", "sweep"],
        "unknown draw model 'fulll'; known: full, mass, reference",
    ),
    (
        "draw model that may draw a negative payload",
        {"draws.yaml": "payload_kg: !Gaussian {mean: 1.0, stddev: 0.5}\n"},
        ["sweep", "--runs", "1", "--uncertainty", "draws.yaml"]
        + ["--out", "sweep"],
        "draws.yaml: 'payload_kg' may draw values outside [0.0, inf]",
    ),
    # Runs that never ended.
    (
        "no workers",
        {},
        ["sweep", "--runs", "1", "--workers", "0", "--out", "sweep"],
        "--workers must be ≥ 1, got 0",
    ),
    (
        "negative workers",
        {},
        ["sweep", "--runs", "1", "--workers", "-1", "--out", "sweep"],
        "--workers must be ≥ 1, got -1",
    ),
    (
        "infinite duration",
        {},
        ["simulate", "--duration", "inf", "--out", "out"],
        "--duration must be a finite number of seconds > 0, got inf",
    ),
    # Messages that had no place.
    (
        "a word for a number",
        {SCENARIO: "reference: {frequency_hz: fast}\n"},
        _simulate("--config", SCENARIO),
        f"{SCENARIO}: 'reference.frequency_hz' must be a number, got 'fast'",
    ),
    (
        "a list for the file",
        {SCENARIO: "- 1\n- 2\n"},
        _simulate("--config", SCENARIO),
        f"{SCENARIO}: the file must be a mapping of fields",
    ),
    (
        "limits printed as numbers",
        {SCENARIO: "constraints: {position_rad: [2.5, 2.0, 2.0]}\n"},
        _simulate("--config", SCENARIO),
        "constraints.position_rad leave the model's joint ranges: joint 2 "
        "[-2.5, 2.5] (model [-2.0933, 2.0933])",
    ),
    (
        "a NaN payload",
        {SCENARIO: "plant: {payload_kg: .nan}\n"},
        _simulate("--config", SCENARIO),
        "'plant.payload_kg' must be finite, got nan",
    ),
    # Silently wrong numbers.
    (
        "initial state outside the tightened limits",
        {SCENARIO: "initial_offset: [1.57, 0.0, 0.0]\n"},
        _simulate("--config", SCENARIO),
        f"{SCENARIO}: initial_offset puts q(0) outside the MPC's tightened "
        "limits (constraints.position_rad less mpc.position_margin_rad): "
        "joint 2 2.07 outside [-2.0433, 2.0433]",
    ),
    (
        # One line: the error, with no warning before it that the run
        # would go on, and not blaming an initial_offset that is 0.
        "reference starting outside the tightened limits",
        {
            SCENARIO: "reference: {offset: [1.48, 0.3, -0.2], amplitude: "
            "[0.0, 0.5, 0.4], frequency_hz: 0.2}\ninitial_offset: [0, 0, 0]\n"
            "constraints: {position_rad: [1.5, 2.0, 2.0], velocity_rad_s: "
            "[0.3, 1.5, 1.5]}\n"
        },
        _simulate("--config", SCENARIO),
        f"{SCENARIO}: the reference starts outside the MPC's tightened "
        "limits (constraints.position_rad less mpc.position_margin_rad): "
        "joint 2 1.48 outside [-1.45, 1.45] (q(0) = q_d(0) + initial_offset)",
    ),
    (
        "margins wider than the limits",
        {PARAMS: "mpc: {velocity_margin_rad_s: 1.6}\n"},
        _simulate("--params", PARAMS),
        f"{PARAMS}: mpc.position_margin_rad / velocity_margin_rad_s (0.05 / "
        "1.6) leave no room inside the limits of joint 2 (range [-1.5, 1.5], "
        "speed 1.5), joint 4",
    ),
]


@pytest.mark.parametrize(
    "files, arguments, message",
    [case[1:] for case in CASES],
    ids=[case[0] for case in CASES],
)
def test_bad_input_is_one_line_and_exit_2(
    tmp_path, run_cli, files, arguments, message
):
    completed = run_cli(arguments, files)
    lines = completed.stderr.strip().splitlines()
    assert completed.returncode == 2, completed.stderr
    assert len(lines) == 1, completed.stderr
    assert lines[0].startswith("drake-smpc: error: ")
    assert message in lines[0]
    assert "np.float64" not in lines[0]
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_an_empty_scenario_file_means_the_defaults(tmp_path, run_cli):
    completed = run_cli(_simulate("--config", SCENARIO), {SCENARIO: ""})
    assert completed.returncode == 0, completed.stderr
    metrics = json.loads((tmp_path / "out/metrics.json").read_text())
    assert metrics["scenario"] == "scenario"


def test_a_bug_inside_a_controller_is_a_traceback_not_a_result(tmp_path):
    completed = _run(
        tmp_path,
        _simulate("--plugin", "broken_plugin", "--controller", "broken"),
        {"broken_plugin.py": BROKEN_PLUGIN},
    )
    assert completed.returncode == 1, completed.stderr
    assert "Traceback" in completed.stderr
    assert "ValueError" in completed.stderr
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_steady_metrics_of_a_short_run_are_null_and_shown_as_na(
    tmp_path, run_cli
):
    completed = run_cli(
        ["simulate", "--quiet", "--no-figures", "--duration", "1.0"]
        + ["--out", "out"]
    )
    assert completed.returncode == 0, completed.stderr
    metrics = json.loads((tmp_path / "out/metrics.json").read_text())
    assert metrics["rmse_steady_rad"] is None
    assert metrics["max_abs_error_steady_rad"] is None
    assert len(metrics["rmse_rad"]) == 3
    summary = completed.stdout.splitlines()
    assert any(
        line.startswith("RMSE t≥2 s") and line.endswith("n/a")
        for line in summary
    )


def _read_until(descriptor: int, marker: str, timeout_s: float) -> str:
    """What ``descriptor`` gives until ``marker`` appears (or the time is
    up, or it closes)."""
    text, end = "", time.monotonic() + timeout_s
    while marker not in text and time.monotonic() < end:
        ready, _, _ = select.select([descriptor], [], [], 0.5)
        if ready:
            try:
                chunk = os.read(descriptor, 4096)
            except OSError:  # the child closed its end
                break
            if not chunk:
                break
            text += chunk.decode(errors="replace")
    return text


@pytest.mark.slow
def test_ctrl_c_is_one_line_and_exit_130(tmp_path):
    """Ctrl-C once the run is under way (its progress bar, on a terminal,
    says so): one line, exit 130, no result files. A shell's background
    job (`pytest ... &`) runs with SIGINT ignored, and a child that
    inherits that never sees Ctrl-C: restore it."""
    terminal, child_end = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "drake_smpc", "simulate"]
        + ["--duration", "600", "--out", str(tmp_path / "out")],
        stderr=child_end,
        stdout=subprocess.DEVNULL,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    os.close(child_end)
    try:
        started = _read_until(terminal, "simulated", timeout_s=120.0)
        assert "simulated" in started and process.poll() is None, started
        process.send_signal(signal.SIGINT)
        process.wait(timeout=60)
        stderr = started + _read_until(terminal, "\0", timeout_s=5.0)
    finally:
        if process.poll() is None:  # a failed check leaves no run behind
            process.kill()
            process.wait()
        os.close(terminal)
    assert process.returncode == 130, stderr
    # On a terminal the line is written over the progress bar.
    lines = [
        line.replace("\033[K", "").strip()
        for line in stderr.replace("\r", "\n").splitlines()
        if line.strip() and "simulated" not in line
    ]
    assert lines == ["drake-smpc: interrupted; finished results are kept"], (
        repr(stderr)
    )
    assert not Path(tmp_path / "out" / "metrics.json").exists()
