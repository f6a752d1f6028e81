"""A sweep's summary: per-controller quantiles, success rates and
sensitivities (``reporting.tables.summary_markdown`` words it).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from drake_smpc.closed_loop.metrics import quantiles
from drake_smpc.studies.sweep.draws import (
    DrawModel,
)
from drake_smpc.studies.sweep.specs import DRAWN_QUANTITIES

TIMING_METRICS = ("wall_time_s", "realtime_factor", "mpc_solve_time_s")
SETTLE_BY_S = 2.0


def comparable(metrics: dict[str, Any]) -> dict[str, Any]:
    """The metrics without wall-clock fields (those differ run to run)."""
    return {k: v for k, v in metrics.items() if k not in TIMING_METRICS}


def _quantiles(values: list[float | None]) -> dict[str, float] | None:
    """p05 / p50 / p95 / max of the runs that have the value (a run without
    samples after 2 s has no steady RMSE)."""
    present = [value for value in values if value is not None]
    return quantiles(present, {"p05": 5, "p50": 50, "p95": 95, "max": 100})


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
    for controller, every_run in records_by_controller(records).items():
        # A diverged run has no settling time, but its limit excess counts.
        excess = [
            r["metrics"]["max_velocity_violation_rad_s"] for r in every_run
        ]
        runs = [
            r for r in every_run if r["metrics"]["settling_time_s"] is not None
        ]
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
        report[controller] = {
            "slowest_joint_counts": dict(sorted(slowest.items())),
            "settling_correlation": {
                name: _correlation(
                    [r["run"]["draw"]["plant"][name] for r in runs], worst
                )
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
            # A settling time equal to the duration means "never settled";
            # a run shorter than 2 s cannot show that it stays settled.
            "settled_by_2s": float(
                np.mean(
                    [
                        s is not None
                        and s <= SETTLE_BY_S
                        and s < m["duration_s"]
                        and m["duration_s"] > SETTLE_BY_S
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
