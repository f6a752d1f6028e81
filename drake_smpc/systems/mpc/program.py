"""The MPC's ``MathematicalProgram``, written once (``write_program``):
U's box |u| ≤ ū, the cost ½ UᵀHU + fᵀU, the state rows (hard, or soft
with slacks ε ≥ 0), and the input-rate rows. Each step ``NominalMpcQp``
updates only f and the rows' bounds, in place; a solve returns a
``QpSolution``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.solvers import (
    Binding,
    LinearConstraint,
    LinearCost,
    MathematicalProgram,
    MathematicalProgramResult,
)

from drake_smpc.config.mpc import SlidingModeMpcParams


@dataclass(frozen=True)
class QpSolution:
    """What one solve returned (``inputs`` is U, size nN, for any outcome)."""

    inputs: np.ndarray
    success: bool
    iterations: int
    solve_time_s: float
    osqp_solve_time_s: float
    backup: bool = False  # solved by the backup solver after OSQP failed


@dataclass(frozen=True)
class OsqpAnswer:
    """What OSQP returned, by either way of calling it."""

    x: np.ndarray  # every decision variable, in the program's order
    success: bool  # a solution found (OSQP's solved or solved inaccurate)
    iterations: int
    osqp_solve_time_s: float


def osqp_answer(result: MathematicalProgramResult) -> OsqpAnswer:
    """The answer of Drake's ``OsqpSolver.Solve``."""
    details = result.get_solver_details()
    return OsqpAnswer(
        x=result.get_x_val(),
        success=bool(result.is_success()),
        iterations=int(details.iter),
        osqp_solve_time_s=float(details.solve_time),
    )


@dataclass
class MpcProgram:
    """The program and the bindings a step updates."""

    program: MathematicalProgram
    inputs: np.ndarray  # U, the decision variables (size nN)
    # (rows,), or (upper, lower) with soft constraints
    state_rows: tuple[Binding[LinearConstraint], ...]
    linear_cost: Binding[LinearCost]
    rate_rows: Binding[LinearConstraint] | None


def write_program(
    params: SlidingModeMpcParams,
    hessian: np.ndarray,
    rows: np.ndarray,
    num_slacks: int,
    num_joints: int,
) -> MpcProgram:
    """The program on U with H = ``hessian`` and the state rows' map
    ``rows`` (R S of the condensed QP); bounds and f start at zero."""
    num_inputs = hessian.shape[0]
    prog = MathematicalProgram()
    inputs = prog.NewContinuousVariables(num_inputs, "U")
    zeros = np.zeros(rows.shape[0])
    limit = params.max_nominal_input * np.ones(num_inputs)
    prog.AddBoundingBoxConstraint(-limit, limit, inputs)
    prog.AddQuadraticCost(hessian, np.zeros(num_inputs), inputs, is_convex=True)
    if params.soft_constraints:
        slacks = prog.NewContinuousVariables(num_slacks, "slack")
        prog.AddBoundingBoxConstraint(0.0, np.inf, slacks)
        prog.AddQuadraticCost(
            2.0 * params.slack_quadratic_weight * np.eye(num_slacks),
            params.slack_linear_weight * np.ones(num_slacks),
            slacks,
            is_convex=True,
        )
        eye = np.eye(rows.shape[0])
        upper_rows = _add_linear_rows(
            prog,
            np.hstack([rows, -eye]),
            np.full_like(zeros, -np.inf),
            zeros,
            np.concatenate([inputs, slacks]),
        )
        lower_rows = _add_linear_rows(
            prog,
            np.hstack([rows, eye]),
            zeros,
            np.full_like(zeros, np.inf),
            np.concatenate([inputs, slacks]),
        )
        state_rows = (upper_rows, lower_rows)
    else:
        state_rows = (_add_linear_rows(prog, rows, zeros, zeros, inputs),)
    linear_cost = prog.AddLinearCost(np.zeros(num_inputs), 0.0, inputs)
    rate_rows = None
    if params.input_rate_limit > 0.0:
        # |τ̄_j − τ̄_{j−1}| ≤ J Δt, τ̄_0 the input applied last period
        # (docs/method.md §14.5); its bounds are set in ``update``.
        n = num_joints
        difference = np.eye(num_inputs) - np.eye(num_inputs, k=-n)
        step = params.input_rate_limit * params.period_s
        rate_rows = _add_linear_rows(
            prog,
            difference,
            np.full(num_inputs, -step),
            np.full(num_inputs, step),
            inputs,
        )
    return MpcProgram(prog, inputs, state_rows, linear_cost, rate_rows)


def _add_linear_rows(
    prog: MathematicalProgram,
    matrix: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    variables: np.ndarray,
) -> Binding[LinearConstraint]:
    """``prog.AddLinearConstraint(matrix, lower, upper, variables)``
    through the overload without a sparse matrix: pybind11 tries
    AddLinearConstraint's ``scipy.sparse`` overload too, and imports SciPy
    for it (0.2 s of every command's start)."""
    constraint = LinearConstraint(matrix, lower, upper)
    prog.AddConstraint(constraint, variables)
    added = prog.linear_constraints()[-1]  # typed Binding[LinearConstraint]
    if added.evaluator() is not constraint:
        raise RuntimeError(f"linear rows of shape {matrix.shape} not added")
    return added


def solved(success: bool, inputs: np.ndarray) -> bool:
    """A solver's success with finite inputs (any solver's answer)."""
    return bool(success) and bool(np.isfinite(inputs).all())
