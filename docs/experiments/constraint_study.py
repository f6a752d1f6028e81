"""The constraint study of docs/method.md §14.5: random references that
push the speed limits, on random arms of the sweep's uncertainty class.

The draws are the sweep's (``drake_smpc.studies.sweep.specs.draw_runs``)
with the shipped draw model ``reference`` (drake_smpc/draws/reference.yaml):
a sinusoid of frequency U(0.15, 0.5) Hz whose peak speed is U(0.6, 1.3) ×
the velocity limit on each joint (amplitudes beyond the position limits are
kept: those references leave the limits, which the controllers must then
keep), phases U(0, 2π), offsets inside the room the amplitude leaves; start
offsets U(−0.25, 0.25) rad (pulled inside the MPC's tightened limits); link
masses ×U(0.7, 1.3), payload U(0, 2) kg, friction ×U(0.5, 1.5), gravity
compensation U(0.8, 1.0). 4 s each, logged at 1 ms (the base scenario
docs/experiments/constraint-study.yaml). The same draws, without this
script's tolerance view and figure, come from

    drake-smpc sweep --config docs/experiments/constraint-study.yaml \
        --uncertainty reference --runs 200 --seed 7 --controller all ...

This script:

    .venv/bin/python docs/experiments/constraint_study.py --draws 200 \
        --out out/constraint_study [--params FILE] [--controllers a,b] \
        [--base docs/experiments/constraint-study-servo.yaml]

writes ``records.jsonl`` (one line per run, resumable), ``summary.json``
and ``distributions.png``.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import multiprocessing
import sys
from pathlib import Path

import numpy as np

CONTROLLERS = ("sm-atmpc", "cmpc", "annc", "pd", "computed-torque")
TOLERANCE = 1e-3  # rad, rad/s: what counts as a violation
FLOOR = 1e-6  # where the figure draws a draw without excess
BASE_SCENARIO = str(Path(__file__).with_name("constraint-study.yaml"))
DRAW_MODEL = "reference"


def specs(
    draws: int,
    seed: int,
    controllers: list[str],
    params_file,
    base: str = BASE_SCENARIO,
):
    from drake_smpc.studies.sweep.draws import load_draw_model
    from drake_smpc.studies.sweep.specs import draw_runs

    return draw_runs(
        base,
        draws,
        seed,
        controllers,
        load_draw_model(DRAW_MODEL),
        params_file=params_file,
    )


@functools.cache
def effort_limit_nm(base: str) -> np.ndarray:
    from pydrake.systems.framework import DiagramBuilder

    from drake_smpc.arm.plant import add_arm, joint_limits
    from drake_smpc.config.loading import load_scenario_source

    plant = add_arm(DiagramBuilder(), load_scenario_source(base).plant)
    return joint_limits(plant).effort_nm


@functools.cache
def velocity_limit_rad_s(base: str) -> np.ndarray:
    """The base scenario's speed limits (the model's where it gives
    none)."""
    from drake_smpc.arm.plant import scenario_constraints
    from drake_smpc.config.loading import load_scenario_source

    constraints = scenario_constraints(load_scenario_source(base))
    return constraints.velocity_limits()


def run(spec) -> dict:
    from drake_smpc.studies.sweep.run import run_one

    metrics = run_one(spec)["metrics"]
    torque = metrics["max_abs_torque_nm"]
    torque_excess = 0.0
    if torque is not None:
        excess = np.asarray(torque) - effort_limit_nm(spec.scenario)
        torque_excess = float(max(0.0, excess.max()))
    reference, plant = spec.draw.reference, spec.draw.plant
    return {
        "index": spec.index,
        "controller": spec.controller,
        "draw": {
            "frequency_hz": reference.frequency_hz,
            "peak_speed_ratio": (
                np.asarray(reference.amplitude)
                * (2.0 * np.pi * reference.frequency_hz)
                / velocity_limit_rad_s(spec.scenario)
            ).tolist(),
            "mass_scale": plant.mass_scale,
            "payload_kg": plant.payload_kg,
            "damping_scale": plant.damping_scale,
            "gravity_compensation": plant.gravity_compensation,
        },
        "status": metrics["status"],
        "position_violation_rad": metrics["max_position_violation_rad"],
        "velocity_violation_rad_s": metrics["max_velocity_violation_rad_s"],
        "tube_violation_fraction": metrics["tube_violation_fraction"],
        "reference_outside_limits_s": metrics["reference_outside_limits_s"],
        "mpc_failures": metrics["mpc_failures"],
        "mpc_backup_solves": metrics.get("mpc_backup_solves"),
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
            "mpc_backup_solves": sum(
                r.get("mpc_backup_solves") or 0 for r in runs
            ),
        }
    return summary


def plot(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = sorted(
        dict.fromkeys(r["controller"] for r in records),
        key=lambda name: (CONTROLLERS + (name,)).index(name),
    )
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    jitter = np.random.default_rng(0)
    for axis, key, label in (
        (axes[0], "velocity_violation_rad_s", "velocity excess [rad/s]"),
        (axes[1], "position_violation_rad", "position excess [rad]"),
    ):
        for column, controller in enumerate(controllers):
            runs = [r for r in records if r["controller"] == controller]
            values = np.array([max(r[key], FLOOR) for r in runs])
            diverged = np.array([r["status"] != "ok" for r in runs])
            x = column + jitter.uniform(-0.25, 0.25, len(values))
            axis.scatter(x[~diverged], values[~diverged], s=6, alpha=0.5)
            axis.scatter(
                x[diverged], values[diverged], s=14, marker="x", color="k"
            )
            kept = int(np.sum((values <= TOLERANCE) & ~diverged))
            axis.text(
                column, 30.0, f"{kept}/{len(values)}", ha="center", fontsize=8
            )
        axis.set_xticks(range(len(controllers)), controllers)
        axis.set_yscale("log")
        axis.set_ylim(FLOOR / 3, 100.0)
        axis.axhline(TOLERANCE, color="tab:red", lw=1, ls="--")
        axis.set_ylabel(f"{label} ({FLOOR:g}: none)")
        axis.tick_params(axis="x", labelrotation=20)
    figure.suptitle(
        f"constraint study: {len(records) // len(controllers)} draws, 4 s "
        "each; one dot a draw, × diverged\nn/N: draws within the 1e-3 "
        "tolerance (dashed), diverged ones not counted",
        fontsize=10,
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
    parser.add_argument(
        "--base",
        default=BASE_SCENARIO,
        help="the base scenario (default: constraint-study.yaml; the "
        "servo variants constraint-study-servo*.yaml have the same arm and "
        "constraints)",
    )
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
        spec
        for spec in specs(
            args.draws,
            args.seed,
            args.controllers.split(","),
            args.params,
            str(Path(args.base).resolve()),
        )
        if (spec.index, spec.controller) not in done
    ]
    with store.open("a") as sink, contextlib.ExitStack() as stack:
        if args.workers > 1:
            pool = stack.enter_context(multiprocessing.Pool(args.workers))
            records = pool.imap_unordered(run, jobs)
        else:  # in this process
            records = map(run, jobs)
        for record in records:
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
