"""Sliding-mode nominal MPC (docs/method.md §3, eqs 9–19).

``SlidingModeQp`` is the quadratic program of §3.4, written once as a Drake
``MathematicalProgram`` and updated in place every step; ``NominalMpc``
is the LeafSystem that solves it every Δt with ``OsqpSolver`` and holds the
result (zero-order hold) for the HOFA model and the auxiliary controller.
"""

from __future__ import annotations

import time as wall_clock
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from pydrake.common.value import Value
from pydrake.solvers import (
    ClarabelSolver,
    MathematicalProgram,
    MathematicalProgramResult,
    OsqpSolver,
    SolverOptions,
)
from pydrake.systems.framework import Context, DiscreteValues
from pydrake.trajectories import Trajectory
from scipy.linalg import block_diag, solve_continuous_are

from drake_smpc.auxiliary_law import near_limit_share
from drake_smpc.checks import require_finite
from drake_smpc.config import ConstrainedMpcParams, SlidingModeMpcParams
from drake_smpc.errors import IllPosedProblemError
from drake_smpc.hofa_model import zero_order_hold
from drake_smpc.leaf_systems import LeafSystemWithoutContinuousState
from drake_smpc.reference import sample_reference_derivatives

# Layout of the solver_statistics output port.
STATISTICS_FIELDS = (
    "success",
    "iterations",
    "solve_time_s",
    "osqp_solve_time_s",
    "failures_total",
    "backup_solves_total",
)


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
class ReferencePreview:
    """x_d(t_k + jΔt), j = 1..N (2n × N) and τ_r(t_k + jΔt), j = 0..N−1;
    ``stacked`` is [x_d,1; …; x_d,N; τ_r,0; …; τ_r,N−1] (3nN), the layout
    the QP's linear term reads (computed from the others if not given)."""

    states: np.ndarray
    feedforward: np.ndarray
    current_state: np.ndarray
    stacked: np.ndarray | None = None

    def stacked_data(self) -> np.ndarray:
        if self.stacked is not None:
            return self.stacked
        return np.concatenate(
            [self.states.T.reshape(-1), self.feedforward.T.reshape(-1)]
        )


def reference_samples(
    trajectory: Trajectory, times: np.ndarray, a0: np.ndarray, a1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """x_d = [q_d; q̇_d] (2n × len) and τ_r = q̈_d + A1 q̇_d + A0 q_d
    (n × len), the reference feed-forward of eq (8), at ``times``."""
    q, qd, qdd = sample_reference_derivatives(trajectory, times, (0, 1, 2))
    feedforward = qdd + a1[:, None] * qd + a0[:, None] * q
    return np.vstack([q, qd]), feedforward


def preview_reference(
    trajectory: Trajectory,
    time: float,
    period_s: float,
    num_steps: int,
    a0: np.ndarray,
    a1: np.ndarray,
) -> ReferencePreview:
    """Samples q_d and its derivatives over the horizon (docs/method.md §3.4)
    starting at ``time``."""
    times = time + period_s * np.arange(num_steps + 1)
    states, feedforward = reference_samples(trajectory, times, a0, a1)
    return ReferencePreview(
        states=states[:, 1:],
        feedforward=feedforward[:, :-1],
        current_state=states[:, 0],
    )


class PreviewTable:
    """The reference previews on the MPC's grid t_k = kΔt, sampled
    ``CHUNK_STEPS`` updates at a time (one vectorised call per chunk
    instead of one per update, which inside the running loop costs ~100 µs
    of cold numpy calls). A memo of a pure function of (trajectory, k): it
    holds no run state, so a fresh Context still means a fresh run; times
    off the grid are sampled directly (``preview_reference``)."""

    CHUNK_STEPS = 100

    def __init__(
        self,
        period_s: float,
        num_steps: int,
        a0: np.ndarray,
        a1: np.ndarray,
    ) -> None:
        self._period = period_s
        self._steps = num_steps
        self._a0, self._a1 = a0, a1
        self._trajectory: Trajectory | None = None
        self._first = 0
        self._count = 0

    def preview(self, trajectory: Trajectory, time: float) -> ReferencePreview:
        index = round(time / self._period)
        if index < 0 or time != index * self._period:
            return preview_reference(
                trajectory, time, self._period, self._steps, self._a0,
                self._a1,
            )  # fmt: skip
        if trajectory is not self._trajectory or not (
            self._first <= index < self._first + self._count
        ):
            self._fill(trajectory, index)
        row = index - self._first
        steps = self._steps
        return ReferencePreview(
            states=self._states[:, row + 1 : row + steps + 1],
            feedforward=self._feedforward[:, row : row + steps],
            current_state=self._states[:, row],
            stacked=self._stacked[row],
        )

    def _fill(self, trajectory: Trajectory, first: int) -> None:
        """Samples t_k, k = first … first + CHUNK_STEPS + N."""
        count, steps = self.CHUNK_STEPS, self._steps
        times = self._period * np.arange(first, first + count + steps + 1)
        states, feedforward = reference_samples(
            trajectory, times, self._a0, self._a1
        )
        # Row r: x_d at k+1 … k+N, then τ_r at k … k+N−1 (k = first + r).
        future = sliding_window_view(states[:, 1:], steps, axis=1)[:, :count]
        inputs = sliding_window_view(feedforward, steps, axis=1)[:, :count]
        self._stacked = np.hstack(
            [
                future.transpose(1, 2, 0).reshape(count, -1),
                inputs.transpose(1, 2, 0).reshape(count, -1),
            ]
        )
        self._states, self._feedforward = states, feedforward
        self._trajectory, self._first, self._count = trajectory, first, count


class NominalMpcQp:
    """The MPC quadratic program on the nominal model x̄⁺ = Φ x̄ + Γ u.

    Decision variables U = [u_0; …; u_{N−1}] (and, with soft constraints,
    slacks ε ≥ 0 on the 2nN state rows). State rows (11): the predicted
    x̄_j, j = 1..N, stay inside the limits tightened by δ_q, δ_v; |u| ≤ ū.
    The cost ½ UᵀHU + fᵀU is the subclass's: ``SlidingModeQp`` (§3.4) or
    ``ConstrainedMpcQp`` (the CMPC baseline, §3.6).

    The program is written once; only the linear cost and the row bounds
    change from step to step, and they are updated in place
    (``UpdateCoefficients``, ``set_bounds``).
    """

    def __init__(
        self,
        a_bar: np.ndarray,
        b_bar: np.ndarray,
        params: SlidingModeMpcParams,
        num_steps: int,
        position_limit_rad: np.ndarray,
        velocity_limit_rad_s: np.ndarray,
    ) -> None:
        self.params = params
        self.num_joints = b_bar.shape[1]
        self.num_steps = int(num_steps)
        self.period_s = params.period_s
        self.a_bar = a_bar
        self.b_bar = b_bar
        tightened = np.concatenate(
            [
                np.asarray(position_limit_rad) - params.position_margin_rad,
                np.asarray(velocity_limit_rad_s) - params.velocity_margin_rad_s,
            ]
        )
        if np.any(tightened <= 0):
            raise IllPosedProblemError(
                "mpc.position_margin_rad / mpc.velocity_margin_rad_s leave "
                "no room inside the joint limits (tightened limits "
                f"{np.round(tightened, 4).tolist()})",
                "parameters",
            )
        self.tightened_state_limit = tightened
        # c = q̄̇_max / ū of the braking rows, per joint, and how far
        # q̄ + c q̄̇ can move over one horizon (``braking_reach``).
        self.braking_coefficient = (
            tightened[self.num_joints :] / params.max_nominal_input
        )
        self._braking_reach = self._horizon_braking_reach()
        self._row_map, self._start_map, self._stacked_limit = (
            self._constraint_rows(tightened)
        )
        self._solver = OsqpSolver()
        self._solver_options = self._make_solver_options()
        self._backup_solver = (
            ClarabelSolver() if params.backup_solver == "clarabel" else None
        )
        # Benchmark only: "program" rebuilds the MathematicalProgram every
        # step, "transcription" also the discretisation and the condensed
        # matrices (what a from-scratch MPC does every step).
        self.rebuild_each_step: str | None = None
        self._transcribe()

    def _constraint_rows(
        self, tightened: np.ndarray
    ) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray]:
        """(R, R0, limit): the constraint rows are
        |R [x̄_1; …; x̄_N] + R0 x̄_k| ≤ limit.

        R is None for the state box alone (eq 11). Each step j = 1..N adds
        (docs/method.md §14.5), where chosen:

        * ``braking_rows``: |q̄_j + c q̄̇_j| ≤ q̄_max, c = q̄̇_max / ū per
          joint. From any state of the set, braking with u = −ū sign(q̄̇)
          keeps it, so the QP that was feasible once stays feasible
          whatever the reference does.
        * ``velocity_approach_rate`` κ > 0: |q̄̇_j − ρ q̄̇_{j−1}| ≤ (1 − ρ)
          q̄̇_max, ρ = e^{−κΔt}: the nominal nears its speed limit
          exponentially instead of at full ū, so the arm's acceleration
          changes smoothly there (and the constraint layer's velocity
          barrier, at least as fast, never binds on a nominal motion).
        """
        n, steps = self.num_joints, self.num_steps
        stacked = np.tile(tightened, steps)
        approach = self.params.velocity_approach_rate
        if not self.params.braking_rows and approach <= 0.0:
            return None, None, stacked
        position, velocity = tightened[:n], tightened[n:]
        states = 2 * n
        if approach > 0.0:
            # The approach rows imply |q̄̇_j| ≤ q̄̇_max (by induction from
            # |q̄̇_k| ≤ q̄̇_max); with the velocity box too, both are active
            # at the speed limit: a degenerate active set on which OSQP
            # ran out of iterations (0.003 rad/s² from the optimum).
            blocks = [np.hstack([np.eye(n), np.zeros((n, n))])]
            limits = [position]
        else:
            blocks = [np.eye(states)]
            limits = [tightened]
        if self.params.braking_rows:
            blocks.append(
                np.hstack([np.eye(n), np.diag(self.braking_coefficient)])
            )
            limits.append(position)
        if approach > 0.0:
            blocks.append(np.hstack([np.zeros((n, n)), np.eye(n)]))
            limits.append(velocity)
        step_rows = np.vstack(blocks)
        rows_per_step = step_rows.shape[0]
        row_map = np.kron(np.eye(steps), step_rows)
        start_map = np.zeros((rows_per_step * steps, states))
        limit = np.tile(np.concatenate(limits), steps)
        if approach > 0.0:
            decay = float(np.exp(-approach * self.period_s))
            previous = np.hstack([np.zeros((n, n)), -decay * np.eye(n)])
            first = rows_per_step - n  # the approach rows of each step
            for j in range(steps):
                rows = slice(j * rows_per_step + first, (j + 1) * rows_per_step)
                if j == 0:
                    start_map[rows] = previous
                else:
                    row_map[rows, (j - 1) * states : j * states] = previous
                limit[rows] = (1.0 - decay) * velocity
        return row_map, start_map, limit

    def _transcribe(self) -> None:
        """ZOH discretisation, prediction matrices, H, and the program."""
        self.phi, self.gamma = zero_order_hold(
            self.a_bar, self.b_bar, self.period_s
        )
        self.prediction_free, self.prediction_forced = self._prediction()
        # The constraint rows as maps of U and of x̄_k.
        if self._row_map is None:
            self.row_forced = self.prediction_forced
            self.row_free = self.prediction_free
        else:
            self.row_forced = self._row_map @ self.prediction_forced
            self.row_free = (
                self._row_map @ self.prediction_free + self._start_map
            )
        self.hessian = self._hessian()
        self._linear_map = None  # made on the first in-place update
        self._build_program()

    # ---------------------------------------------------- cost (override)
    # The cost is Σ_j ½ x̄ⱼᵀ Q_j x̄ⱼ + q_jᵀ x̄ⱼ + ½ Uᵀ R̄ U + r̄ᵀ U over the
    # predicted states x̄_1..x̄_N: the subclass gives Q_j, R̄ (constant) and
    # q̄, r̄ (this step's). Both formulations are built from these pieces.
    def _state_weights(self) -> list[np.ndarray]:
        raise NotImplementedError

    def _input_weight(self) -> np.ndarray:
        raise NotImplementedError

    def _state_linear(
        self, virtual_state: np.ndarray, reference: ReferencePreview
    ) -> np.ndarray:
        raise NotImplementedError

    def _input_linear(self, reference: ReferencePreview) -> np.ndarray:
        raise NotImplementedError

    def _hessian(self) -> np.ndarray:
        """H of the condensed QP: Sᵀ Q̄ S + R̄."""
        self._stacked_state_weight = block_diag(*self._state_weights())
        forced = self.prediction_forced
        return forced.T @ self._stacked_state_weight @ forced + (
            self._input_weight()
        )

    def _linear_term(
        self,
        free_response: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
    ) -> np.ndarray:
        """f of the condensed QP: Sᵀ (Q̄ F x̄_k + q̄) + r̄."""
        return self.prediction_forced.T @ (
            self._stacked_state_weight @ free_response
            + self._state_linear(virtual_state, reference)
        ) + self._input_linear(reference)

    def terminal_control(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Fallback input when the solve fails, and its Δτ correction."""
        raise NotImplementedError

    # ------------------------------------------------------------ set-up
    def _prediction(self) -> tuple[np.ndarray, np.ndarray]:
        """F, S of eq (10): stacked x̄_j = F_j x̄_k + S_j U, j = 1..N."""
        n, steps = self.num_joints, self.num_steps
        states = 2 * n
        free = np.zeros((states * steps, states))
        forced = np.zeros((states * steps, n * steps))
        power = np.eye(states)
        for j in range(steps):
            power = self.phi @ power
            free[j * states : (j + 1) * states] = power
            for move in range(j + 1):
                block = np.linalg.matrix_power(self.phi, j - move) @ self.gamma
                rows = slice(j * states, (j + 1) * states)
                forced[rows, move * n : (move + 1) * n] = block
        return free, forced

    def _make_solver_options(self) -> SolverOptions:
        options = SolverOptions()
        osqp = self.params.osqp
        solver_id = OsqpSolver.id()
        options.SetOption(solver_id, "eps_abs", osqp.eps_abs)
        options.SetOption(solver_id, "eps_rel", osqp.eps_rel)
        options.SetOption(solver_id, "max_iter", int(osqp.max_iter))
        options.SetOption(solver_id, "polishing", int(osqp.polishing))
        options.SetOption(solver_id, "adaptive_rho", int(osqp.adaptive_rho))
        options.SetOption(
            solver_id, "adaptive_rho_interval", int(osqp.adaptive_rho_interval)
        )
        options.SetOption(
            solver_id, "check_termination", int(osqp.check_termination)
        )
        options.SetOption(solver_id, "verbose", 0)
        return options

    @property
    def solver_options(self) -> SolverOptions:
        """The OSQP options every solve uses."""
        return self._solver_options

    @property
    def num_inputs(self) -> int:
        return self.num_joints * self.num_steps

    @property
    def num_slacks(self) -> int:
        """One slack per constraint row, if soft constraints."""
        if not self.params.soft_constraints:
            return 0
        return len(self._stacked_limit)

    def _build_program(self) -> None:
        """Writes the program once; data are updated by ``update``."""
        params = self.params
        prog = MathematicalProgram()
        inputs = prog.NewContinuousVariables(self.num_inputs, "U")
        rows = self.row_forced
        zeros = np.zeros(rows.shape[0])
        limit = params.max_nominal_input * np.ones(self.num_inputs)
        prog.AddBoundingBoxConstraint(-limit, limit, inputs)
        prog.AddQuadraticCost(
            self.hessian, np.zeros(self.num_inputs), inputs, is_convex=True
        )
        if params.soft_constraints:
            slacks = prog.NewContinuousVariables(self.num_slacks, "slack")
            prog.AddBoundingBoxConstraint(0.0, np.inf, slacks)
            prog.AddQuadraticCost(
                2.0 * params.slack_quadratic_weight * np.eye(self.num_slacks),
                params.slack_linear_weight * np.ones(self.num_slacks),
                slacks,
                is_convex=True,
            )
            eye = np.eye(rows.shape[0])
            upper_rows = prog.AddLinearConstraint(
                np.hstack([rows, -eye]),
                np.full_like(zeros, -np.inf),
                zeros,
                np.concatenate([inputs, slacks]),
            )
            lower_rows = prog.AddLinearConstraint(
                np.hstack([rows, eye]),
                zeros,
                np.full_like(zeros, np.inf),
                np.concatenate([inputs, slacks]),
            )
            self._state_rows = (upper_rows, lower_rows)
        else:
            self._state_rows = (
                prog.AddLinearConstraint(rows, zeros, zeros, inputs),
            )
        self._linear_cost = prog.AddLinearCost(
            np.zeros(self.num_inputs), 0.0, inputs
        )
        self._rate_rows = None
        if params.input_rate_limit > 0.0:
            # |τ̄_j − τ̄_{j−1}| ≤ J Δt, τ̄_0 the input applied last period
            # (docs/method.md §14.5); its bounds are set in ``update``.
            n = self.num_joints
            difference = np.eye(self.num_inputs) - np.eye(self.num_inputs, k=-n)
            step = params.input_rate_limit * self.period_s
            self._rate_rows = prog.AddLinearConstraint(
                difference,
                np.full(self.num_inputs, -step),
                np.full(self.num_inputs, step),
                inputs,
            )
        self.program = prog
        self.input_variables = inputs

    # ------------------------------------------------------------- data
    def problem_data(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f, lower, upper): linear cost on U and state-row bounds.

        In place, f is one product with the linear term's matrix
        (``linear_map``); a rebuilding MPC computes it term by term.
        """
        free_response = self.prediction_free @ nominal_state
        if self.rebuild_each_step is None:
            linear_map, offset = self.linear_map()
            linear = (
                linear_map
                @ np.concatenate(
                    [nominal_state, virtual_state, reference.stacked_data()]
                )
                + offset
            )
        else:
            linear = self._linear_term(free_response, virtual_state, reference)
        free_rows = (
            free_response
            if self._row_map is None
            else self.row_free @ nominal_state
        )
        lower = -self._stacked_limit - free_rows
        upper = self._stacked_limit - free_rows
        return linear, lower, upper

    def linear_map(self) -> tuple[np.ndarray, np.ndarray]:
        """(M, f0) with f = M [x̄; ϑ; x_d,1..N; τ_r,0..N−1] + f0.

        f is affine in these data, so M's columns are its values on unit
        vectors less its value f0 at zero (the subclass's own formula,
        evaluated once per transcription).
        """
        if self._linear_map is None:
            n, steps = self.num_joints, self.num_steps
            sizes = [2 * n, 2 * n, 2 * n * steps, n * steps]
            splits = np.cumsum(sizes)[:-1]

            def term(data: np.ndarray) -> np.ndarray:
                state, virtual, future, inputs = np.split(data, splits)
                reference = ReferencePreview(
                    states=future.reshape(steps, 2 * n).T,
                    feedforward=inputs.reshape(steps, n).T,
                    current_state=np.zeros(2 * n),
                )
                return self._linear_term(
                    self.prediction_free @ state, virtual, reference
                )

            offset = term(np.zeros(sum(sizes)))
            columns = [term(unit) - offset for unit in np.eye(sum(sizes))]
            self._linear_map = (np.column_stack(columns), offset)
        return self._linear_map

    def update(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
        previous_input: np.ndarray | None = None,
    ) -> None:
        """Writes this step's data into the program (in place).
        ``previous_input``: the τ̄ applied last period, which the input-rate
        rows (``mpc.input_rate_limit``) start from (default zeros).

        With ``rebuild_each_step`` (for the benchmark only) the program, or
        the whole transcription, is written anew first: the pattern Drake
        removed its linear MPC for.
        """
        if self.rebuild_each_step == "program":
            self._build_program()
        elif self.rebuild_each_step == "transcription":
            self._transcribe()
        linear, lower, upper = self.problem_data(
            nominal_state, virtual_state, reference
        )
        self._linear_cost.evaluator().UpdateCoefficients(linear, 0.0)
        if self.params.soft_constraints:
            upper_rows, lower_rows = self._state_rows
            upper_rows.evaluator().set_bounds(
                np.full_like(upper, -np.inf), upper
            )
            lower_rows.evaluator().set_bounds(
                lower, np.full_like(lower, np.inf)
            )
        else:
            (rows,) = self._state_rows
            rows.evaluator().set_bounds(lower, upper)
        if self._rate_rows is not None:
            n = self.num_joints
            step = np.tile(self.rate_steps(nominal_state), self.num_steps)
            start = np.zeros(self.num_inputs)
            if previous_input is not None:
                start[:n] = previous_input
            self._rate_rows.evaluator().set_bounds(start - step, start + step)

    def rate_steps(self, nominal_state: np.ndarray) -> np.ndarray:
        """The bound on each joint's |τ̄_j − τ̄_{j−1}| [rad/s²] at
        ``nominal_state`` (docs/method.md §14.5), size n: J Δt while some
        joint's nominal speed is within w of its tightened limit, 2ū (never
        binding, |τ̄| ≤ ū) below q̄̇_max − 2w, linear in between; J Δt
        everywhere when w = 0. A joint whose braking row can be reached
        within the horizon is exempt (2ū): the rows' recursive feasibility
        needs an instant −ū there (``braking_reach``)."""
        params = self.params
        n = self.num_joints
        bound = params.input_rate_limit * self.period_s
        free = 2.0 * params.max_nominal_input
        band = params.input_rate_limit_band_rad_s
        state = np.asarray(nominal_state, dtype=float)
        share = 1.0
        if band > 0.0:
            share = near_limit_share(
                state[n : 2 * n], self.tightened_state_limit[n:], band
            )
        steps = np.full(n, bound + (1.0 - share) * max(free - bound, 0.0))
        if params.braking_rows and params.rate_rows_exempt_braking:
            position = self.tightened_state_limit[:n]
            braking = self.braking_coefficient
            reach = self._braking_reach
            margin = position - np.abs(state[:n] + braking * state[n : 2 * n])
            exempt = np.clip((2.0 * reach - margin) / reach, 0.0, 1.0)
            steps += exempt * np.maximum(free - steps, 0.0)
        return steps

    def braking_reach(self) -> np.ndarray:
        """How far [rad] q̄ + c q̄̇ can move over the horizon, per joint:
        N (q̄̇_max Δt + ū (Δt²/2 + c Δt)), c = q̄̇_max / ū. A braking row
        whose margin is larger cannot become active before the next solve
        has seen it."""
        return self._braking_reach.copy()

    def _horizon_braking_reach(self) -> np.ndarray:
        params, dt = self.params, self.period_s
        speed = self.tightened_state_limit[self.num_joints :]
        per_step = speed * dt + params.max_nominal_input * (
            dt * dt / 2.0 + self.braking_coefficient * dt
        )
        return self.num_steps * per_step

    def solve(self, initial_inputs: np.ndarray | None = None) -> QpSolution:
        """Solves the program as last updated, warm-started from U."""
        guess = None
        if initial_inputs is not None:
            guess = np.concatenate([initial_inputs, np.zeros(self.num_slacks)])
        start = wall_clock.perf_counter()
        result = self._solver.Solve(self.program, guess, self._solver_options)
        elapsed = wall_clock.perf_counter() - start
        details = result.get_solver_details()
        inputs = result.get_x_val()[: self.num_inputs]  # U comes first
        success = _solved(result, inputs)
        backup = False
        if not success and self._backup_solver is not None:
            result = self._backup_solver.Solve(self.program)
            elapsed = wall_clock.perf_counter() - start
            backup_inputs = result.get_x_val()[: self.num_inputs]
            backup = success = _solved(result, backup_inputs)
            if success:
                inputs = backup_inputs
        return QpSolution(
            inputs=inputs,
            success=success,
            iterations=int(details.iter),
            solve_time_s=elapsed,
            osqp_solve_time_s=float(details.solve_time),
            backup=backup,
        )

    def solve_fresh(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
        initial_inputs: np.ndarray | None = None,
    ) -> QpSolution:
        """Builds a new program for this data and solves it (for checks)."""
        self._build_program()
        self.update(nominal_state, virtual_state, reference)
        return self.solve(initial_inputs)

    # --------------------------------------------------------- analysis
    def predicted_states(
        self, nominal_state: np.ndarray, inputs: np.ndarray
    ) -> np.ndarray:
        """x̄_1..x̄_N of eq (10) as a (2n × N) array."""
        stacked = (
            self.prediction_free @ nominal_state
            + self.prediction_forced @ inputs
        )
        return stacked.reshape(self.num_steps, -1).T

    def constant_input_bounds(
        self, nominal_state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The box U_k of eqs (12)–(14): constant inputs that keep x̄_j, j =
        1..N, inside the tightened limits, intersected with |u| ≤ ū."""
        n = self.num_joints
        hold = self.row_forced @ np.kron(
            np.ones((self.num_steps, 1)), np.eye(n)
        )
        free = self.row_free @ nominal_state
        lower = np.full(n, -self.params.max_nominal_input)
        upper = np.full(n, self.params.max_nominal_input)
        for row in range(hold.shape[0]):
            joint = int(np.argmax(np.abs(hold[row])))
            coefficient = hold[row, joint]
            if abs(coefficient) < 1e-12:
                continue
            bounds = (
                np.array(
                    [
                        -self._stacked_limit[row] - free[row],
                        self._stacked_limit[row] - free[row],
                    ]
                )
                / coefficient
            )
            lower[joint] = max(lower[joint], bounds.min())
            upper[joint] = min(upper[joint], bounds.max())
        return lower, upper

    def _project(self, nominal_state, unsaturated) -> np.ndarray:
        """Projection onto U_k; the midpoint where U_k is empty."""
        lower, upper = self.constant_input_bounds(nominal_state)
        projected = np.clip(unsaturated, lower, upper)
        empty = lower > upper
        projected[empty] = 0.5 * (lower[empty] + upper[empty])
        return projected


class SlidingModeQp(NominalMpcQp):
    """The sliding-mode MPC of docs/method.md §3.4.

    Sliding variable s = C_s (x̄ − x_d − ϑ), C_s = [c I]; cost
    ½ Σ_j sⱼᵀ W_j sⱼ + ½ ρΔt ‖U − U_ref‖² with W_j = Δt Q_s (j < N) and
    P = (1+ε) Δt Q_s / (1 − e^{−2 k_s Δt}) (j = N, condition (17)); no
    terminal set.
    """

    def __init__(
        self,
        a_bar: np.ndarray,
        b_bar: np.ndarray,
        params: SlidingModeMpcParams,
        sliding_gain: np.ndarray,
        position_limit_rad: np.ndarray,
        velocity_limit_rad_s: np.ndarray,
    ) -> None:
        n = b_bar.shape[1]
        steps = params.num_steps()
        self.sliding_matrix = np.hstack([np.diag(sliding_gain), np.eye(n)])
        stage_weight = params.stage_weight * np.eye(n)
        decay = np.exp(-params.reaching_gain * params.period_s)
        # Terminal weight from the discrete form of condition (17).
        self.terminal_weight = (
            (1.0 + params.terminal_weight_margin)
            * params.period_s
            * stage_weight
            / (1.0 - decay**2)
        )
        self._weights = _horizon_weights(
            params.period_s * stage_weight, self.terminal_weight, steps
        )
        super().__init__(
            a_bar,
            b_bar,
            params,
            steps,
            position_limit_rad,
            velocity_limit_rad_s,
        )

    def _state_weights(self) -> list[np.ndarray]:
        # ½ sᵀ W s with s = C_s (x − a): Q_j = C_sᵀ W_j C_s.
        return [
            self.sliding_matrix.T @ weight @ self.sliding_matrix
            for weight in self._weights
        ]

    def _input_weight(self) -> np.ndarray:
        return (
            self.params.input_regularization
            * self.params.period_s
            * np.eye(self.num_inputs)
        )

    def _state_linear(
        self, virtual_state: np.ndarray, reference: ReferencePreview
    ) -> np.ndarray:
        # q_j = −Q_j a_j with a_j = x_d,j + ϑ_j (ϑ_j = Φʲ ϑ_k).
        targets = reference.states.T.reshape(-1) + (
            self.prediction_free @ virtual_state
        )
        return -self._stacked_state_weight @ targets

    def _input_linear(self, reference: ReferencePreview) -> np.ndarray:
        return (
            -self.params.input_regularization
            * self.params.period_s
            * reference.feedforward.T.reshape(-1)
        )

    def terminal_control(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Projected terminal controller (19) and Δτ = τ_fmpc − τ̄_u.

        τ̄_u = τ_r − C_s Ā ě − k_s s with ě = x̄ − x_d − ϑ, s = C_s ě; the
        projection is onto U_k. Where U_k is empty (the tightened limits
        cannot all be met by a constant input) its midpoint is used.
        """
        deviation = nominal_state - reference.current_state - virtual_state
        sliding = self.sliding_matrix @ deviation
        unsaturated = (
            reference.feedforward[:, 0]
            - self.sliding_matrix @ self.a_bar @ deviation
            - self.params.reaching_gain * sliding
        )
        projected = self._project(nominal_state, unsaturated)
        return projected, projected - unsaturated


class ConstrainedMpcQp(NominalMpcQp):
    """The CMPC baseline (docs/method.md §3.6): the standard quadratic cost.

    J = Σ_{j<N} Δt ēⱼᵀ Q ēⱼ + Σ_j Δt uⱼᵀ R uⱼ + ē_Nᵀ Q_N ē_N with ē = x̄ − x_d
    and Q_N from the continuous-time algebraic Riccati equation; the same
    nominal model and state rows as the sliding-mode MPC. Its fallback is
    the projected LQR law u = τ_r − K ē, K = R⁻¹ B̄ᵀ Q_N.
    """

    def __init__(
        self,
        a_bar: np.ndarray,
        b_bar: np.ndarray,
        params: SlidingModeMpcParams,
        cost: ConstrainedMpcParams,
        position_limit_rad: np.ndarray,
        velocity_limit_rad_s: np.ndarray,
    ) -> None:
        n = b_bar.shape[1]
        steps = cost.num_steps(params.period_s)
        self.state_weight = np.diag(
            [cost.position_weight] * n + [cost.velocity_weight] * n
        )
        self.input_weight = cost.input_weight * np.eye(n)
        self.terminal_weight = solve_continuous_are(
            a_bar, b_bar, self.state_weight, self.input_weight
        )
        self.feedback_gain = np.linalg.solve(
            self.input_weight, b_bar.T @ self.terminal_weight
        )
        self._weights = _horizon_weights(
            params.period_s * self.state_weight, self.terminal_weight, steps
        )
        super().__init__(
            a_bar,
            b_bar,
            params,
            steps,
            position_limit_rad,
            velocity_limit_rad_s,
        )

    def _state_weights(self) -> list[np.ndarray]:
        return self._weights

    def _input_weight(self) -> np.ndarray:
        blocks = [self.params.period_s * self.input_weight] * self.num_steps
        return block_diag(*blocks)

    def _state_linear(
        self, virtual_state: np.ndarray, reference: ReferencePreview
    ) -> np.ndarray:
        return -self._stacked_state_weight @ reference.states.T.reshape(-1)

    def _input_linear(self, reference: ReferencePreview) -> np.ndarray:
        return np.zeros(self.num_inputs)

    def terminal_control(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Projected LQR law; no virtual state (Δτ reported as 0)."""
        error = nominal_state - reference.current_state
        unsaturated = reference.feedforward[:, 0] - self.feedback_gain @ error
        projected = self._project(nominal_state, unsaturated)
        return projected, np.zeros_like(projected)


def _solved(result: MathematicalProgramResult, inputs: np.ndarray) -> bool:
    return bool(result.is_success()) and bool(np.all(np.isfinite(inputs)))


def _horizon_weights(
    stage: np.ndarray, terminal: np.ndarray, steps: int
) -> list[np.ndarray]:
    """W_1 … W_N: the stage weight for j < N, the terminal one for j = N."""
    return [stage] * (steps - 1) + [terminal]


class NominalMpc(LeafSystemWithoutContinuousState):
    """Nominal MPC solved every Δt (docs/method.md §3): the sliding-mode MPC
    with a ``SlidingModeQp``, the CMPC baselines with a ``ConstrainedMpcQp``.

    At t_k = kΔt it reads the nominal state, previews the reference over
    T = NΔt, updates the QP in place and solves it with OSQP (warm-started
    from the shifted previous solution). It applies u_0 until t_{k+1}. A
    program OSQP does not solve is solved again with Clarabel
    (``mpc.backup_solver``). If that fails too it applies the QP's
    projected terminal controller (19)
    and updates the virtual state ϑ ← Φϑ + ΓΔτ (recursive-feasibility
    fallback, §3.3–3.5); after a successful solve ϑ = 0 (Remark 1).

    Inputs:
        nominal_state: x̄ = [q̄; q̄̇], size 2n [rad, rad/s].
        reference_trajectory: q_d(t) as a Drake ``Trajectory`` (abstract,
            n rows [rad]; derivatives up to 2 are previewed).
    Outputs:
        nominal_input: τ̄ held since the last solve, size n [rad/s²].
        solver_statistics: [success (0/1), OSQP iterations, solve wall time
            [s], OSQP solve_time [s], failures so far, backup-solver solves
            so far], size 6.
    State (discrete, updated every Δt):
        τ̄ (n), warm start U (nN), virtual state ϑ (2n), statistics (6).
    """

    def __init__(
        self,
        qp: NominalMpcQp,
        a0: np.ndarray,
        a1: np.ndarray,
    ) -> None:
        super().__init__()
        self._qp = qp
        self._a0 = np.asarray(a0, dtype=float)
        self._a1 = np.asarray(a1, dtype=float)
        self._previews = PreviewTable(
            qp.period_s, qp.num_steps, self._a0, self._a1
        )
        n = qp.num_joints
        self._nominal_state_port = self.DeclareVectorInputPort(
            "nominal_state", 2 * n
        )
        self._reference_port = self.DeclareAbstractInputPort(
            "reference_trajectory", Value[object]()
        )
        self._input_index = self.DeclareDiscreteState(n)
        self._warm_start_index = self.DeclareDiscreteState(qp.num_inputs)
        self._virtual_state_index = self.DeclareDiscreteState(2 * n)
        self._statistics_index = self.DeclareDiscreteState(
            len(STATISTICS_FIELDS)
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=qp.period_s, offset_sec=0.0, update=self._solve_step
        )
        self.DeclareStateOutputPort("nominal_input", self._input_index)
        self.DeclareStateOutputPort("solver_statistics", self._statistics_index)

    @property
    def qp(self) -> NominalMpcQp:
        return self._qp

    def preview(
        self, context: Context, time: float | None = None
    ) -> ReferencePreview:
        """The reference input over the horizon starting at ``time``
        (default: the context's time)."""
        return self._previews.preview(
            self._reference_port.Eval(context),
            context.get_time() if time is None else time,
        )

    def _solve_step(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        nominal_state = require_finite(
            self._nominal_state_port.Eval(context), "nominal_state", "mpc"
        )
        virtual_state = context.get_discrete_state(
            self._virtual_state_index
        ).value()
        warm_start = context.get_discrete_state(self._warm_start_index).value()
        failures, backups = context.get_discrete_state(
            self._statistics_index
        ).value()[-2:]
        reference = self.preview(context)
        applied = context.get_discrete_state(self._input_index).value()
        self._qp.update(nominal_state, virtual_state, reference, applied)
        solution = self._qp.solve(warm_start)
        n = self._qp.num_joints
        if solution.success:
            applied = solution.inputs[:n]
            next_virtual_state = np.zeros_like(virtual_state)
            next_warm_start = np.concatenate(
                [solution.inputs[n:], solution.inputs[-n:]]
            )
        else:
            applied, correction = self._qp.terminal_control(
                nominal_state, virtual_state, reference
            )
            next_virtual_state = (
                self._qp.phi @ virtual_state + self._qp.gamma @ correction
            )
            next_warm_start = np.tile(applied, self._qp.num_steps)
            failures += 1
        discrete_state.get_mutable_vector(self._input_index).SetFromVector(
            applied
        )
        discrete_state.get_mutable_vector(self._warm_start_index).SetFromVector(
            next_warm_start
        )
        discrete_state.get_mutable_vector(
            self._virtual_state_index
        ).SetFromVector(next_virtual_state)
        discrete_state.get_mutable_vector(self._statistics_index).SetFromVector(
            [
                float(solution.success),
                float(solution.iterations),
                solution.solve_time_s,
                solution.osqp_solve_time_s,
                failures,
                backups + float(solution.backup),
            ]
        )
