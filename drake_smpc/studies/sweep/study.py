"""A sweep from start to end: its runs (resumed), their summary, and the
report ``reporting.study_files`` writes from it."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from drake_smpc.errors import ConfigError
from drake_smpc.io.files import write_json
from drake_smpc.reporting.study_files import write_sweep_report
from drake_smpc.studies.sweep.run import load_records, run_sweep
from drake_smpc.studies.sweep.specs import DRAWN_QUANTITIES, RunSpec
from drake_smpc.studies.sweep.summary import summarize, worst_joint_values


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


def run_sweep_study(
    specs: list[RunSpec],
    description: dict[str, Any],
    out: Path,
    command: str,
    title: str,
    scheduler: str | None = None,
    workers: int = 2,
    progress: Callable[[int, int, str], None] | None = None,
    on_start: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[str, list[str]]:
    """Runs the sweep into ``out`` (resuming: finished runs are kept),
    then writes ``sweep.json`` (with where this invocation's runs went,
    ``execution``, when some ran), ``summary.json``, ``summary.md`` and
    the distributions figure. Returns (the Markdown
    report, the runs computed now). ``on_start``: as ``run_sweep``'s."""
    check_same_sweep(out / "sweep.json", description)
    write_json(out / "sweep.json", description)
    executions: list[dict[str, Any]] = []

    def started(execution: dict[str, Any]) -> None:
        executions.append(execution)
        if on_start is not None:
            on_start(execution)

    computed = run_sweep(
        specs,
        out,
        scheduler=scheduler,
        workers=workers,
        progress=progress,
        on_start=started,
    )
    if executions:  # sweep.json records where this invocation's runs went
        write_json(
            out / "sweep.json", {**description, "execution": executions[0]}
        )
    records = load_records(out, specs)
    report = write_sweep_report(
        summarize(records),
        worst_joint_values(records),
        DRAWN_QUANTITIES,
        title,
        command,
        out,
    )
    return report, computed
