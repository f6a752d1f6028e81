"""The MPC update with Drake's OsqpSolver against one OSQP workspace.

``mpc.qp_solver: osqp`` (the default) solves with Drake's ``OsqpSolver``,
which sets OSQP up again at every solve; ``osqp-workspace`` keeps one
workspace per MPC (``systems/mpc/workspace.py``). This runs the bench's
MPC sequence (``mpc_update_latency``, nominal, N = 5) with each, in
alternating pairs (the machines' speed drifts within minutes), and prints
each pair's update medians, their ratio and the machine-speed probe.

    .venv/bin/python docs/experiments/osqp_workspace.py [PAIRS [UPDATES]]
"""

import os
import sys

import numpy as np

import drake_smpc.studies.bench.measure as measure

QP_SOLVERS = ("osqp", "osqp-workspace")


def main(arguments: list[str]) -> None:
    smoke = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
    pairs = int(arguments[0]) if arguments else (1 if smoke else 4)
    updates = (
        int(arguments[1]) if len(arguments) > 1 else (20 if smoke else 1000)
    )
    probes = [measure.machine_speed()]
    medians = {name: [] for name in QP_SOLVERS}
    for _ in range(pairs):
        for name in QP_SOLVERS:
            latency = measure.mpc_update_latency(
                "nominal", 5, updates, qp_solver=name
            )
            medians[name].append(latency["median_s"])
    probes.append(measure.machine_speed())
    scale = measure.probe_scale(probes)
    readings = [probe["plant_derivative_s"] * 1e6 for probe in probes]
    print(
        f"nominal, N = 5, {updates} updates a run; probe "
        f"{readings[0]:.1f} / {readings[1]:.1f} µs (scale {scale:.2f})"
    )
    print("pair | osqp | osqp-workspace | ratio")
    for pair, (drake, workspace) in enumerate(
        zip(*medians.values(), strict=True)
    ):
        print(
            f"{pair + 1} | {drake * 1e6:.0f} µs | {workspace * 1e6:.0f} µs | "
            f"{workspace / drake:.2f}"
        )
    drake, workspace = (np.median(values) for values in medians.values())
    print(
        f"median of the pairs: {drake * 1e6:.0f} µs ({drake / scale * 1e6:.0f} "
        f"probe-scaled) against {workspace * 1e6:.0f} µs "
        f"({workspace / scale * 1e6:.0f} probe-scaled)"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
