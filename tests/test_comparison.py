"""drake-smpc compare writes the comparison files and figures."""

import json
from pathlib import Path

import pytest

from drake_smpc.cli import main

FIGURES = (
    "fig5_tracking_errors",
    "fig6_torques_reference_change",
    "fig7_mpc_variants",
    "fig8_disturbance",
    "fig9_noise",
)


@pytest.mark.slow
def test_compare_writes_all_files(tmp_path, capsys):
    out = tmp_path / "compare"
    controllers = "sm-atmpc,annc,cmpc,cmpc-2,pd"
    assert (
        main(
            [
                "compare",
                "--controllers",
                controllers,
                "--duration",
                "0.6",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    comparison = json.loads((out / "comparison.json").read_text())
    # Fig. 6, 8 and 9 ran the shipped scenarios for them: saved and said.
    figure_runs = {
        "reference-change": ["annc", "sm-atmpc"],
        "disturbance": ["sm-atmpc"],
        "noise": ["sm-atmpc"],
    }
    assert list(comparison) == ["nominal", *figure_runs]
    for scenario, names in figure_runs.items():
        assert sorted(comparison[scenario]) == names
        for name in names:
            assert (out / "runs" / scenario / name / "metrics.json").exists()
    assert list(comparison["nominal"]) == controllers.split(",")
    for metrics in comparison["nominal"].values():
        assert metrics["duration_s"] == 0.6
    report = (out / "comparison.md").read_text()
    assert "## Scenario `nominal`" in report
    for name in controllers.split(","):
        assert f"| {name} |" in report
    for stem in FIGURES:
        for suffix in (".png", ".svg"):
            assert (out / f"{stem}{suffix}").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "| sm-atmpc |" in printed
    assert (
        "for Fig. 6, 8 and 9 it also ran reference-change (annc, sm-atmpc); "
        "disturbance (sm-atmpc); noise (sm-atmpc)"
    ) in printed
    for name in controllers.split(","):  # every run's own files
        run = out / "runs" / "nominal" / name
        assert (
            json.loads((run / "metrics.json").read_text())
            == (comparison["nominal"][name])
        )
        assert (run / "log.npz").stat().st_size > 1000


def test_compare_takes_a_scenario_file_named_after_its_stem(tmp_path):
    config = tmp_path / "slow-wave.yaml"
    config.write_text("reference: {frequency_hz: 0.1}\n")
    out = tmp_path / "compare"
    arguments = ["compare", "--config", str(config), "--controllers", "pd"]
    assert main([*arguments, "--duration", "0.2", "--out", str(out)]) == 0
    comparison = json.loads((out / "comparison.json").read_text())
    assert list(comparison) == ["slow-wave"]
    assert comparison["slow-wave"]["pd"]["scenario"] == "slow-wave"


def test_compare_of_a_users_arm_runs_only_its_scenario(tmp_path):
    # Fig. 6, 8 and 9 come from the shipped arm's scenarios: for a user's
    # scenario file nothing else is run, and only the figures it supports
    # are drawn (its reference has no waypoints, no disturbance, no noise).
    config = (
        Path(__file__).resolve().parents[1] / "examples" / "six_joint_arm.yaml"
    )
    out = tmp_path / "compare"
    arguments = ["compare", "--config", str(config), "--controllers"]
    arguments += ["sm-atmpc,cmpc", "--duration", "0.3", "--out", str(out)]
    assert main(arguments) == 0
    comparison = json.loads((out / "comparison.json").read_text())
    assert list(comparison) == ["six-joint-arm"]
    assert [p.name for p in (out / "runs").iterdir()] == ["six-joint-arm"]
    figures = sorted(p.stem for p in out.glob("fig*.png"))
    assert figures == ["fig5_tracking_errors", "fig7_mpc_variants"]


def test_compare_of_a_users_file_draws_its_own_robustness_figure(tmp_path):
    config = tmp_path / "windy.yaml"
    config.write_text("disturbance: {amplitude_nm: 2.0}\n")
    out = tmp_path / "compare"
    arguments = ["compare", "--config", str(config), "--controllers"]
    arguments += ["sm-atmpc", "--duration", "0.2", "--out", str(out)]
    assert main(arguments) == 0
    assert [p.name for p in (out / "runs").iterdir()] == ["windy"]
    figures = sorted(p.stem for p in out.glob("fig*.png"))
    assert figures == ["fig5_tracking_errors", "fig8_windy"]


def test_compare_rejects_an_unknown_controller(tmp_path, capsys):
    assert (
        main(
            [
                "compare",
                "--controllers",
                "sm-atmpc,mystery",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    assert "unknown controller 'mystery'" in capsys.readouterr().err
