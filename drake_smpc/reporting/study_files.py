"""What ``compare`` and ``sweep`` leave on disk besides each run's files:
the report and its figures, written from results the studies made
(``studies.compare``, ``studies.sweep.study``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from drake_smpc.io.files import write_json, write_text
from drake_smpc.reporting.plots import plot_sweep_distributions
from drake_smpc.reporting.tables import markdown_report, summary_markdown


def write_comparison_report(
    metrics: dict[str, dict[str, Any]], command: str, out: Path
) -> None:
    """``comparison.json`` and ``comparison.md`` (metrics by scenario, then
    by controller)."""
    write_json(out / "comparison.json", metrics)
    write_text(out / "comparison.md", markdown_report(metrics, command))


def write_sweep_report(
    summary: dict[str, Any],
    worst_joint_values: dict[str, dict[str, list[float]]],
    drawn_quantities: tuple[str, ...],
    title: str,
    command: str,
    out: Path,
) -> str:
    """``summary.json``, ``summary.md`` and the distributions figure of a
    sweep's summary; returns the Markdown."""
    write_json(out / "summary.json", summary)
    report = summary_markdown(summary, command, drawn_quantities)
    write_text(out / "summary.md", report)
    plot_sweep_distributions(worst_joint_values, title, out / "distributions")
    return report
