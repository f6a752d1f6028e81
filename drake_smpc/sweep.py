"""Monte Carlo robustness sweeps on Dask distributed.

``draw_runs`` draws N arms (and, if the draw model says so, references)
from a draw model (``draw_model.py``, typed YAML); run i is fully
determined by (seed, i): its plant draw and its own seed for the random
disturbance and noise. Every controller meets the same N arms (paired
comparison). Each run is a small, picklable ``RunSpec``; the worker that
gets it loads the scenario, builds its own diagram and simulates it —
diagrams, plants and programs never travel. The client writes one result
file per run as it finishes (temporary name + rename), so a killed sweep
loses nothing and the same command resumes, skipping finished runs.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import sys
import time as wall_clock
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from drake_smpc.config import (
    Scenario,
    Sinusoid,
    controller_params_for,
    load_scenario_source,
    validate_plant_options,
)
from drake_smpc.controllers import (
    ControllerEntry,
    register_controller,
    registered_controllers,
)
from drake_smpc.draw_model import (
    DrawModel,
    DrawnSinusoid,
    draw_reference,
    load_draw_model,
    sample,
    sample_scalar,
    start_offset_inside,
)
from drake_smpc.errors import ConfigError
from drake_smpc.run_files import write_json

if TYPE_CHECKING:
    from drake_smpc.diagram import ClosedLoop

SCHEDULER_TIMEOUT_S = 5
TIMING_METRICS = ("wall_time_s", "realtime_factor", "mpc_solve_time_s")
SETTLE_BY_S = 2.0
# The drawn plant quantities (RunSpec fields) the summary correlates the
# worst joint's settling time with.
DRAWN_QUANTITIES = (
    "mass_scale",
    "payload_kg",
    "damping_scale",
    "gravity_compensation",
)


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs (small and picklable). ``reference``,
    ``gravity_compensation`` and ``initial_offset`` None keep the
    scenario's."""

    index: int
    controller: str
    scenario: str
    seed: int
    mass_scale: float
    payload_kg: float
    damping_scale: float
    initial_offset: tuple[float, ...] | None
    duration_s: float | None = None
    params_file: str | None = None
    gravity_compensation: float | None = None
    reference: DrawnSinusoid | None = None

    @property
    def name(self) -> str:
        return f"{self.controller}/run-{self.index:04d}"


def draw_runs(
    scenario_name: str,
    runs: int,
    seed: int,
    controllers: list[str],
    model: DrawModel | None = None,
    duration_s: float | None = None,
    params_file: str | None = None,
) -> list[RunSpec]:
    """The sweep's runs, run index-major (each index for every controller).

    Run i draws from the generator seeded [seed, i], in this order: mass
    scale, payload, damping scale, each joint's initial offset, the run's
    seed, then (where the model has them) the gravity compensation and the
    reference (draw_model's module docstring says why this order keeps old
    sweeps' draws)."""
    if runs < 1:
        raise ConfigError(f"--runs must be ≥ 1, got {runs}")
    if seed < 0:
        raise ConfigError(f"--seed must be ≥ 0, got {seed}")
    model = model or load_draw_model("full")
    scenario = load_scenario_source(scenario_name)
    specs = []
    for index in range(runs):
        draw = _draw(model, scenario, np.random.default_rng([seed, index]))
        for controller in controllers:
            specs.append(
                RunSpec(
                    index=index,
                    controller=controller,
                    scenario=scenario_name,
                    duration_s=duration_s,
                    params_file=params_file,
                    **draw,
                )
            )
    return specs


def _draw(
    model: DrawModel, scenario: Scenario, generator: np.random.Generator
) -> dict[str, Any]:
    """One run's draw (RunSpec's fields) from its own generator."""
    joints = len(scenario.initial_offset)
    draw: dict[str, Any] = {
        "mass_scale": sample_scalar(model.mass_scale, generator),
        "payload_kg": sample_scalar(model.payload_kg, generator),
        "damping_scale": sample_scalar(model.damping_scale, generator),
    }
    offset = None
    if model.initial_offset_rad is not None:
        offset = sample(model.initial_offset_rad, generator, joints)
    draw["seed"] = int(generator.integers(0, 2**31 - 1))
    if model.gravity_compensation is not None:
        draw["gravity_compensation"] = sample_scalar(
            model.gravity_compensation, generator
        )
    if model.reference is not None:
        position = np.asarray(scenario.constraints.position_rad, dtype=float)
        velocity = np.asarray(scenario.constraints.velocity_rad_s, dtype=float)
        reference = draw_reference(
            model.reference, generator, position, velocity
        )
        draw["reference"] = reference
        offset = start_offset_inside(
            reference,
            np.zeros(joints) if offset is None else offset,
            position,
            model.reference.start_inside_limits_rad,
        )
    draw["initial_offset"] = (
        None if offset is None else tuple(float(v) for v in offset)
    )
    return draw


def run_one(
    spec: RunSpec, controllers: dict[str, ControllerEntry] | None = None
) -> dict[str, Any]:
    """Simulates one run (on whichever process calls it) → its record.

    The diagram of (scenario, controller, parameters) is built once per
    process and reused: a draw only sets the ClosedLoop's plant options
    (applied per Context), initial state and seed. ``controllers``:
    registered (user) controllers the run may need; a Dask worker process
    registers them before it builds the loop."""
    from drake_smpc.diagram import initial_state
    from drake_smpc.simulation import simulate_closed_loop

    known = registered_controllers()
    for name, entry in (controllers or {}).items():
        if name not in known:
            register_controller(
                name,
                entry.build,
                models_gravity=entry.models_gravity,
                validate=entry.validate,
                summary=entry.summary,
            )
    scenario = _drawn_scenario(spec)
    if spec.reference is None:
        built = _closed_loop(
            spec.scenario, spec.controller, spec.params_file, spec.duration_s
        )
    else:  # the reference is part of the diagram: a build of its own
        built = _build(
            scenario, spec.controller, spec.params_file, spec.duration_s
        )
    closed_loop = dataclasses.replace(
        built,
        initial_state=initial_state(scenario, built.reference),
        seed=scenario.seed,
        plant_options=scenario.plant,
    )
    closed_loop.check_initial_state(scenario)
    result = simulate_closed_loop(
        closed_loop, scenario, duration_s=spec.duration_s
    )
    return {"run": asdict(spec), "metrics": result.metrics}


def _drawn_scenario(spec: RunSpec) -> Scenario:
    """The spec's scenario with the draw's seed, arm and initial offset."""
    scenario = load_scenario_source(spec.scenario)
    scenario.seed = spec.seed
    scenario.plant.mass_scale = spec.mass_scale
    scenario.plant.payload_kg = spec.payload_kg
    scenario.plant.damping_scale = spec.damping_scale
    if spec.gravity_compensation is not None:
        scenario.plant.gravity_compensation = spec.gravity_compensation
    if spec.initial_offset is not None:
        scenario.initial_offset = list(spec.initial_offset)
    if spec.reference is not None:
        scenario.reference = Sinusoid(
            offset=list(spec.reference.offset),
            amplitude=list(spec.reference.amplitude),
            frequency_hz=spec.reference.frequency_hz,
            phase=list(spec.reference.phase),
        )
    validate_plant_options(scenario.plant)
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
    from drake_smpc.diagram import build_closed_loop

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


@dataclass
class SweepProgress:
    """Prints "runs done/total, ETA" to stderr (on a terminal)."""

    total: int
    enabled: bool
    done: int = 0
    start: float = field(default_factory=wall_clock.perf_counter)

    def advance(self, name: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        elapsed = wall_clock.perf_counter() - self.start
        remaining = elapsed / self.done * (self.total - self.done)
        sys.stderr.write(
            f"\r{self.done}/{self.total} runs ({self.done / self.total:.0%})"
            f", ETA {remaining:5.0f} s, last {name:<24}"
        )
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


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


def run_sweep(
    specs: list[RunSpec],
    out: Path,
    scheduler: str | None = None,
    workers: int = 2,
    progress: bool = False,
    on_result: Callable[[RunSpec], None] | None = None,
) -> list[str]:
    """Runs every spec without a result file on Dask; returns the names of
    the runs computed now (finished ones are skipped)."""
    pending = [s for s in specs if not _finished(result_path(out, s))]
    computed: list[str] = []
    if not pending:
        return computed
    from dask.distributed import as_completed

    client, cluster = _client(scheduler, workers)
    tracker = SweepProgress(len(pending), progress)
    try:
        used = {spec.controller for spec in pending}
        futures = client.map(
            run_one,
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
            spec = by_key[future.key]
            _write_record(result_path(out, spec), future.result())
            computed.append(spec.name)
            tracker.advance(spec.name)
            if on_result is not None:
                on_result(spec)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return computed


def load_records(out: Path, specs: list[RunSpec]) -> list[dict[str, Any]]:
    return [json.loads(result_path(out, s).read_text()) for s in specs]


def comparable(metrics: dict[str, Any]) -> dict[str, Any]:
    """The metrics without wall-clock fields (those differ run to run)."""
    return {k: v for k, v in metrics.items() if k not in TIMING_METRICS}


def _quantiles(values: list[float | None]) -> dict[str, float] | None:
    """p05 / p50 / p95 / max of the runs that have the value (a run without
    samples after 2 s has no steady RMSE)."""
    values = [value for value in values if value is not None]
    if not values:
        return None
    array = np.asarray(values)
    return {
        "p05": float(np.percentile(array, 5)),
        "p50": float(np.percentile(array, 50)),
        "p95": float(np.percentile(array, 95)),
        "max": float(array.max()),
    }


def records_by_controller(
    records: list[dict[str, Any]],
) -> dict[str, list[dict[str, Any]]]:
    """controller → its run records (run spec and metrics), in order."""
    by_controller: dict[str, list[dict[str, Any]]] = {}
    for record in records:
        by_controller.setdefault(record["run"]["controller"], []).append(record)
    return by_controller


def metrics_by_controller(
    records: list[dict[str, Any]],
) -> dict[str, list[dict[str, Any]]]:
    """controller → the metrics of its runs, in record order."""
    return {
        controller: [record["metrics"] for record in runs]
        for controller, runs in records_by_controller(records).items()
    }


def worst_joint_values(
    records: list[dict[str, Any]],
) -> dict[str, dict[str, list[float]]]:
    """controller → the worst joint's settling time and steady RMSE, per
    run (what the summary's quantiles and the distribution plots show)."""
    return {
        controller: {
            key: [None if m[key] is None else max(m[key]) for m in runs]
            for key in ("settling_time_s", "rmse_steady_rad")
        }
        for controller, runs in metrics_by_controller(records).items()
    }


def _correlation(first: list[float], second: list[float]) -> float | None:
    """Pearson's r; None where it is undefined (fewer than 3 runs, or a
    quantity that was not drawn and so does not vary)."""
    if any(value is None for value in first):
        return None
    x, y = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if len(x) < 3 or np.ptp(x) == 0.0 or np.ptp(y) == 0.0:
        return None
    return float(np.corrcoef(x, y)[0, 1])


def sensitivity(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per controller: which joint settles last (counts by joint name,
    "joint 4"), Pearson's r of the worst joint's
    settling time with each drawn quantity, and how often and by how much
    the velocity limit was exceeded."""
    report = {}
    for controller, runs in records_by_controller(records).items():
        runs = [r for r in runs if r["metrics"]["settling_time_s"] is not None]
        if not runs:
            continue
        settling = [r["metrics"]["settling_time_s"] for r in runs]
        worst = [max(values) for values in settling]
        slowest: dict[str, int] = {}
        for run, values in zip(runs, settling, strict=True):
            index = int(np.argmax(values))
            names = run["metrics"].get("joints")
            joint = names[index] if names else f"joint index {index}"
            slowest[joint] = slowest.get(joint, 0) + 1
        excess = [r["metrics"]["max_velocity_violation_rad_s"] for r in runs]
        report[controller] = {
            "slowest_joint_counts": dict(sorted(slowest.items())),
            "settling_correlation": {
                name: _correlation([r["run"].get(name) for r in runs], worst)
                for name in DRAWN_QUANTITIES
            },
            "velocity_limit_exceeded_runs": int(sum(e > 0 for e in excess)),
            "max_velocity_violation_rad_s": float(max(excess)),
        }
    return report


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per controller: shares of runs that settle by 2 s, keep the limits,
    keep the tube; quantiles of the worst joint's settling time and steady
    RMSE."""
    worst = worst_joint_values(records)
    sensitivities = sensitivity(records)
    summary = {}
    for controller, runs in metrics_by_controller(records).items():
        settling = worst[controller]["settling_time_s"]
        rmse = worst[controller]["rmse_steady_rad"]
        tubes = [m["tube_violation_fraction"] for m in runs]
        summary[controller] = {
            "runs": len(runs),
            # A settling time equal to the duration means "never settled".
            "settled_by_2s": float(
                np.mean(
                    [
                        s is not None
                        and s <= SETTLE_BY_S
                        and s < m["duration_s"]
                        and m["status"] == "ok"
                        for s, m in zip(settling, runs, strict=True)
                    ]
                )
            ),
            "limits_kept": float(
                np.mean(
                    [
                        m["max_position_violation_rad"] == 0.0
                        and m["max_velocity_violation_rad_s"] == 0.0
                        for m in runs
                    ]
                )
            ),
            "tube_kept": None
            if tubes[0] is None
            else float(np.mean([t == 0.0 for t in tubes])),
            "diverged": int(sum(m["status"] != "ok" for m in runs)),
            # Runs whose reference left the limits (a drawn one may).
            "reference_outside_limits_runs": int(
                sum(m.get("reference_outside_limits_s", 0.0) > 0 for m in runs)
            ),
            "settling_time_s": _quantiles(settling),
            "rmse_steady_rad": _quantiles(rmse),
            "sensitivity": sensitivities.get(controller),
        }
    return summary


def _quantile_text(quantiles: dict[str, float] | None, digits: str) -> str:
    if quantiles is None:
        return "–"
    return " / ".join(format(value, digits) for value in quantiles.values())


def summary_markdown(summary: dict[str, Any], command: str) -> str:
    lines = [
        "# Monte Carlo sweep",
        "",
        f"Produced by `{command}`. Settling time and steady RMSE are the",
        "worst joint's; quantiles over the runs (p05 / p50 / p95 / max).",
        "",
        "| controller | runs | settle ≤ 2 s | limits kept | tube kept "
        "| diverged | settling time [s] | steady RMSE [rad] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for controller, entry in summary.items():
        tube = entry["tube_kept"]
        settling = entry["settling_time_s"]
        rmse = entry["rmse_steady_rad"]
        lines.append(
            f"| {controller} | {entry['runs']} "
            f"| {entry['settled_by_2s']:.0%} | {entry['limits_kept']:.0%} "
            f"| {'–' if tube is None else f'{tube:.0%}'} "
            f"| {entry['diverged']} "
            f"| {_quantile_text(settling, '.2f')} "
            f"| {_quantile_text(rmse, '.1e')} |"
        )
    lines += [
        "",
        "What the worst settling time depends on: Pearson's r with each drawn",
        "quantity (– where it was not drawn), which joint settles last",
        "(joint: count), and the runs that",
        "exceed the velocity limit.",
        "",
        "| controller | "
        + " | ".join(f"r({name})" for name in DRAWN_QUANTITIES)
        + " | last to settle | q̇ limit exceeded (max) |",
        "|---|" + "---|" * (len(DRAWN_QUANTITIES) + 2),
    ]
    for controller, entry in summary.items():
        found = entry["sensitivity"]
        if found is None:
            continue
        correlations = " | ".join(
            "–" if r is None else f"{r:+.2f}"
            for r in found["settling_correlation"].values()
        )
        slowest = ", ".join(
            f"{joint}: {count}"
            for joint, count in found["slowest_joint_counts"].items()
        )
        lines.append(
            f"| {controller} | {correlations} | {slowest} "
            f"| {found['velocity_limit_exceeded_runs']} "
            f"({found['max_velocity_violation_rad_s']:.3f} rad/s) |"
        )
    return "\n".join(lines) + "\n"


def sweep_description(
    scenario: str,
    runs: int,
    seed: int,
    controllers: list[str],
    duration_s: float | None,
    model: DrawModel,
) -> dict[str, Any]:
    """What identifies a sweep (stored as sweep.json, checked on resume),
    in its JSON form (tuples as lists) so it compares with a stored one."""
    description = {
        "scenario": scenario,
        "runs": runs,
        "seed": seed,
        "controllers": controllers,
        "duration_s": duration_s,
        "draw_model": yaml_dump_typed(model),
    }
    return json.loads(json.dumps(description))
