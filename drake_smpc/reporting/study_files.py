"""What ``compare`` and ``sweep`` leave on disk, written the same way for
the CLI and for ``results``: every run's files, the report, the figures.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from drake_smpc.config.loading import paper_scenario_names
from drake_smpc.errors import ConfigError
from drake_smpc.io.files import write_json, write_text
from drake_smpc.reporting.figures import write_figures
from drake_smpc.reporting.plots import plot_sweep_distributions
from drake_smpc.reporting.run_files import write_run
from drake_smpc.reporting.tables import markdown_report
from drake_smpc.studies.compare import Comparison
from drake_smpc.studies.sweep.run import load_records, run_sweep
from drake_smpc.studies.sweep.specs import RunSpec
from drake_smpc.studies.sweep.summary import (
    summarize,
    summary_markdown,
    worst_joint_values,
)


def write_comparison(
    comparison: Comparison,
    scenarios: list[str],
    controllers: list[str],
    out: Path,
    command: str,
) -> tuple[dict[str, dict[str, Any]], list[Path]]:
    """Runs every (scenario, controller) pair, writing each run's files
    as it ends (``runs/<scenario>/<controller>/``: an interrupted
    comparison keeps them), then the figures, ``comparison.json`` and
    ``comparison.md``. Returns (metrics by scenario, figure paths)."""
    for scenario in scenarios:
        for controller in controllers:
            result = comparison.run(scenario, controller)
            write_run(
                result,
                out / "runs" / result.metrics["scenario"] / controller,
                figures=False,
            )
    names = list(comparison.results)  # by name (a file's too)
    figure_scenario = "nominal" if "nominal" in names else names[0]
    # A scenario file (a user's), or a shipped one of another arm than the
    # paper's (seven-joint): nothing else runs.
    paper = paper_scenario_names()
    own = any(source not in paper for source in scenarios)
    figures = write_figures(
        comparison, figure_scenario, controllers, out, own_scenario_only=own
    )
    metrics = comparison.metrics(names)
    write_json(out / "comparison.json", metrics)
    write_text(out / "comparison.md", markdown_report(metrics, command))
    return metrics, figures


def check_same_sweep(path: Path, description: dict[str, Any]) -> None:
    """A folder holds one sweep: more runs or controllers may be added, but
    the scenario, seed, duration and draw model must match."""
    if not path.is_file():
        return
    previous = json.loads(path.read_text())
    for key in ("scenario", "seed", "duration_s"):
        if previous.get(key) != description[key]:
            raise ConfigError(
                f"{path.parent} holds a sweep with {key} = "
                f"{previous.get(key)!r}, not {description[key]!r}; use "
                "another --out"
            )
    if previous.get("draw_model") != description["draw_model"]:
        raise ConfigError(
            f"{path.parent} holds a sweep of another draw model (its "
            "sweep.json has it); use another --out"
        )


def write_sweep(
    specs: list[RunSpec],
    description: dict[str, Any],
    out: Path,
    command: str,
    title: str,
    scheduler: str | None = None,
    workers: int = 2,
    progress: Callable[[int, int, str], None] | None = None,
) -> tuple[str, list[str]]:
    """Runs the sweep into ``out`` (resuming: finished runs are kept),
    then writes ``sweep.json``, ``summary.json``, ``summary.md`` and the
    distributions figure. Returns (the Markdown report, the runs computed
    now)."""
    check_same_sweep(out / "sweep.json", description)
    write_json(out / "sweep.json", description)
    computed = run_sweep(
        specs, out, scheduler=scheduler, workers=workers, progress=progress
    )
    records = load_records(out, specs)
    summary = summarize(records)
    write_json(out / "summary.json", summary)
    report = summary_markdown(summary, command)
    write_text(out / "summary.md", report)
    plot_sweep_distributions(
        worst_joint_values(records), title, out / "distributions"
    )
    return report, computed
