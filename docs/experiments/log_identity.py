"""Is behaviour unchanged? Every named scenario × every controller, their
deterministic logs and metrics, saved by one checkout and compared with
another's bit for bit (the check the layout issue asks for).

    .venv/bin/python docs/experiments/log_identity.py run OUT_DIR
    .venv/bin/python docs/experiments/log_identity.py compare OLD_DIR NEW_DIR
    .venv/bin/python docs/experiments/log_identity.py drift OLD_DIR NEW_DIR

``run`` writes OUT_DIR/<scenario>/<controller>.npz (``log.npz``'s arrays)
and .json (metrics.json without the wall-clock fields). ``compare`` prints
each array or metric that differs and exits 1 if any does; a metric the
new checkout adds is not a difference. To check a change, run ``run`` on a
checkout from before it (``git worktree add``, then ``PYTHONPATH`` to it)
and on one after. ``drift`` is for a change that is not meant to be
bit-identical: for every metric, the largest difference over all runs
(absolute for settling times and limit violations [s, rad, rad/s],
relative otherwise) and the run it is in.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

# DRAKE_SMPC_EXPERIMENT_SMOKE=1: a few seconds, for tests/test_experiments.py.
SMOKE = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
WALL_CLOCK = ("wall_time_s", "realtime_factor", "mpc_solve_time_s")


def run(out: Path) -> None:
    from drake_smpc.closed_loop.logs import split_timing
    from drake_smpc.closed_loop.registry import controller_names
    from drake_smpc.closed_loop.simulation import simulate
    from drake_smpc.config.loading import (
        controller_params_for,
        load_scenario,
        scenario_names,
    )
    from drake_smpc.errors import ConfigError

    for name in ["nominal"] if SMOKE else scenario_names():
        scenario = load_scenario(name)
        params = controller_params_for(scenario)
        controllers = ["pd"] if SMOKE else controller_names()
        for controller in controllers:
            try:
                result = simulate(
                    scenario,
                    params,
                    controller=controller,
                    duration_s=0.2 if SMOKE else None,
                )
            except ConfigError as error:  # e.g. no PD gains for 7 joints
                print(name, controller, f"not run: {error}", flush=True)
                continue
            signals, _ = split_timing(result.logs)
            folder = out / name
            folder.mkdir(parents=True, exist_ok=True)
            np.savez(folder / f"{controller}.npz", **signals)
            metrics = {
                key: value
                for key, value in result.metrics.items()
                if key not in WALL_CLOCK
            }
            (folder / f"{controller}.json").write_text(
                json.dumps(metrics, sort_keys=True, default=str)
            )
            print(name, controller, result.metrics["status"], flush=True)


# Log keys renamed to their ports' names (README, "Metrics"): old → new.
RENAMED_KEYS = {"tau": "actuation", "xe": "deviation", "gamma": "tube_radius"}


def compare(old: Path, new: Path) -> int:
    """Every array of ``old`` against ``new``'s (by its new name, if
    renamed) and every metric."""
    differences, arrays = 0, 0
    for before_path in sorted(old.rglob("*.npz")):
        after_path = new / before_path.relative_to(old)
        run_name = before_path.relative_to(old).with_suffix("")
        if not after_path.exists():
            print(f"{run_name}: missing")
            differences += 1
            continue
        with np.load(before_path) as before, np.load(after_path) as after:
            names = {RENAMED_KEYS.get(key, key): key for key in before.files}
            unmatched = set(names) ^ set(after.files)
            if unmatched:
                print(f"{run_name}: arrays {sorted(unmatched)} unmatched")
                differences += 1
            for key in set(names) & set(after.files):
                arrays += 1
                old_values = before[names[key]]
                if not np.array_equal(old_values, after[key], equal_nan=True):
                    print(f"{run_name}: {key} differs")
                    differences += 1
        metrics = [
            json.loads(path.with_suffix(".json").read_text())
            for path in (before_path, after_path)
        ]
        changed = [k for k in metrics[0] if metrics[0][k] != metrics[1].get(k)]
        if changed:
            print(f"{run_name}: metrics {changed} differ")
            differences += 1
    print(f"{arrays} arrays compared, {differences} differences")
    return 1 if differences else 0


ABSOLUTE = ("settling_time_s", "max_position_violation_rad",
            "max_velocity_violation_rad_s")  # fmt: skip


def _numbers(value) -> list[float]:
    values = value if isinstance(value, list) else [value]
    return [
        float(v)
        for v in values
        if isinstance(v, (int, float)) and not isinstance(v, bool)
    ]


def drift(old: Path, new: Path) -> dict[str, tuple[float, str]]:
    """Metric → (largest difference, run) over the runs in both folders."""
    worst: dict[str, tuple[float, str]] = {}
    for before_path in sorted(old.rglob("*.json")):
        after_path = new / before_path.relative_to(old)
        if not after_path.exists():
            continue
        before = json.loads(before_path.read_text())
        after = json.loads(after_path.read_text())
        run_name = str(before_path.relative_to(old).with_suffix(""))
        for key in before.keys() & after.keys():
            xs, ys = _numbers(before[key]), _numbers(after[key])
            if len(xs) != len(ys):
                continue  # e.g. None against a number
            for x, y in zip(xs, ys, strict=True):
                if key in ABSOLUTE:
                    difference = abs(x - y)
                else:
                    difference = abs(x - y) / abs(x) if x != y else 0.0
                if difference > worst.get(key, (-1.0, ""))[0]:
                    worst[key] = (difference, run_name)
    for key, (difference, run_name) in sorted(worst.items()):
        kind = "absolute" if key in ABSOLUTE else "relative"
        print(f"{key:32s} {difference:.3g} ({kind}, {run_name})")
    return worst


if __name__ == "__main__":
    if sys.argv[1] == "run":
        run(Path(sys.argv[2]))
    elif sys.argv[1] == "drift":
        drift(Path(sys.argv[2]), Path(sys.argv[3]))
    else:
        sys.exit(compare(Path(sys.argv[2]), Path(sys.argv[3])))
