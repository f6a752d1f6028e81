"""The servo study (docs/method.md §15): the constraint study's draws across
servo periods × latencies × velocity sources, and a margin map.

Each setting runs the first ``--draws`` draws of the constraint study
(seed 7, docs/experiments/constraint-study.yaml with a ``servo:`` section)
for SM-ATMPC and CMPC and records: the share of draws that keep the limits
and the tube, diverged runs, the median worst-joint settling time and
steady RMSE. A setting whose gains the sampled loop cannot hold (the
barrier's κ_v alone beyond the delay's budget) or whose period does not
divide the MPC's 10 ms is marked "refused" with the build's message.

    .venv/bin/python docs/experiments/servo_study.py --draws 20 \\
        --out docs/results/servo_study [--workers 2]

writes ``records.jsonl`` (resumable), ``summary.json``, ``summary.md`` and
``margin_map.png``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import multiprocessing
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import constraint_study  # noqa: E402

PERIODS_S = (0.0005, 0.001, 0.002, 0.004)
LATENCY_PERIODS = (1, 2, 3)
VELOCITIES = ("differentiated", "measured")
CONTROLLERS = ("sm-atmpc", "cmpc")
TOLERANCE = constraint_study.TOLERANCE


def setting_name(period_s: float, periods: int, velocity: str) -> str:
    return f"T{period_s * 1e3:g}ms-d{periods}-{velocity}"


def base_file(folder: Path, period_s: float, periods: int, velocity: str):
    """The constraint study's base scenario with this servo section."""
    text = Path(constraint_study.BASE_SCENARIO).read_text()
    name = setting_name(period_s, periods, velocity)
    text = text.replace("name: constraint-study\n", f"name: {name}\n")
    text += (
        f"servo: {{period_s: {period_s!r}, latency_s: "
        f"{period_s * periods!r}, position_resolution_rad: 6.0e-6, "
        f"velocity: {velocity}, velocity_filter_hz: 200}}\n"
    )
    path = folder / f"{name}.yaml"
    path.write_text(text)
    return path


def run(job) -> dict:
    from drake_smpc.studies.sweep.run import run_one

    setting, spec = job
    try:
        metrics = run_one(spec)["metrics"]
    except Exception as error:  # a refused setting: one line, no traceback
        message = str(error).strip().splitlines()[0]
        return {"setting": setting, "index": spec.index,
                "controller": spec.controller, "refused": message}  # fmt: skip
    return {
        "setting": setting,
        "index": spec.index,
        "controller": spec.controller,
        "status": metrics["status"],
        "position_violation_rad": metrics["max_position_violation_rad"],
        "velocity_violation_rad_s": metrics["max_velocity_violation_rad_s"],
        "tube_violation_fraction": metrics["tube_violation_fraction"],
        "settling_time_s": metrics["settling_time_s"],
        "rmse_steady_rad": metrics["rmse_steady_rad"],
    }


def summarize(records: list[dict]) -> dict:
    table: dict = {}
    for record in records:
        entry = table.setdefault(record["setting"], {}).setdefault(
            record["controller"],
            {"draws": 0, "kept": 0, "tube": 0, "diverged": 0,
             "settling": [], "rmse": [], "refused": None},
        )  # fmt: skip
        if "refused" in record:
            entry["refused"] = record["refused"]
            continue
        entry["draws"] += 1
        ok = record["status"] == "ok"
        entry["diverged"] += not ok
        entry["kept"] += ok and (
            record["position_violation_rad"] <= TOLERANCE
            and record["velocity_violation_rad_s"] <= TOLERANCE
        )
        entry["tube"] += (record["tube_violation_fraction"] or 0.0) == 0.0
        if record.get("settling_time_s") is not None:
            entry["settling"].append(max(record["settling_time_s"]))
        if record.get("rmse_steady_rad") is not None:
            entry["rmse"].append(max(record["rmse_steady_rad"]))
    for by_controller in table.values():
        for entry in by_controller.values():
            for key in ("settling", "rmse"):
                values = entry.pop(key)
                entry[f"median_{key}"] = (
                    float(np.median(values)) if values else None
                )
    return table


def markdown(summary: dict, command: str) -> str:
    lines = [
        "# The servo study",
        "",
        f"Produced by `{command}`: the constraint study's first draws "
        "(seed 7) per servo setting; limits kept at 1e-3.",
        "",
        "| setting | controller | draws | limits kept | tube kept | "
        "diverged | median settling [s] | median steady RMSE [rad] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for setting, by_controller in summary.items():
        for controller, e in by_controller.items():
            if e["refused"]:
                lines.append(
                    f"| {setting} | {controller} | – | refused: "
                    f"{e['refused']} | | | | |"
                )
                continue
            draws = e["draws"]
            settling = e["median_settling"]
            rmse = e["median_rmse"]
            lines.append(
                f"| {setting} | {controller} | {draws} "
                f"| {e['kept'] / draws:.0%} | {e['tube'] / draws:.0%} "
                f"| {e['diverged']} "
                f"| {'–' if settling is None else f'{settling:.2f}'} "
                f"| {'–' if rmse is None else f'{rmse:.1e}'} |"
            )
    return "\n".join(lines) + "\n"


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(
        len(CONTROLLERS), len(VELOCITIES), figsize=(9, 6.5), squeeze=False
    )
    for row, controller in enumerate(CONTROLLERS):
        for column, velocity in enumerate(VELOCITIES):
            axis = axes[row, column]
            share = np.full((len(LATENCY_PERIODS), len(PERIODS_S)), np.nan)
            for i, periods in enumerate(LATENCY_PERIODS):
                for j, period in enumerate(PERIODS_S):
                    name = setting_name(period, periods, velocity)
                    entry = summary.get(name, {}).get(controller)
                    if entry and not entry["refused"] and entry["draws"]:
                        share[i, j] = entry["kept"] / entry["draws"]
            image = axis.imshow(
                share, vmin=0.8, vmax=1.0, cmap="RdYlGn", origin="lower"
            )
            for i in range(share.shape[0]):
                for j in range(share.shape[1]):
                    text = (
                        "refused" if np.isnan(share[i, j])
                        else f"{share[i, j]:.0%}"
                    )  # fmt: skip
                    axis.text(j, i, text, ha="center", va="center", fontsize=9)
            axis.set_xticks(range(len(PERIODS_S)))
            axis.set_xticklabels([f"{p * 1e3:g}" for p in PERIODS_S])
            axis.set_yticks(range(len(LATENCY_PERIODS)))
            axis.set_yticklabels([str(d) for d in LATENCY_PERIODS])
            axis.set_xlabel("servo period [ms]")
            axis.set_ylabel("latency [periods]")
            axis.set_title(f"{controller}, velocity {velocity}", fontsize=10)
    figure.colorbar(
        image, ax=axes, shrink=0.8, label="draws keeping the limits"
    )
    figure.suptitle("Servo study: share of draws that keep the limits")
    figure.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--periods-ms",
        default=",".join(f"{p * 1e3:g}" for p in PERIODS_S),
        help="servo periods to run [ms] (default: 0.5,1,2,4)",
    )
    parser.add_argument(
        "--duration", type=float, default=None, help="seconds per run "
        "(default: the study's 4 s)"
    )  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path("out/servo_study"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    bases = args.out / "bases"
    bases.mkdir(exist_ok=True)
    store = args.out / "records.jsonl"
    done = {}
    if store.exists():
        for line in store.read_text().splitlines():
            record = json.loads(line)
            key = (record["setting"], record["index"], record["controller"])
            done[key] = record
    jobs = []
    chosen = [float(p) * 1e-3 for p in args.periods_ms.split(",")]
    for period in (
        p for p in PERIODS_S if any(abs(p - c) < 1e-12 for c in chosen)
    ):
        for periods in LATENCY_PERIODS:
            for velocity in VELOCITIES:
                name = setting_name(period, periods, velocity)
                base = base_file(bases, period, periods, velocity)
                for spec in constraint_study.specs(
                    args.draws, 7, list(CONTROLLERS), None, str(base)
                ):
                    if (name, spec.index, spec.controller) not in done:
                        spec = dataclasses.replace(
                            spec, duration_s=args.duration
                        )
                        jobs.append((name, spec))
    with store.open("a") as sink, contextlib.ExitStack() as stack:
        if args.workers > 1:
            pool = stack.enter_context(multiprocessing.Pool(args.workers))
            records = pool.imap_unordered(run, jobs)
        else:
            records = map(run, jobs)
        for record in records:
            key = (record["setting"], record["index"], record["controller"])
            done[key] = record
            sink.write(json.dumps(record) + "\n")
            sink.flush()
    records = [r for r in done.values() if r["index"] < args.draws]
    summary = summarize(records)
    command = (
        f"docs/experiments/servo_study.py --draws {args.draws} --out {args.out}"
    )
    if args.duration is not None:
        command += f" --duration {args.duration:g}"
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    (args.out / "summary.md").write_text(markdown(summary, command))
    plot(summary, args.out / "margin_map.png")
    print(markdown(summary, command))
    return 0


if __name__ == "__main__":
    main()
