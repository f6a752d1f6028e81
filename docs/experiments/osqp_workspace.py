"""The MPC update with Drake's OsqpSolver against one OSQP workspace.

``mpc.qp_solver: osqp`` (the default) solves with Drake's ``OsqpSolver``,
which sets OSQP up again at every solve; ``osqp-workspace`` keeps one
workspace per MPC (``systems/mpc/workspace.py``). This runs the bench's
MPC sequence (as ``mpc_update_latency``: nominal, N = 5, x̄ advanced by
the applied input) for two MPCs side by side, one of each, alternating
update by update, so that the shared machines' drifting speed (up to 2×
within minutes) is the same for both: it prints each one's median update,
the median of the per-step ratios, and the machine-speed probe.

    .venv/bin/python docs/experiments/osqp_workspace.py [UPDATES]
"""

import os
import sys
import time

import numpy as np
from pydrake.common.value import AbstractValue

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.config.loading import controller_params_for, load_scenario
from drake_smpc.studies.bench.measure import machine_speed, probe_scale

QP_SOLVERS = ("osqp", "osqp-workspace")
WARM_UP = 50  # untimed updates first, as the bench does


class Sequence:
    """One MPC on the bench's nominal sequence."""

    def __init__(self, qp_solver: str) -> None:
        scenario = load_scenario("nominal")
        params = controller_params_for(scenario)
        params.mpc.qp_solver = qp_solver
        closed_loop = build_closed_loop(scenario, params)
        self.mpc, self.qp = closed_loop.mpc, closed_loop.mpc.qp
        self.context = self.mpc.CreateDefaultContext()
        self.mpc.GetInputPort("reference_trajectory").FixValue(
            self.context, AbstractValue.Make(closed_loop.reference)
        )
        self.port = self.mpc.GetInputPort("nominal_state")
        self.state = closed_loop.initial_state.copy()

    def update(self, step: int) -> float:
        """One timed update at step ``step``; the wall time [s]."""
        self.context.SetTime(step * self.qp.period_s)
        self.port.FixValue(self.context, self.state)
        start = time.perf_counter()
        values = self.mpc.EvalUniquePeriodicDiscreteUpdate(self.context)
        self.context.SetDiscreteState(values)
        applied = self.mpc.GetOutputPort("nominal_input").Eval(self.context)
        elapsed = time.perf_counter() - start
        self.state = self.qp.phi @ self.state + self.qp.gamma @ applied
        return elapsed


def main(arguments: list[str]) -> None:
    smoke = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
    updates = int(arguments[0]) if arguments else (20 if smoke else 2000)
    probes = [machine_speed()]
    sequences = [Sequence(name) for name in QP_SOLVERS]
    for step in range(WARM_UP):
        for sequence in sequences:
            sequence.update(step)
    sequences = [Sequence(name) for name in QP_SOLVERS]  # fresh, warm code
    walls = np.array(
        [
            [sequence.update(step) for sequence in sequences]
            for step in range(updates)
        ]
    )
    probes.append(machine_speed())
    scale = probe_scale(probes)
    readings = [probe["plant_derivative_s"] * 1e6 for probe in probes]
    drake, workspace = np.median(walls, axis=0)
    ratio = float(np.median(walls[:, 1] / walls[:, 0]))
    print(
        f"nominal, N = 5, {updates} updates each, alternating; probe "
        f"{readings[0]:.1f} / {readings[1]:.1f} µs (scale {scale:.2f})"
    )
    print("qp_solver | median update | probe-scaled")
    for name, wall in zip(QP_SOLVERS, (drake, workspace), strict=True):
        print(f"{name} | {wall * 1e6:.0f} µs | {wall / scale * 1e6:.0f} µs")
    print(f"median of the per-update ratios (workspace / osqp): {ratio:.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
