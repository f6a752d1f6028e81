"""How far two ``drake-smpc compare`` output folders' metrics differ.

For every ``runs/<scenario>/<controller>/metrics.json`` present in both:
the largest settling-time difference [s], the largest relative steady-RMSE
difference, and for every other numeric metric the largest relative
difference (the run's settings, wall times, solve times and step counts
excluded). Used to check that a change kept the closed-loop figures (the
speed issue's tolerances: 0.01 s, 5 %).

    .venv/bin/python docs/experiments/metrics_drift.py OLD_DIR NEW_DIR
"""

import json
import sys
from pathlib import Path

COST_METRICS = {
    "duration_s",
    "seed",
    "wall_time_s",
    "realtime_factor",
    "mpc_solve_time_s",
    "integrator_steps",
    "derivative_evaluations",
}


def _numbers(value) -> list[float]:
    values = value if isinstance(value, list) else [value]
    return [
        float(v)
        for v in values
        if isinstance(v, int | float) and not isinstance(v, bool)
    ]


def drift(old: Path, new: Path) -> dict[str, tuple[float, str]]:
    """metric → (largest difference, run where it occurs)."""
    worst: dict[str, tuple[float, str]] = {}
    for path in sorted(old.glob("runs/*/*/metrics.json")):
        relative = path.relative_to(old)
        other = new / relative
        if not other.exists():
            continue
        run = f"{relative.parts[1]}/{relative.parts[2]}"
        before = json.loads(path.read_text())
        after = json.loads(other.read_text())
        for key, value in before.items():
            if key in COST_METRICS or after.get(key) is None:
                continue
            pairs = zip(_numbers(value), _numbers(after[key]), strict=False)
            for a, b in pairs:
                if key == "settling_time_s":
                    difference = abs(a - b)
                else:
                    difference = abs(a - b) / max(abs(a), 1e-12)
                if difference > worst.get(key, (-1.0, ""))[0]:
                    worst[key] = (difference, run)
    return worst


def main() -> None:
    worst = drift(Path(sys.argv[1]), Path(sys.argv[2]))
    for key, (difference, run) in sorted(worst.items()):
        shown = (
            f"{difference:.4f} s"
            if key == "settling_time_s"
            else f"{100 * difference:.3f} %"
        )
        print(f"{key:32s} {shown:>10s}  ({run})")


if __name__ == "__main__":
    main()
