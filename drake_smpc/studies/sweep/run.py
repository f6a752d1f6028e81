"""Running a sweep: each run in a Dask worker (or in-process), its record
written as it ends, so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import dataclasses
import functools
import json
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from drake_smpc.closed_loop.registry import (
    ControllerEntry,
    register_entry,
    registered_controllers,
)
from drake_smpc.config.loading import (
    controller_params_for,
    load_scenario_source,
)
from drake_smpc.config.scenario import Scenario
from drake_smpc.errors import ConfigError, warnings_as_lines
from drake_smpc.io.files import write_json
from drake_smpc.studies.sweep.specs import RunSpec

if TYPE_CHECKING:
    from drake_smpc.closed_loop.diagram import ClosedLoop


SCHEDULER_TIMEOUT_S = 5


def run_one(
    spec: RunSpec, controllers: dict[str, ControllerEntry] | None = None
) -> dict[str, Any]:
    """Simulates one run (on whichever process calls it) → its record.

    The diagram of (scenario, controller, parameters) is built once per
    process and reused: a draw only sets the ClosedLoop's plant options
    (applied per Context), initial state and seed. ``controllers``:
    registered (user) controllers the run may need; a Dask worker process
    registers them before it builds the loop."""
    from drake_smpc.closed_loop.diagram import RunConditions
    from drake_smpc.closed_loop.simulation import simulate_closed_loop

    known = registered_controllers()
    for name, entry in (controllers or {}).items():
        if name not in known:
            register_entry(entry)
    scenario = _drawn_scenario(spec)
    if spec.draw.reference is None:
        built = _closed_loop(
            spec.scenario, spec.controller, spec.params_file, spec.duration_s
        )
    else:  # the reference is part of the diagram: a build of its own
        built = _build(
            scenario, spec.controller, spec.params_file, spec.duration_s
        )
    closed_loop = dataclasses.replace(
        built, conditions=RunConditions.of(scenario, built.reference)
    )
    closed_loop.check_initial_state()
    result = simulate_closed_loop(
        closed_loop, scenario, duration_s=spec.duration_s
    )
    return {"run": asdict(spec), "metrics": result.metrics}


def _drawn_scenario(spec: RunSpec) -> Scenario:
    """The spec's scenario under its draw (seed, arm, initial offset,
    reference)."""
    scenario = spec.draw.scenario_from(load_scenario_source(spec.scenario))
    scenario.plant.validate()
    return scenario


@functools.lru_cache(maxsize=8)
def _closed_loop(
    scenario_source: str,
    controller: str,
    params_file: str | None,
    duration_s: float | None,
) -> ClosedLoop:
    """The closed loop a process builds once and reuses for every draw
    (of a model that keeps the scenario's reference)."""
    scenario = load_scenario_source(scenario_source)
    return _build(scenario, controller, params_file, duration_s)


def _build(
    scenario: Scenario,
    controller: str,
    params_file: str | None,
    duration_s: float | None,
) -> ClosedLoop:
    """A sweep's closed loop. A reference outside the limits is one of the
    draws, not news: no warning line per run (metrics.json's
    ``reference_outside_limits_s`` records it)."""
    from drake_smpc.closed_loop.diagram import build_closed_loop

    params = controller_params_for(scenario, params_file)
    return build_closed_loop(
        scenario,
        params,
        controller=controller,
        duration_s=duration_s,
        warn_infeasible_reference=False,
    )


def result_path(out: Path, spec: RunSpec) -> Path:
    return out / "runs" / spec.controller / f"run-{spec.index:04d}.json"


def _finished(path: Path) -> bool:
    try:
        return "metrics" in json.loads(path.read_text())
    except (OSError, ValueError):
        return False


def _write_record(path: Path, record: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, record, indent=1)


def _run_one_in_worker(
    spec: RunSpec, controllers: dict[str, ControllerEntry] | None = None
) -> dict[str, Any]:
    """``run_one`` in a Dask worker, whose warnings print as the CLI's
    one-line form."""
    with warnings_as_lines():
        return run_one(spec, controllers)


def _client(scheduler: str | None, workers: int):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S), None
        except (OSError, TimeoutError) as error:
            raise ConfigError(
                f"--scheduler {scheduler}: no Dask scheduler answered within "
                f"{SCHEDULER_TIMEOUT_S} s ({type(error).__name__})"
            ) from None
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
    )
    return Client(cluster), cluster


def execution_of(client, cluster, runs: int) -> dict[str, Any]:
    """Where ``runs`` runs go: ``in-process`` (no Dask), a ``local`` Dask
    cluster this sweep started, or a ``remote`` scheduler; its address,
    worker processes and threads, and the dashboard's link."""
    if client is None:
        return {"kind": "in-process", "runs": runs, "workers": 1}
    workers = client.scheduler_info().get("workers", {})
    return {
        "kind": "remote" if cluster is None else "local",
        "runs": runs,
        "scheduler": client.scheduler.address,
        "workers": len(workers),
        "threads": sum(w.get("nthreads", 1) for w in workers.values()),
        "dashboard": client.dashboard_link,
    }


def execution_line(execution: dict[str, Any]) -> str:
    """One line for the terminal: where a sweep's runs go."""
    runs = execution["runs"]
    if execution["kind"] == "in-process":
        return f"sweep: {runs} runs in this process, one after another"
    where = (
        "a local Dask cluster"
        if execution["kind"] == "local"
        else f"the Dask scheduler at {execution['scheduler']}"
    )
    return (
        f"sweep: {runs} runs on {where} of {execution['workers']} worker "
        f"processes ({execution['threads']} threads); dashboard "
        f"{execution['dashboard']}"
    )


def run_sweep(
    specs: list[RunSpec],
    out: Path,
    scheduler: str | None = None,
    workers: int = 2,
    progress: Callable[[int, int, str], None] | None = None,
    on_result: Callable[[RunSpec], None] | None = None,
    on_start: Callable[[dict[str, Any]], None] | None = None,
) -> list[str]:
    """Runs every spec without a result file on Dask; returns the names of
    the runs computed now (finished ones are skipped). ``progress(done,
    total, name)``, if given, is called with 0 when the runs start and as
    each run ends (the CLI draws a ``ProgressBar`` of runs with it; its
    clock starts at the start). ``on_start(execution)`` is told where the
    runs go (``execution_of``) before they do. ``workers=0`` without a
    scheduler runs them one after another in this process, without Dask
    (the same records: each run is fixed by its spec)."""
    pending = [s for s in specs if not _finished(result_path(out, s))]
    computed: list[str] = []
    if not pending:
        return computed

    def started(client, cluster) -> None:
        if on_start is not None:
            on_start(execution_of(client, cluster, len(pending)))
        if progress is not None:
            progress(0, len(pending), "")

    def finished(spec: RunSpec, record: dict[str, Any]) -> None:
        _write_record(result_path(out, spec), record)
        computed.append(spec.name)
        if progress is not None:
            progress(len(computed), len(pending), spec.name)
        if on_result is not None:
            on_result(spec)

    if scheduler is None and workers == 0:
        started(None, None)
        for spec in pending:
            finished(spec, run_one(spec))
        return computed
    from dask.distributed import as_completed

    client, cluster = _client(scheduler, workers)
    try:
        started(client, cluster)
        used = {spec.controller for spec in pending}
        futures = client.map(
            _run_one_in_worker,
            pending,
            key=[f"drake-smpc-{s.name}" for s in pending],
            pure=False,
            controllers={
                name: entry
                for name, entry in registered_controllers().items()
                if name in used
            },
        )
        by_key = {
            future.key: spec
            for future, spec in zip(futures, pending, strict=True)
        }
        for future in as_completed(futures):
            finished(by_key[future.key], future.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return computed


def load_records(out: Path, specs: list[RunSpec]) -> list[dict[str, Any]]:
    return [json.loads(result_path(out, s).read_text()) for s in specs]
