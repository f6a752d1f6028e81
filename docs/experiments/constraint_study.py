"""The constraint study of docs/method.md §14.5: random references that
push the speed limits, on random arms of the sweep's uncertainty class.

Each draw i (numpy generator seeded [seed, i]): a sinusoid of frequency
U(0.15, 0.5) Hz whose peak speed is U(0.6, 1.3) × the velocity limit on
each joint (amplitudes beyond the position limits are kept: those
references leave the limits, which the controllers must then keep), phases
U(0, 2π), offsets inside the room the amplitude leaves; start offsets
U(−0.25, 0.25) rad (pulled inside the MPC's tightened limits); link masses
×U(0.7, 1.3), payload U(0, 2) kg, friction ×U(0.5, 1.5), gravity
compensation U(0.8, 1.0). 4 s each, logged at 1 ms.

    .venv/bin/python docs/experiments/constraint_study.py --draws 200 \\
        --out out/constraint_study [--params FILE] [--controllers a,b]

writes ``records.jsonl`` (one line per run, resumable), ``summary.json``
and ``distributions.png``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
from pathlib import Path

import numpy as np

CONTROLLERS = ("sm-atmpc", "cmpc", "annc", "pd", "computed-torque")
TOLERANCE = 1e-3  # rad, rad/s: what counts as a violation


def drawn_scenario(index: int, seed: int, duration_s: float):
    from drake_smpc.config import Sinusoid, load_scenario

    scenario = load_scenario("nominal")
    scenario.name = f"constraint-study-{index:04d}"
    scenario.duration_s = duration_s
    scenario.log_period_s = 0.001
    position = np.asarray(scenario.constraints.position_rad)
    velocity = np.asarray(scenario.constraints.velocity_rad_s)
    generator = np.random.default_rng([seed, index])
    frequency = generator.uniform(0.15, 0.5)
    speed_ratio = generator.uniform(0.6, 1.3, len(position))
    amplitude = speed_ratio * velocity / (2.0 * np.pi * frequency)
    room = np.maximum(position - 0.1 - amplitude, 0.0)
    offset = generator.uniform(-1.0, 1.0, len(position)) * room
    phase = generator.uniform(0.0, 2.0 * np.pi, len(position))
    scenario.reference = Sinusoid(
        offset=offset.tolist(),
        amplitude=amplitude.tolist(),
        frequency_hz=float(frequency),
        phase=phase.tolist(),
    )
    start = offset + amplitude * np.sin(phase)
    initial = start + generator.uniform(-0.25, 0.25, len(position))
    inside = position - 0.07  # inside the MPC's tightened position limits
    scenario.initial_offset = (
        np.clip(initial, -inside, inside) - start
    ).tolist()
    scenario.plant.mass_scale = float(generator.uniform(0.7, 1.3))
    scenario.plant.payload_kg = float(generator.uniform(0.0, 2.0))
    scenario.plant.damping_scale = float(generator.uniform(0.5, 1.5))
    scenario.plant.gravity_compensation = float(generator.uniform(0.8, 1.0))
    draw = {
        "frequency_hz": float(frequency),
        "peak_speed_ratio": speed_ratio.tolist(),
        "mass_scale": scenario.plant.mass_scale,
        "payload_kg": scenario.plant.payload_kg,
        "damping_scale": scenario.plant.damping_scale,
        "gravity_compensation": scenario.plant.gravity_compensation,
    }
    return scenario, draw


def run(job: tuple) -> dict:
    index, controller, seed, duration_s, params_file = job
    from drake_smpc.config import controller_params_for
    from drake_smpc.simulation import simulate

    scenario, draw = drawn_scenario(index, seed, duration_s)
    params = controller_params_for(scenario, params_file)
    result = simulate(scenario, params=params, controller=controller)
    metrics = result.metrics
    logs = result.logs
    torque_excess = 0.0
    if "tau" in logs:
        limit = result.closed_loop.limits.effort_nm[:, None]
        torque_excess = float(max(0.0, (np.abs(logs["tau"]) - limit).max()))
    return {
        "index": index,
        "controller": controller,
        "draw": draw,
        "status": metrics["status"],
        "position_violation_rad": metrics["max_position_violation_rad"],
        "velocity_violation_rad_s": metrics["max_velocity_violation_rad_s"],
        "tube_violation_fraction": metrics["tube_violation_fraction"],
        "reference_outside_limits_s": metrics["reference_outside_limits_s"],
        "mpc_failures": metrics["mpc_failures"],
        "controller_torque_over_limit_nm": torque_excess,
    }


def summarize(records: list[dict]) -> dict:
    summary = {}
    for controller in dict.fromkeys(r["controller"] for r in records):
        runs = [r for r in records if r["controller"] == controller]
        kept = [
            r["status"] == "ok"
            and r["position_violation_rad"] <= TOLERANCE
            and r["velocity_violation_rad_s"] <= TOLERANCE
            for r in runs
        ]
        tubes = [r["tube_violation_fraction"] for r in runs]
        summary[controller] = {
            "draws": len(runs),
            "limits_kept": float(np.mean(kept)),
            "tube_kept": None
            if tubes[0] is None
            else float(np.mean([t == 0.0 for t in tubes])),
            "diverged": sum(r["status"] != "ok" for r in runs),
            "worst_position_violation_rad": max(
                r["position_violation_rad"] for r in runs
            ),
            "worst_velocity_violation_rad_s": max(
                r["velocity_violation_rad_s"] for r in runs
            ),
            "reference_outside_limits_draws": sum(
                r["reference_outside_limits_s"] > 0 for r in runs
            ),
            "mpc_failures": sum(r["mpc_failures"] or 0 for r in runs),
        }
    return summary


def plot(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = list(dict.fromkeys(r["controller"] for r in records))
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for axis, key, label in (
        (axes[0], "velocity_violation_rad_s", "velocity excess [rad/s]"),
        (axes[1], "position_violation_rad", "position excess [rad]"),
    ):
        values = [
            [max(r[key], 1e-6) for r in records if r["controller"] == c]
            for c in controllers
        ]
        axis.boxplot(values, tick_labels=controllers, whis=(0, 100))
        axis.set_yscale("log")
        axis.axhline(TOLERANCE, color="tab:red", lw=1, ls="--")
        axis.set_ylabel(label + " (1e-6 = kept)")
        axis.tick_params(axis="x", labelrotation=20)
    figure.suptitle(
        f"constraint study: {len(records) // len(controllers)} "
        "draws, 4 s each (dashed: 1e-3 tolerance)"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=200)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--duration", type=float, default=4.0)
    parser.add_argument("--controllers", default=",".join(CONTROLLERS))
    parser.add_argument("--params", default=None)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--out", type=Path, default=Path("out/constraint_study")
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / "records.jsonl"
    done = {}
    if store.exists():
        for line in store.read_text().splitlines():
            record = json.loads(line)
            done[(record["index"], record["controller"])] = record
    jobs = [
        (index, controller, args.seed, args.duration, args.params)
        for index in range(args.draws)
        for controller in args.controllers.split(",")
        if (index, controller) not in done
    ]
    with store.open("a") as sink, multiprocessing.Pool(args.workers) as pool:
        for record in pool.imap_unordered(run, jobs):
            done[(record["index"], record["controller"])] = record
            sink.write(json.dumps(record) + "\n")
            sink.flush()
    records = sorted(done.values(), key=lambda r: (r["index"], r["controller"]))
    records = [r for r in records if r["index"] < args.draws]
    summary = summarize(records)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    plot(records, args.out / "distributions.png")
    json.dump(summary, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
