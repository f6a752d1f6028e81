"""The drake-smpc command line."""

import json
import subprocess
import sys

import numpy as np
import pytest

from drake_smpc.cli import main
from drake_smpc.metrics import SIGNAL_METRICS

REQUIRED_METRICS = {
    "controller",
    "scenario",
    "duration_s",
    "joints",
    *SIGNAL_METRICS,
    "mpc_failures",
    "mpc_solve_time_s",
    "nn_nodes",
    "wall_time_s",
    "realtime_factor",
}
REQUIRED_LOGS = {
    "time",
    "q",
    "v",
    "q_d",
    "q_nominal",
    "xe",
    "gamma",
    "tau",
    "nodes_f",
    "nodes_b",
}


def test_simulate_writes_metrics_log_and_figure(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--scenario",
                "nominal",
                "--duration",
                "1.0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert REQUIRED_METRICS <= metrics.keys()
    assert metrics["controller"] == "sm-atmpc"
    assert metrics["duration_s"] == 1.0
    assert len(metrics["settling_time_s"]) == 3
    assert set(metrics["mpc_solve_time_s"]) == {"median", "p99", "max"}
    assert set(metrics["nn_nodes"]) == {"f", "b"}
    logs = np.load(out / "log.npz")
    assert REQUIRED_LOGS <= set(logs.files)
    assert logs["q"].shape == (3, len(logs["time"]))
    assert logs["time"][-1] == pytest.approx(1.0)
    for name in ("tracking.png", "tracking.svg"):
        assert (out / name).stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "settling time [s]" in printed


def test_config_file_and_seed(tmp_path):
    config = tmp_path / "short.yaml"
    config.write_text(
        "name: short\nduration_s: 0.3\nobservation_noise: {relative: 0.01}\n"
    )
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--config",
                str(config),
                "--seed",
                "4",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "short"
    assert metrics["seed"] == 4
    assert metrics["duration_s"] == 0.3


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--scenario", "nope"], "unknown scenario 'nope'"),
        (["--config", "/no/such/file.yaml"], "configuration file not found"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, arguments, message):
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "drake_smpc",
            "simulate",
            *arguments,
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
    )
    assert completed.returncode == 2
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], completed.stderr


def test_wrong_vector_length_is_rejected_before_simulation(tmp_path):
    config = tmp_path / "bad.yaml"
    config.write_text("initial_offset: [0.1, 0.2]\n")
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "drake_smpc",
            "simulate",
            "--config",
            str(config),
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
    )
    assert completed.returncode == 2
    assert completed.stderr.strip() == (
        "drake-smpc: error: initial_offset has 2 entries; the arm has 3 joints"
    )
    assert not (tmp_path / "out").exists()
