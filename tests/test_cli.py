"""The drake-smpc command line."""

import json

import numpy as np
import pytest

from drake_smpc.cli import main
from drake_smpc.closed_loop.metrics import SIGNAL_METRICS
from drake_smpc.config.loading import load_controller_params, load_scenario

REQUIRED_METRICS = {
    "controller",
    "scenario",
    "duration_s",
    "joints",
    *SIGNAL_METRICS,
    "mpc_failures",
    "mpc_backup_solves",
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
    "deviation",
    "tube_radius",
    "actuation",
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
                "--svg",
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


def test_no_figures_writes_metrics_and_logs_only(tmp_path, capsys):
    out = tmp_path / "run"
    arguments = ["simulate", "--no-figures", "--duration", "0.2"]
    assert main([*arguments, "--quiet", "--out", str(out)]) == 0
    written = sorted(path.name for path in out.iterdir())
    assert written == ["log.npz", "metrics.json", "solver_timing.npz"]
    printed = capsys.readouterr().out
    assert printed.rstrip().endswith(
        f"wrote {out}/metrics.json, log.npz, solver_timing.npz"
    )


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
                "--no-figures",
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
    # a held signal and no simulator_config: fixed-step RK2 at the 1 ms
    # hold cut into 4 steps ≤ 1/(λ_max (L_c + κ_v)) = 0.32 ms
    assert metrics["simulator_config"]["max_step_size"] == 0.00025
    assert metrics["integrator_steps"] == 1200


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--scenario", "nope"], "unknown scenario 'nope'"),
        (["--config", "/no/such/file.yaml"], "configuration file not found"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    tmp_path, run_cli, arguments, message
):
    completed = run_cli(["simulate", *arguments, "--out", tmp_path])
    assert completed.returncode == 2
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], completed.stderr


def test_wrong_vector_length_is_rejected_before_simulation(tmp_path, run_cli):
    config = tmp_path / "bad.yaml"
    config.write_text("initial_offset: [0.1, 0.2]\n")
    completed = run_cli(
        ["simulate", "--config", config, "--out", tmp_path / "out"]
    )
    assert completed.returncode == 2
    assert completed.stderr.strip() == (
        "drake-smpc: error: initial_offset has 2 entries; the arm has 3 joints"
    )
    assert not (tmp_path / "out").exists()


def test_version_and_help_with_defaults(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.startswith("drake-smpc 0.")
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "LocalCluster worker processes (default: 2)" in text
    assert "(default: nominal)" in text
    assert "(default: None)" not in text


def test_terminal_tables_name_the_joints_without_markdown(tmp_path, capsys):
    out = tmp_path / "compare"
    arguments = ["compare", "--controllers", "pd", "--duration", "0.1"]
    assert main([*arguments, "--quiet", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Per-joint values: joint 2 / joint 4 / joint 6." in printed
    assert "\\|" not in printed and "max |e| t≥2 s" in printed
    assert "fig5_tracking_errors (PNG and SVG)" in printed
    assert "fig6" not in printed  # only what was written is claimed


def test_a_relative_urdf_path_is_taken_from_the_scenario_file(
    tmp_path, monkeypatch
):
    from drake_smpc.arm.plant import urdf_path
    from drake_smpc.config.loading import load_scenario_file

    folder = tmp_path / "my-arm"
    folder.mkdir()
    (folder / "arm.urdf").write_text(
        urdf_path("xmate7pro_like_3dof").read_text()
    )
    (folder / "scenario.yaml").write_text("plant: {model: arm.urdf}\n")
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    scenario = load_scenario_file("my-arm/scenario.yaml")
    assert scenario.plant.model == str(folder / "arm.urdf")
    out = tmp_path / "out"
    arguments = ["simulate", "--no-figures", "--config", "my-arm/scenario.yaml"]
    assert main([*arguments, "--duration", "0.05", "--out", str(out)]) == 0


def test_metrics_state_the_effective_simulator_config(tmp_path):
    out = tmp_path / "run"
    arguments = ["simulate", "--scenario", "disturbance", "--no-figures"]
    assert main([*arguments, "--duration", "0.05", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    config = metrics["simulator_config"]
    fastest = load_controller_params().auxiliary.fastest_identifier_rate_per_s()
    assert fastest == pytest.approx(3.0 * (1000.0 + 2.0 * 20.0))
    scenario = load_scenario("disturbance").chosen_simulator_config(fastest)
    assert config["integration_scheme"] == scenario.integration_scheme
    assert config["max_step_size"] == scenario.max_step_size
    assert config["use_error_control"] == scenario.use_error_control
    # the shipped disturbance scenario states none: it is derived
    assert (config["integration_scheme"], config["max_step_size"]) == (
        "runge_kutta2",
        0.00025,
    )
    assert not config["use_error_control"]
    assert metrics["simulator_config_choice"] == (
        "derived: fixed-step runge_kutta2 at 0.25 ms, for the disturbance "
        "held every 1 ms and the controller's fastest mode, 3120 1/s"
    )


def test_the_packages_warnings_are_one_line_each(tmp_path, run_cli):
    """A DrakeSmpcWarning (warnings.warn, so a user can filter it) prints
    as one 'warning: ...' line from the command line."""
    completed = run_cli(
        ["simulate", "--scenario", "fast-reference", "--duration", "0.05"]
        + ["--no-figures", "--quiet", "--out", tmp_path / "out"]
    )
    assert completed.returncode == 0, completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1, completed.stderr
    assert lines[0].startswith(
        "warning: scenario 'fast-reference': the reference leaves the "
        "constraints for "
    )


def test_the_program_ends_at_once_but_runs_atexit_and_profilers(tmp_path):
    # console_main skips the interpreter's teardown (os._exit) after the
    # atexit functions; a profiler (Python 3.12's cProfile works through
    # sys.monitoring) still gets to write its output, and the status holds.
    import subprocess
    import sys

    marker = tmp_path / "atexit_ran"
    script = (
        "import atexit, sys\n"
        f"atexit.register(lambda: open({str(marker)!r}, 'w').write('ran'))\n"
        "sys.argv = ['drake-smpc', 'simulate', '--scenario', 'nowhere',\n"
        "            '--out', 'x']\n"
        "from drake_smpc.cli import console_main\n"
        "console_main()\n"
    )
    completed = subprocess.run([sys.executable, "-c", script],
                               capture_output=True, text=True)  # fmt: skip
    assert completed.returncode == 2, completed.stderr  # bad input
    assert "did you mean" in completed.stderr or "nowhere" in completed.stderr
    assert marker.read_text() == "ran"
    profile = tmp_path / "profile.out"
    subprocess.run(
        [sys.executable, "-m", "cProfile", "-o", str(profile), "-m",
         "drake_smpc", "controllers"],
        check=True, capture_output=True,
    )  # fmt: skip
    assert profile.stat().st_size > 10_000
