"""drake-smpc compare writes the comparison files and figures."""

import json

from drake_smpc.cli import main

FIGURES = (
    "fig5_tracking_errors",
    "fig6_torques_reference_change",
    "fig7_mpc_variants",
    "fig8_disturbance",
    "fig9_noise",
)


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
    assert list(comparison) == ["nominal"]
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
    assert "| sm-atmpc |" in capsys.readouterr().out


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
