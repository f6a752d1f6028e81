"""Bad input, solver failure, divergence, tube exit, determinism."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import (
    PARAMS_DIRECTORY,
    load_controller_params,
    load_scenario,
)
from drake_smpc.errors import ConfigError
from drake_smpc.io.files import write_atomically

REPOSITORY = Path(__file__).resolve().parents[1]


def _cli(*arguments, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "drake_smpc", *arguments],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


NO_ACTUATOR_URDF = """<?xml version="1.0"?>
<robot name="bare">
  <link name="base_link"><inertial><mass value="1"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
  </inertial></link>
  <link name="arm"><inertial><mass value="1"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
  </inertial></link>
  <joint name="joint1" type="revolute"><parent link="base_link"/>
    <child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/></joint>
</robot>
"""


@pytest.mark.parametrize(
    "scenario_yaml, params_yaml, message",
    [
        (
            "reference: {offset: [0.5, 0.3, -0.2], colour: red}\n",
            None,
            "unknown field 'reference.colour'; allowed: offset, amplitude, "
            "frequency_hz, phase",
        ),
        (
            "reference: !QuinticWaypoints {waypoints: [[0, 0, 0]], dt: 1}\n",
            None,
            "unknown field 'reference.dt'; allowed: waypoints, "
            "segment_duration_s",
        ),
        (
            "reference: !Spline {waypoints: [[0, 0, 0]]}\n",
            None,
            "'reference' has the unknown type tag !Spline; allowed: "
            "!Sinusoid, !QuinticWaypoints",
        ),
        (
            "reference: !QuinticWaypoints {segment_duration_s: 1.0}\n",
            None,
            "reference.waypoints needs at least one waypoint",
        ),
        (
            "simulator_config: {acuracy: 1.0e-3}\n",
            None,
            "acuracy",
        ),
        (
            "simulator_config: {accuracy: -1.0}\n",
            None,
            "simulator_config.accuracy must be positive",
        ),
        (
            "controller: {name: pd, params: {pd: {kp: [1.0, 2.0]}}}\n",
            None,
            "pd.kp has 2 entries; the arm has 3 joints",
        ),
        (
            "controller: {name: nope}\n",
            None,
            "unknown controller 'nope'",
        ),
        (
            None,
            "cmpc: {cmpc3: {input_weight: 0.1}}\n",
            "unknown CMPC variant 'cmpc.cmpc3'; allowed: cmpc, cmpc-2, cmpc-3",
        ),
        (
            None,
            "cmpc: {cmpc-2: {input_weigth: 0.1}}\n",
            "unknown field 'cmpc.cmpc-2.input_weigth'; did you mean "
            "'input_weight'? allowed: "
            "position_weight, velocity_weight, input_weight, horizon_s",
        ),
        ("plant: [1, 2\n", None, "not valid YAML"),
        (
            "initial_offset: [0.1]\n",
            None,
            "initial_offset has 1 entries; the arm has 3 joints",
        ),
        ("duration_s: -1.0\n", None, "duration_s must be positive"),
        (
            None,
            "auxiliary: {k2: [25.0, -6.0, 10.0]}\n",
            "auxiliary.k2 must be positive",
        ),
        (None, "mpc: {period_s: 0.0}\n", "mpc.period_s must be positive"),
        (
            None,
            "mpc: {horizon_s: 0.045}\n",
            "mpc.horizon_s (0.045) must be a whole number of mpc.period_s",
        ),
        (
            "plant: {model: /no/such/arm.urdf}\n",
            None,
            "plant.model: URDF not found: /no/such/arm.urdf",
        ),
        (
            "plant: {model: ur10}\n",
            None,
            "plant.model 'ur10' is not one of: xmate7pro_like_3dof, "
            "xmate7pro_like, or a path to a .urdf file",
        ),
    ],
)
def test_bad_configuration_is_one_line_and_exit_2(
    tmp_path, run_cli, scenario_yaml, params_yaml, message
):
    arguments = ["simulate", "--out", str(tmp_path / "out")]
    if scenario_yaml is not None:
        (tmp_path / "scenario.yaml").write_text(scenario_yaml)
        arguments += ["--config", str(tmp_path / "scenario.yaml")]
    if params_yaml is not None:
        (tmp_path / "params.yaml").write_text(params_yaml)
        arguments += ["--params", str(tmp_path / "params.yaml")]
    completed = run_cli(arguments)
    assert completed.returncode == 2, completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1, completed.stderr
    assert lines[0].startswith("drake-smpc: error: ")
    assert message in lines[0]
    assert "Traceback" not in completed.stderr
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_urdf_without_transmissions_gets_one_actuator_per_joint(tmp_path):
    # Real descriptions carry no <transmission>: the loader adds the
    # actuators, with the URDF's effort limits.
    from drake_smpc.arm.plant import joint_limits, make_arm_plant

    urdf = tmp_path / "bare.urdf"
    urdf.write_text(NO_ACTUATOR_URDF)
    plant = make_arm_plant(str(urdf))
    assert plant.num_actuators() == 1
    assert joint_limits(plant).effort_nm.tolist() == [10.0]


def test_joint_without_effort_limit_is_rejected(tmp_path):
    from drake_smpc.arm.plant import make_arm_plant

    urdf = tmp_path / "bare.urdf"
    urdf.write_text(NO_ACTUATOR_URDF.replace(' effort="10"', ""))
    with pytest.raises(ConfigError) as error:
        make_arm_plant(str(urdf))
    message = str(error.value)
    assert "joint 'joint1' has no effort limit" in message
    assert "plant.arm.effort_limit_nm" in message
    assert "\n" not in message


def test_unknown_controller_exits_2(tmp_path, run_cli):
    completed = run_cli(["simulate", "--controller", "lqr", "--out", tmp_path])
    assert completed.returncode == 2
    assert "unknown controller 'lqr'; choose one of: sm-atmpc, pd" in (
        completed.stderr
    )


def test_solver_failures_fall_back_and_the_run_goes_on():
    # The fallback's bound below was measured with reconstruction v1's MPC
    # (c = 8, ū = 30 rad/s²); with the default c = 10, ū = 10 the projected
    # reaching law is cut far more and joint 4's nominal error at 1 s is
    # 0.53 rad (issue note).
    params = load_controller_params(PARAMS_DIRECTORY / "reconstruction-v1.yaml")
    params.mpc.osqp.max_iter = 1  # OSQP cannot converge in one iteration
    params.mpc.backup_solver = "none"  # (v1 has none; stated for the test)
    result = simulate(load_scenario("nominal"), params, duration_s=1.0)
    metrics = result.metrics
    assert metrics["status"] == "ok"
    assert metrics["mpc_failures"] == 100  # every solve, t = 0 … 0.99
    assert np.all(result.logs["mpc_success"][1:] == 0.0)
    assert np.all(np.isfinite(result.logs["actuation"]))
    assert np.all(np.isfinite(result.logs["nominal_input"]))
    # The projected terminal controller keeps the nominal arm inside the
    # tightened limits and near the reference (ϑ absorbs what the
    # projection cut, so it does not converge exactly: docs/method.md §3.5).
    tightened = (
        np.asarray(load_scenario("nominal").constraints.velocity_rad_s)
        - params.mpc.velocity_margin_rad_s
    )
    assert np.all(np.abs(result.logs["v_nominal"]) <= tightened[:, None])
    nominal_error = np.abs(result.logs["q_nominal"] - result.logs["q_d"])
    assert nominal_error[:, -1].max() < 0.2


def test_divergence_stops_cleanly_and_exits_3(tmp_path, run_cli):
    # Strong positive velocity feedback makes the PD baseline unstable.
    (tmp_path / "params.yaml").write_text("pd: {kq: [300.0, 300.0, 300.0]}\n")
    out = tmp_path / "out"
    completed = run_cli(
        ["simulate", "--controller", "pd", "--duration", "3", "--no-figures"]
        + ["--params", tmp_path / "params.yaml", "--out", out]
    )
    assert completed.returncode == 3, completed.stderr
    assert "diverged" in completed.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "diverged"
    assert 0.0 < metrics["diverged_at_s"] < 3.0
    assert "far outside its limit" in metrics["divergence_reason"]
    logs = np.load(out / "log.npz")
    assert np.all(np.isfinite(logs["q"]))
    assert logs["time"][-1] <= metrics["diverged_at_s"]
    # Shown as diverged, with no settling figure; the limit violation is
    # the full-rate one (at least what the logs show).
    assert metrics["settling_time_s"] is None
    status = f"DIVERGED at {metrics['diverged_at_s']:.2f} s"
    assert f"status                  {status}" in completed.stdout
    assert "settling time [s]       n/a" in completed.stdout
    sampled = np.abs(logs["v"]).max(axis=1) - 1.5
    assert metrics["max_velocity_violation_rad_s"] >= sampled.max() - 1e-12


def test_a_fixed_step_divergence_names_the_integrator():
    # The disturbance scenario integrates at a derived fixed step: a run
    # that diverges there says so, and what would tell.
    params = load_controller_params()
    params.pd.kq = [300.0, 300.0, 300.0]
    metrics = simulate(
        load_scenario("disturbance"), params, 3.0, controller="pd"
    ).metrics
    assert metrics["status"] == "diverged"
    reason = metrics["divergence_reason"]
    assert "integrated by fixed-step runge_kutta2 at 1 ms" in reason, reason
    assert "use_error_control: true" in reason


def test_figures_show_where_a_run_diverged(monkeypatch, tmp_path):
    from drake_smpc.reporting import plots

    drawn = {}

    def keep(figure, axes, title, path_stem, formats=("png",), **margins):
        drawn[path_stem.name] = (figure, title)
        return []

    monkeypatch.setattr(plots, "finish_figure", keep)
    time = np.linspace(0.0, 0.5, 51)
    logs = {
        "time": time,
        "q": np.ones((3, 51)),
        "q_d": np.zeros((3, 51)),
        "v": np.zeros((3, 51)),
        "v_d": np.zeros((3, 51)),
    }
    labels = ["joint 2", "joint 4", "joint 6"]
    diverged = {"pd": 0.5}
    plots.plot_errors({"pd": logs}, "errors", labels, tmp_path / "e", diverged)
    figure, _ = drawn["e"]
    legend = figure.axes[-1].get_legend().get_texts()
    assert [text.get_text() for text in legend] == [
        "PD (diverged at 0.50 s)",
        "settling band 0.01 rad",
    ]
    from drake_smpc.reporting import run_figure

    def keep_run(figure, path_stem, formats=("png",)):
        drawn[path_stem.name] = (figure, figure._suptitle.get_text())
        return []

    monkeypatch.setattr(run_figure, "save_figure", keep_run)
    limits = np.full(3, 2.0)
    plots.plot_run(logs, limits, limits, "pd", labels, tmp_path / "r",
                   diverged_at_s=0.5)  # fmt: skip
    figure, title = drawn["r"]
    assert title.endswith("DIVERGED at 0.50 s")
    stops = [
        line
        for line in figure.axes[0].get_lines()
        if len(line.get_xdata()) and line.get_xdata()[0] == 0.5
    ]
    assert stops, "no line where the run stopped"


def test_compare_marks_diverged_runs(tmp_path, run_cli):
    (tmp_path / "params.yaml").write_text("pd: {kq: [300.0, 300.0, 300.0]}\n")
    out = tmp_path / "out"
    completed = run_cli(
        ["compare", "--scenario", "nominal", "--controllers", "pd,sm-atmpc"]
        + ["--duration", "1", "--params", tmp_path / "params.yaml"]
        + ["--out", out, "--quiet"]
    )
    assert completed.returncode == 0, completed.stderr
    lines = completed.stdout.splitlines()
    (pd_row,) = [line for line in lines if line.startswith("| pd ")]
    assert "| DIVERGED at " in pd_row and pd_row.split("|")[2].strip() == "–"
    # nominal's row first, then the runs for Fig. 6, 8 and 9 (5 runs in all)
    sm_rows = [line for line in lines if line.startswith("| sm-atmpc ")]
    assert len(sm_rows) == 4
    assert all(row.rstrip().endswith("| ok |") for row in sm_rows)
    assert any(
        line.startswith("1 of 5 runs diverged: pd on nominal at ")
        for line in lines
    ), completed.stdout
    report = (out / "comparison.md").read_text()
    assert "**1 of 5 runs diverged: pd on nominal at " in report


def test_limit_violations_are_checked_at_every_step():
    # Logged every 10 ms, a run misses what happens between samples; the
    # summary's violation is the largest at any integrator step.
    scenario = load_scenario("fast-reference")
    params = load_controller_params(PARAMS_DIRECTORY / "v2-unguarded.yaml")
    result = simulate(scenario, params, duration_s=2.0)
    sampled = (
        np.abs(result.logs["v"])
        - np.asarray(scenario.constraints.velocity_rad_s)[:, None]
    ).max()
    full_rate = result.metrics["max_velocity_violation_rad_s"]
    assert full_rate >= sampled - 1e-12
    assert full_rate > 0.0


def test_completed_runs_say_ok(scenario_run):
    assert scenario_run("nominal").metrics["status"] == "ok"


def test_tube_exit_is_clipped_counted_and_never_nan():
    # 2 % position noise (~0.01 rad) against a 0.01 rad tube: the measured
    # deviation leaves the tube. The artanh ratio is clipped and counted;
    # the barrier's gains then grow so large that the arm is stopped by the
    # divergence guard (or survives): either way no inf/NaN anywhere.
    params = load_controller_params()
    params.auxiliary.tube_amplitude = 0.0
    params.auxiliary.tube_floor = 0.01
    params.auxiliary.tube_clip = 0.05
    result = simulate(load_scenario("noise"), params, duration_s=0.2)
    metrics = result.metrics
    assert metrics["tube_violation_fraction"] > 0.0
    assert np.any(result.logs["tube_clipped"] == 1.0)
    for name in ("q", "v", "actuation", "deviation"):
        assert np.all(np.isfinite(result.logs[name])), name
    assert metrics["status"] in ("ok", "diverged")
    if metrics["status"] == "diverged":
        assert "far outside" in metrics["divergence_reason"]


@pytest.mark.slow
def test_same_config_and_seed_give_bit_identical_logs(tmp_path, run_cli):
    # Two interpreters: determinism across them (hash seeds, the compiled
    # kernels' cache), which one process cannot show. Run "a" and the
    # other seed run in this one, run "b" in a process of its own.
    config = tmp_path / "rough.yaml"
    config.write_text(
        "name: rough\nduration_s: 0.4\nseed: 11\n"
        "disturbance: {amplitude_nm: 2.0}\n"
        "observation_noise: {relative: 0.02}\n"
    )

    def arguments(out, *extra):
        return [
            "simulate", "--no-figures", "--config", str(config), *extra,
            "--out", str(tmp_path / out),
        ]  # fmt: skip

    assert run_cli(arguments("a")).returncode == 0
    # From the checkout's root (run_cli moved into tmp_path), so that the
    # process imports the same drake_smpc as this one.
    assert _cli(*arguments("b"), cwd=REPOSITORY).returncode == 0
    runs = [np.load(tmp_path / label / "log.npz") for label in ("a", "b")]
    assert runs[0].files == runs[1].files
    for name in runs[0].files:
        assert np.array_equal(runs[0][name], runs[1][name]), name
    # A different seed gives a different run.
    assert run_cli(arguments("c", "--seed", "12")).returncode == 0
    assert not np.array_equal(
        np.load(tmp_path / "c" / "log.npz")["q"], runs[0]["q"]
    )


def test_atomic_write_leaves_nothing_behind_on_failure(tmp_path):
    target = tmp_path / "metrics.json"

    def half_write(path):
        path.write_text("{ half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(target, half_write)
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_a_run_without_samples_has_null_metrics_not_an_error():
    from drake_smpc.closed_loop.metrics import SIGNAL_METRICS, compute_metrics

    empty = {name: np.zeros((3, 0)) for name in ("q", "v", "q_d", "actuation")}
    empty["time"] = np.zeros(0)
    metrics = compute_metrics(
        empty, np.full(3, 1.5), np.full(3, 1.5), duration=1.0
    )
    assert metrics == dict.fromkeys(SIGNAL_METRICS)
