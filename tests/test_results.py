"""``drake-smpc results --short``: every study the documentation quotes,
from end to end on a token size, and an index whose every link is a
written file."""

import json
import re

import pytest

from drake_smpc.cli import main


@pytest.mark.slow
def test_results_short_writes_every_linked_file(tmp_path, capsys):
    out = tmp_path / "results"
    assert main(["results", "--short", "--quiet", "--out", str(out)]) == 0
    index = (out / "index.md").read_text()
    links = re.findall(r"\]\(([^)]+)\)", index)
    assert len(links) == 9
    for link in links:
        text = (out / link).read_text()
        assert "Produced by" in text and "|---|" in text, link
    assert "sm-atmpc" in (out / "constraint_study" / "summary.md").read_text()
    # recorded by its path in the repository: a rerun in another checkout
    # (or CI's clean clone) resumes the committed folder instead of refusing
    recorded = json.loads((out / "constraint_study" / "sweep.json").read_text())
    assert recorded["scenario"] == "docs/experiments/constraint-study.yaml"
    for stem in ("fig5_tracking_errors", "fig6_torques_reference_change"):
        assert (out / "comparison" / f"{stem}.png").stat().st_size > 10_000
    assert "six-joint-arm-all-joints" in (out / "arms.md").read_text()
    servo = (out / "servo_scenarios.md").read_text()
    assert "1 kHz with 1 ms latency" in servo and "| nominal |" in servo
    servo_study = json.loads(
        (out / "constraint_study_servo" / "sweep.json").read_text()
    )
    assert servo_study["scenario"] == (
        "docs/experiments/constraint-study-servo.yaml"
    )
    studies = ("sweep_full", "sweep_mass", "sweep_seven_joint")
    for study in (*studies, "constraint_study", "constraint_study_servo"):
        assert (out / study / "distributions.png").is_file()
    assert f"wrote {out}/index.md" in capsys.readouterr().out
