"""Issue #5 experiment: the sparse (multiple-shooting) form of the SM-MPC QP.

Same problem as ``SlidingModeQp`` (same weights, limits, OSQP options),
written with the predicted states as variables and the ZOH dynamics as
equality rows, so that the KKT matrix is banded and its factorization
grows linearly with N. Solved with Drake's OsqpSolver from a cold start on
random 3-joint states (half of them near the position limits), next to the
condensed form the package ships. ``input_scale`` s writes u = s·y: with
s = 1 OSQP stalls; a larger s balances the input columns against the
state columns.

    .venv/bin/python docs/experiments/sparse_qp.py
"""

from __future__ import annotations

import copy
import os
import time

import numpy as np
import scipy.sparse as sparse
from pydrake.solvers import MathematicalProgram, OsqpSolver

from drake_smpc.config.loading import PARAMS_DIRECTORY, load_controller_params
from drake_smpc.systems.hofa_model import hofa_state_space
from drake_smpc.systems.mpc.formulations import SlidingModeQp
from drake_smpc.systems.mpc.preview import ReferencePreview

NUM_JOINTS = 3
POSITION_LIMIT = np.array([1.5, 2.0, 2.0])
VELOCITY_LIMIT = np.array([1.5, 1.5, 1.5])
# DRAKE_SMPC_EXPERIMENT_SMOKE=1: a few seconds, for tests/test_experiments.py.
SMOKE = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
CASES = 2 if SMOKE else 20
INPUT_SCALES = (1.0, 100.0)


def condensed_qp(steps: int) -> SlidingModeQp:
    # The QP as the README measured it: the state box (11) alone, δ_v =
    # 0.05 (without the rows and margin of docs/method.md §14.5).
    unguarded = load_controller_params(PARAMS_DIRECTORY / "v2-unguarded.yaml")
    params = copy.deepcopy(unguarded.mpc)
    params.horizon_s = steps * params.period_s
    a_bar, b_bar = hofa_state_space(np.zeros(NUM_JOINTS), np.zeros(NUM_JOINTS))
    return SlidingModeQp(
        a_bar,
        b_bar,
        params,
        np.full(NUM_JOINTS, params.default_sliding_gain),
        POSITION_LIMIT,
        VELOCITY_LIMIT,
    )


class SparseQp:
    """Variables [y; X], u = s·y; X_j − Φ X_{j−1} − Γ u_{j−1} = 0."""

    def __init__(self, qp: SlidingModeQp, input_scale: float) -> None:
        self.qp, self.scale = qp, input_scale
        n, steps, states = qp.num_joints, qp.num_steps, 2 * qp.num_joints
        prog = MathematicalProgram()
        self.inputs = prog.NewContinuousVariables(n * steps, "y")
        predicted = prog.NewContinuousVariables(states * steps, "X")
        limit = qp.params.max_nominal_input / input_scale
        prog.AddBoundingBoxConstraint(-limit, limit, self.inputs)
        prog.AddBoundingBoxConstraint(
            *qp._stacked_range, predicted
        )
        prog.AddQuadraticCost(
            input_scale**2 * qp._input_weight(),
            np.zeros(n * steps),
            self.inputs,
            is_convex=True,
        )
        for j, weight in enumerate(qp._state_weights()):
            prog.AddQuadraticCost(
                weight,
                np.zeros(states),
                predicted[j * states : (j + 1) * states],
                is_convex=True,
            )
        forced = sparse.kron(sparse.eye(steps), -input_scale * qp.gamma)
        free = sparse.eye(states * steps) - sparse.kron(
            sparse.eye(steps, k=-1), qp.phi
        )
        variables = np.concatenate([self.inputs, predicted])
        self.dynamics = prog.AddLinearEqualityConstraint(
            sparse.hstack([forced, free]).tocsc(),
            np.zeros(states * steps),
            variables,
        )
        self.linear = prog.AddLinearCost(
            np.zeros(len(variables)), 0.0, variables
        )
        self.program = prog

    def solve(self, state, reference):
        qp = self.qp
        virtual = np.zeros_like(state)
        self.linear.evaluator().UpdateCoefficients(
            np.concatenate(
                [
                    self.scale * qp._input_linear(reference),
                    qp._state_linear(virtual, reference),
                ]
            ),
            0.0,
        )
        rhs = np.zeros(len(self.dynamics.evaluator().lower_bound()))
        rhs[: len(state)] = qp.phi @ state
        self.dynamics.evaluator().set_bounds(rhs, rhs)
        result = OsqpSolver().Solve(self.program, None, qp.solver_options)
        inputs = self.scale * result.GetSolution(self.inputs)
        return result.is_success(), result.get_solver_details().iter, inputs


def random_case(generator, qp: SlidingModeQp, near_limits: bool):
    n, steps, dt = NUM_JOINTS, qp.num_steps, qp.period_s
    if near_limits:
        sign = generator.choice([-1.0, 1.0], n)
        tightened = POSITION_LIMIT - qp.params.position_margin_rad
        q = sign * (tightened - generator.uniform(0.03, 0.08, n))
        v = sign * generator.uniform(0.3, 1.0, n)
    else:
        q, v = generator.uniform(-1, 1, n), generator.uniform(-1, 1, n)
    times = dt * np.arange(steps + 1)
    omega = 2 * np.pi * generator.uniform(0.1, 0.5)
    amplitude = generator.uniform(0.1, 0.6, n)[:, None]
    offset = generator.uniform(-0.6, 0.6, n)[:, None]
    qd = offset + amplitude * np.sin(omega * times)
    vd = amplitude * omega * np.cos(omega * times)
    ad = -amplitude * omega**2 * np.sin(omega * times)
    reference = ReferencePreview(
        states=np.vstack([qd, vd])[:, 1:],
        feedforward=ad[:, :-1],
        current_state=np.concatenate([qd[:, 0], vd[:, 0]]),
    )
    return np.concatenate([q, v]), reference


def main() -> None:
    print("N   form              solved  median it.  median µs  max |Δu0|")
    for steps in (5,) if SMOKE else (5, 8, 20):
        qp = condensed_qp(steps)
        generator = np.random.default_rng(steps)
        cases = [random_case(generator, qp, k % 2 == 0) for k in range(CASES)]
        reference_inputs, rows = [], []
        iterations, times = [], []
        for state, reference in cases:
            qp.update(state, np.zeros_like(state), reference)
            start = time.perf_counter()
            solution = qp.solve()
            times.append(time.perf_counter() - start)
            iterations.append(solution.iterations)
            reference_inputs.append(solution.inputs[:NUM_JOINTS])
        rows.append(("condensed", CASES, iterations, times, 0.0))
        for scale in INPUT_SCALES:
            form = SparseQp(qp, scale)
            solved, iterations, times, worst = 0, [], [], 0.0
            for (state, reference), expected in zip(
                cases, reference_inputs, strict=True
            ):
                start = time.perf_counter()
                success, count, inputs = form.solve(state, reference)
                times.append(time.perf_counter() - start)
                iterations.append(count)
                if success:
                    solved += 1
                    worst = max(
                        worst, np.abs(inputs[:NUM_JOINTS] - expected).max()
                    )
            rows.append(
                (f"sparse, s = {scale:g}", solved, iterations, times, worst)
            )
        for name, solved, iterations, times, worst in rows:
            print(
                f"{steps:<3} {name:<17} {solved:>2}/{CASES}  "
                f"{np.median(iterations):>10.0f}  "
                f"{np.median(times) * 1e6:>9.0f}  {worst:.1e}"
            )


if __name__ == "__main__":
    main()
