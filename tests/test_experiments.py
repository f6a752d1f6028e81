"""Every docs/experiments script runs, on a short setting (the README cites
their figures; a rename in the package must not break them silently).

The scripts run in this process (``runpy``) with
``DRAKE_SMPC_EXPERIMENT_SMOKE=1``, which shortens their runs to seconds;
the constraint study on one draw and one worker (in this process). Each
must finish and print its table; their YAML files must load.
"""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.config.loading import (
    load_controller_params,
    load_scenario_file,
)

EXPERIMENTS = Path(__file__).resolve().parent.parent / "docs" / "experiments"
IN_PROCESS = {
    "blind_interval.py": [],
    "gamma_f_scan.py": [],
    "integrators.py": ["0.05"],
    "integrator_agreement.py": [
        "--servo", "--scenarios", "nominal", "--duration", "0.05"
    ],
    "learned_inertia.py": [],
    "osqp_workspace.py": [],
    "sparse_qp.py": [],
    "time_budget.py": ["nominal"],
    "trampolines.py": [],
}


def test_every_script_is_covered():
    covered = {
        *IN_PROCESS,
        "constraint_study.py",
        "servo_study.py",
        "metrics_drift.py",
        "log_identity.py",
        "golden_logs.py",  # tests/test_golden.py
    }
    assert {path.name for path in EXPERIMENTS.glob("*.py")} == covered


@pytest.mark.parametrize("script", sorted(IN_PROCESS))
def test_experiment_runs(script, monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("DRAKE_SMPC_EXPERIMENT_SMOKE", "1")
    monkeypatch.chdir(tmp_path)
    path = EXPERIMENTS / script
    monkeypatch.setattr(sys, "argv", [str(path), *IN_PROCESS[script]])
    runpy.run_path(str(path), run_name="__main__")
    printed = capsys.readouterr().out
    assert len(printed.strip().splitlines()) >= 2, printed


def _compare_folder(root: Path, settling: float) -> Path:
    run = root / "runs" / "nominal" / "sm-atmpc"
    run.mkdir(parents=True)
    metrics = {
        "settling_time_s": [settling, 0.3, 0.3],
        "steady_rmse_rad": [1e-4, 1e-4, 1e-4],
        "wall_time_s": 1.0,
    }
    (run / "metrics.json").write_text(json.dumps(metrics))
    return root


def test_metrics_drift_reports_the_difference(monkeypatch, capsys, tmp_path):
    old = _compare_folder(tmp_path / "old", 0.30)
    new = _compare_folder(tmp_path / "new", 0.32)
    path = EXPERIMENTS / "metrics_drift.py"
    monkeypatch.setattr(sys, "argv", [str(path), str(old), str(new)])
    runpy.run_path(str(path), run_name="__main__")
    printed = capsys.readouterr().out
    assert "settling_time_s" in printed and "0.0200 s" in printed, printed


def test_constraint_study_runs_one_draw(monkeypatch, capsys, tmp_path):
    path = EXPERIMENTS / "constraint_study.py"
    arguments = ["--draws", "1", "--duration", "0.2", "--workers", "1"]
    arguments += ["--controllers", "sm-atmpc", "--out", str(tmp_path / "s")]
    monkeypatch.setattr(sys, "argv", [str(path), *arguments])
    with pytest.raises(SystemExit) as exit_status:
        runpy.run_path(str(path), run_name="__main__")
    assert exit_status.value.code == 0
    assert (tmp_path / "s" / "records.jsonl").read_text().strip()
    assert (tmp_path / "s" / "distributions.png").is_file()
    assert '"sm-atmpc"' in capsys.readouterr().out


def test_servo_study_runs_one_draw_per_setting(monkeypatch, capsys, tmp_path):
    path = EXPERIMENTS / "servo_study.py"
    arguments = ["--draws", "1", "--duration", "0.05", "--workers", "1"]
    arguments += ["--periods-ms", "1,4", "--out", str(tmp_path / "s")]
    monkeypatch.setattr(sys, "argv", [str(path), *arguments])
    runpy.run_path(str(path), run_name="__main__")
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["T1ms-d1-differentiated"]["sm-atmpc"]["draws"] == 1
    # 4 ms does not divide the MPC's 10 ms: refused, with the reason
    refused = summary["T4ms-d1-measured"]["cmpc"]["refused"]
    assert "servo.period_s" in refused
    assert (tmp_path / "s" / "margin_map.png").is_file()
    printed = capsys.readouterr().out
    assert "| T1ms-d1-differentiated | sm-atmpc | 1 |" in printed


def test_experiment_files_load():
    load_scenario_file(EXPERIMENTS / "constraint-study.yaml")
    for name in ("gamma_f_1000.yaml", "soft_constraints.yaml"):
        load_controller_params(EXPERIMENTS / name)


def test_log_identity_finds_no_difference_and_one(monkeypatch, tmp_path):
    """Two runs of the same checkout compare equal; a changed array and a
    changed metric are both found (exit 1)."""
    monkeypatch.setenv("DRAKE_SMPC_EXPERIMENT_SMOKE", "1")
    path = str(EXPERIMENTS / "log_identity.py")
    script = runpy.run_path(path)
    for label in ("a", "b"):
        script["run"](tmp_path / label)
    assert script["compare"](tmp_path / "a", tmp_path / "b") == 0
    changed = tmp_path / "b" / "nominal" / "pd.npz"
    with np.load(changed) as logs:
        arrays = dict(logs)
    arrays["q"] = arrays["q"] + 1e-15
    np.savez(changed, **arrays)
    assert script["compare"](tmp_path / "a", tmp_path / "b") == 1
    # drift: zero for equal metrics, the size of a change where there is one
    assert script["drift"](tmp_path / "a", tmp_path / "b")["rmse_rad"][0] == 0
    metrics_path = changed.with_suffix(".json")
    metrics = json.loads(metrics_path.read_text())
    metrics["settling_time_s"][0] += 0.02
    metrics["rmse_rad"][1] *= 1.05
    metrics_path.write_text(json.dumps(metrics))
    worst = script["drift"](tmp_path / "a", tmp_path / "b")
    assert worst["settling_time_s"][0] == pytest.approx(0.02)
    assert worst["rmse_rad"] == (pytest.approx(0.05), "nominal/pd")


def test_the_blind_interval_bound_is_what_method_md_quotes():
    # docs/method.md §15 "What a sampled loop cannot keep" quotes these.
    script = runpy.run_path(str(EXPERIMENTS / "blind_interval.py"))
    scenario = script["user_scenario"]()
    reach, room, labels = script["blind_interval_reach"](scenario, 601)
    assert labels == ["joint 2", "joint 4", "joint 6"]
    np.testing.assert_allclose(reach, [26.6, 117.0, 247.4], rtol=0.01)
    np.testing.assert_allclose(room, 0.188, atol=1e-3)
    # at 1 kHz with 1 ms latency joint 6 gains 0.49 rad/s, the room 0.19
    assert reach[2] * 0.002 > 2.5 * room[2]
