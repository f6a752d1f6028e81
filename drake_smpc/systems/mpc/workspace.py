"""One OSQP workspace per MPC, set up once (``mpc.qp_solver:
osqp-workspace``): the same ``MathematicalProgram``, whose Hessian and
constraint matrix never change, solved without Drake's ``OsqpSolver``
setting OSQP up again at every call.

Every solve starts from what the Context holds, as Drake's fresh setup
does: the warm start U, zero duals, and the initial ρ (reset when the last
solve adapted it). The workspace's scaling is made once from the program
(``workspace_for``), not from any step's data. A fresh Context is
therefore a fresh run, bit for bit.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_smpc.config.mpc import OsqpOptions, SlidingModeMpcParams
from drake_smpc.errors import ConfigError
from drake_smpc.systems.mpc.program import OsqpAnswer

# OSQP's status values (osqp/include/osqp_api_constants.h); Drake's
# OsqpSolver reports both as a solution found.
SOLVED_STATUSES = (1, 2)  # OSQP_SOLVED, OSQP_SOLVED_INACCURATE
OSQP_INFINITY = 1e30  # OSQP_INFTY: OSQP takes no ±inf bounds


class OsqpWorkspace:
    """The program's P and A in one OSQP workspace; ``solve`` writes the
    program's current linear cost and bounds into it and solves."""

    def __init__(
        self,
        program: MathematicalProgram,
        options: OsqpOptions,
        typical_input_cost: np.ndarray,
    ):
        """``typical_input_cost``: the size of f on U that OSQP scales the
        cost by (its cost scaling reads ‖f‖∞ at setup), the same for every
        run."""
        osqp = _osqp_module()
        import scipy.sparse as sparse  # osqp's own dependency

        _require_quadratic_program(program)
        self._program = program
        size = program.num_vars()
        boxes = list(program.bounding_box_constraints())
        blocks, bounds, start = [], [], 0
        for binding in [*boxes, *program.linear_constraints()]:
            evaluator = binding.evaluator()
            block = np.zeros((evaluator.num_constraints(), size))
            block[:, self._indices(binding)] = evaluator.GetDenseA()
            blocks.append(block)
            rows = slice(start, start + block.shape[0])
            bounds.append((evaluator, rows))
            start += block.shape[0]
        self._lower = np.empty(start)
        self._upper = np.empty(start)
        for evaluator, rows in bounds:
            self._lower[rows] = evaluator.lower_bound()
            self._upper[rows] = evaluator.upper_bound()
        # The step's data: the boxes' bounds are written once
        # (``write_program``), the rows' bounds and f by every update.
        self._row_bounds = bounds[len(boxes) :]
        hessian = np.zeros((size, size))
        self._fixed_linear = np.zeros(size)
        for binding in program.quadratic_costs():
            columns = self._indices(binding)
            hessian[np.ix_(columns, columns)] += binding.evaluator().Q()
            self._fixed_linear[columns] += binding.evaluator().b()
        self._linear_costs = [
            (binding.evaluator(), self._indices(binding))
            for binding in program.linear_costs()
        ]
        self._zero_duals = np.zeros(start)
        self._zero_primal = np.zeros(size)
        setup_linear = self._fixed_linear.copy()
        setup_linear[: typical_input_cost.size] += typical_input_cost
        self._initial_rho = 0.1  # OSQP's default, as Drake's setup uses
        self._solver = osqp.OSQP()
        self._solver.setup(
            sparse.triu(sparse.csc_matrix(hessian)).tocsc(),
            setup_linear,
            sparse.csc_matrix(np.vstack(blocks)),
            np.full(start, -OSQP_INFINITY),
            np.full(start, OSQP_INFINITY),
            verbose=False,
            rho=self._initial_rho,
            eps_abs=options.eps_abs,
            eps_rel=options.eps_rel,
            max_iter=options.max_iter,
            polishing=options.polishing,
            adaptive_rho=options.adaptive_rho,
            adaptive_rho_interval=options.adaptive_rho_interval,
            check_termination=options.check_termination,
            warm_starting=True,
        )
        # The compiled workspace: the wrapper's update and solve copy and
        # check what this class already holds (~60 µs a step).
        self._workspace = self._solver._solver
        self._rho_adapted = False

    def _indices(self, binding) -> list[int]:
        return self._program.FindDecisionVariableIndices(binding.variables())

    def _data(self) -> np.ndarray:
        """The linear cost; writes the rows' bounds into the stacked ones."""
        linear = self._fixed_linear.copy()
        for evaluator, columns in self._linear_costs:
            linear[columns] += evaluator.a()
        for evaluator, rows in self._row_bounds:
            self._lower[rows] = evaluator.lower_bound()
            self._upper[rows] = evaluator.upper_bound()
        np.maximum(self._lower, -OSQP_INFINITY, out=self._lower)
        np.minimum(self._upper, OSQP_INFINITY, out=self._upper)
        return linear

    def _start(self, initial_guess: np.ndarray | None) -> np.ndarray:
        """The primal warm start: zeros for none or a non-finite one (as
        Drake's OsqpSolver ignores it)."""
        if initial_guess is None:
            return self._zero_primal
        guess = np.asarray(initial_guess, dtype=float)
        if guess.shape != self._zero_primal.shape:
            raise ValueError(
                f"the initial guess has {guess.size} entries for "
                f"{self._zero_primal.size} decision variables"
            )
        return guess if np.isfinite(guess).all() else self._zero_primal

    def solve(self, initial_guess: np.ndarray | None) -> OsqpAnswer:
        """Solves the program as last updated, from ``initial_guess`` (every
        decision variable; None: zeros) and zero duals."""
        linear = self._data()
        guess = self._start(initial_guess)
        workspace = self._workspace
        # Each call returns OSQP's error code (0: none); data OSQP refuses
        # (a lower bound above its upper) leave the last step's in place.
        if self._rho_adapted and workspace.update_rho(self._initial_rho):
            return self._failed(guess)
        self._rho_adapted = False
        if workspace.update_data_vec(q=linear, l=self._lower, u=self._upper):
            return self._failed(guess)
        if workspace.warm_start(guess, self._zero_duals) or workspace.solve():
            self._rho_adapted = True  # ρ unknown: reset it next time
            return self._failed(guess)
        info = workspace.info  # one read: each makes a new object
        self._rho_adapted = info.rho_updates > 0
        return OsqpAnswer(
            x=np.array(workspace.solution.x),
            success=info.status_val in SOLVED_STATUSES,
            iterations=int(info.iter),
            osqp_solve_time_s=float(info.solve_time),
        )

    @staticmethod
    def _failed(guess: np.ndarray) -> OsqpAnswer:
        return OsqpAnswer(
            x=guess.copy(), success=False, iterations=0, osqp_solve_time_s=0.0
        )


def _osqp_module():
    """The osqp package (1.x: its compiled workspace is used directly)."""
    try:
        import osqp
    except ImportError:
        raise ConfigError(
            "mpc.qp_solver: osqp-workspace needs the osqp package "
            "(pip install 'drake_smpc[workspace]', or 'osqp>=1,<2')"
        ) from None
    if not osqp.__version__.startswith("1."):
        raise ConfigError(
            "mpc.qp_solver: osqp-workspace needs osqp 1.x, found "
            f"{osqp.__version__} (pip install 'osqp>=1,<2')"
        )
    return osqp


def _require_quadratic_program(program: MathematicalProgram) -> None:
    """Only what the workspace writes: boxes, linear rows, linear and
    quadratic costs, no variable scaling."""
    constraints = len(program.bounding_box_constraints()) + len(
        program.linear_constraints()
    )
    costs = len(program.quadratic_costs()) + len(program.linear_costs())
    if (
        constraints != len(program.GetAllConstraints())
        or costs != len(program.GetAllCosts())
        or program.GetVariableScaling()
    ):
        raise ValueError(
            "mpc.qp_solver: osqp-workspace takes a program of bounding "
            "boxes, linear constraints and linear and quadratic costs only"
        )


class WrittenProgram(Protocol):
    """What ``workspace_for`` reads of a ``NominalMpcQp`` (without
    importing it: qp.py imports this module)."""

    program: MathematicalProgram
    params: SlidingModeMpcParams

    def linear_map(self) -> tuple[np.ndarray, np.ndarray]: ...


def workspace_for(qp: WrittenProgram) -> OsqpWorkspace | None:
    """The workspace ``qp.params.qp_solver`` asks for, for the program
    ``qp`` has just written (None: Drake's ``OsqpSolver``). OSQP scales
    the cost by the f it is set up with, so the workspace is set up with
    the largest f that data of unit size (1 rad, rad/s, rad/s²) give
    through ``qp.linear_map()``'s M (f = M data + f0), not with any run's
    own."""
    name = qp.params.qp_solver
    if name == "osqp":
        return None
    if name != "osqp-workspace":
        raise ValueError(f"unknown mpc.qp_solver '{name}'")
    typical = np.abs(qp.linear_map()[0]).sum(axis=1)
    return OsqpWorkspace(qp.program, qp.params.osqp, typical)
