"""The MPC quadratic program on the nominal model (docs/method.md §3, eqs
9–19): written once as a Drake ``MathematicalProgram`` and updated in
place every step.
"""

from __future__ import annotations

import time as wall_clock

import numpy as np
from pydrake.solvers import ClarabelSolver, OsqpSolver, SolverOptions

from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.config.mpc import SlidingModeMpcParams
from drake_smpc.errors import IllPosedProblemError
from drake_smpc.systems.hofa_model import zero_order_hold
from drake_smpc.systems.mpc.preview import ReferencePreview
from drake_smpc.systems.mpc.program import (
    QpSolution,
    osqp_answer,
    solved,
    write_program,
)
from drake_smpc.systems.mpc.rows import (
    block_diagonal,
    constant_input_bounds,
    constraint_rows,
    horizon_braking_reach,
    input_rate_row_bounds,
    input_rate_steps,
    osqp_options,
    prediction_matrices,
)
from drake_smpc.systems.mpc.workspace import workspace_for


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
        position_limit_rad: PositionRanges | np.ndarray,
        velocity_limit_rad_s: np.ndarray,
    ) -> None:
        self.params = params
        self.num_joints = b_bar.shape[1]
        self.num_steps = int(num_steps)
        self.period_s = params.period_s
        self.a_bar = a_bar
        self.b_bar = b_bar
        ranges = PositionRanges.of(position_limit_rad).tightened(
            params.position_margin_rad
        )
        speed = np.asarray(velocity_limit_rad_s) - params.velocity_margin_rad_s
        if np.any(ranges.empty) or np.any(speed <= 0):
            raise IllPosedProblemError(
                "mpc.position_margin_rad / mpc.velocity_margin_rad_s leave "
                f"no room inside the joint limits (tightened ranges "
                f"{ranges.describe()}, speeds {np.round(speed, 4).tolist()})",
                "parameters",
            )
        self.tightened_position_ranges = ranges
        # The state box [lower, upper] of x̄ = [q̄; q̄̇].
        self.tightened_state_range = (
            np.concatenate([ranges.lower, -speed]),
            np.concatenate([ranges.upper, speed]),
        )
        # c = q̄̇_max / ū of the braking rows, per joint, and how far
        # q̄ + c q̄̇ can move over one horizon (``braking_reach``).
        self.braking_coefficient = speed / params.max_nominal_input
        self._braking_reach = horizon_braking_reach(
            speed, self.braking_coefficient, params, self.num_steps
        )
        self._row_map, self._start_map, self._stacked_range = constraint_rows(
            ranges, speed, self.braking_coefficient, params, self.num_steps
        )
        self._solver = OsqpSolver()
        self._solver_options = osqp_options(params.osqp)
        self._backup_solver = (
            ClarabelSolver() if params.backup_solver == "clarabel" else None
        )
        self._transcribe()

    def _transcribe(self) -> None:
        """ZOH discretisation, prediction matrices, H, and the program."""
        self.phi, self.gamma = zero_order_hold(
            self.a_bar, self.b_bar, self.period_s
        )
        self.prediction_free, self.prediction_forced = prediction_matrices(
            self.phi, self.gamma, self.num_steps
        )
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
        self._linear_map = None  # made on first use (linear_map)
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
        self._stacked_state_weight = block_diagonal(self._state_weights())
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
        return len(self._stacked_range[1])

    def _build_program(self) -> None:
        """Writes the program once; data are updated by ``update``."""
        program = write_program(
            self.params,
            self.hessian,
            self.row_forced,
            self.num_slacks,
            self.num_joints,
        )
        self.program = program.program
        self.input_variables = program.inputs
        self._state_rows = program.state_rows
        self._linear_cost = program.linear_cost
        self._rate_rows = program.rate_rows
        self._workspace = workspace_for(self)

    # ------------------------------------------------------------- data
    def problem_data(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
        in_place: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f, lower, upper): linear cost on U and state-row bounds.

        ``in_place``: f is one product with the linear term's matrix
        (``linear_map``); otherwise it is computed term by term, as a
        rebuilding MPC does.
        """
        if in_place:
            linear_map, offset = self.linear_map()
            linear = (
                linear_map
                @ np.concatenate(
                    [nominal_state, virtual_state, reference.stacked_data()]
                )
                + offset
            )
        else:
            linear = self._linear_term(
                self.prediction_free @ nominal_state, virtual_state, reference
            )
        # row_free is prediction_free itself when the rows are the box.
        free_rows = self.row_free @ nominal_state
        lower = self._stacked_range[0] - free_rows
        upper = self._stacked_range[1] - free_rows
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
        in_place: bool = True,
    ) -> None:
        """Writes this step's data into the program (in place).
        ``previous_input``: the τ̄ applied last period, which the input-rate
        rows (``mpc.input_rate_limit``) start from (default zeros);
        ``in_place``: as for ``problem_data``.
        """
        linear, lower, upper = self.problem_data(
            nominal_state, virtual_state, reference, in_place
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
            if previous_input is None:
                previous_input = np.zeros(self.num_joints)
            self._rate_rows.evaluator().set_bounds(
                *input_rate_row_bounds(
                    self.params,
                    nominal_state,
                    self.tightened_state_range,
                    self.braking_coefficient,
                    self._braking_reach,
                    previous_input,
                    self.num_steps,
                )
            )

    def rate_steps(self, nominal_state: np.ndarray) -> np.ndarray:
        """The bound on each joint's |τ̄_j − τ̄_{j−1}| [rad/s²] at
        ``nominal_state`` (``rows.input_rate_steps``)."""
        return input_rate_steps(
            self.params,
            nominal_state,
            self.tightened_state_range,
            self.braking_coefficient,
            self._braking_reach,
        )

    def braking_reach(self) -> np.ndarray:
        """How far [rad] q̄ + c q̄̇ can move over the horizon, per joint:
        N (q̄̇_max Δt + ū (Δt²/2 + c Δt)), c = q̄̇_max / ū. A braking row
        whose margin is larger cannot become active before the next solve
        has seen it."""
        return self._braking_reach.copy()

    def solve(self, initial_inputs: np.ndarray | None = None) -> QpSolution:
        """Solves the program as last updated, warm-started from U."""
        guess = initial_inputs
        if initial_inputs is not None and self.num_slacks:
            guess = np.concatenate([initial_inputs, np.zeros(self.num_slacks)])
        start = wall_clock.perf_counter()
        if self._workspace is not None:
            answer = self._workspace.solve(guess)
        else:
            answer = osqp_answer(
                self._solver.Solve(self.program, guess, self._solver_options)
            )
        elapsed = wall_clock.perf_counter() - start
        inputs = answer.x[: self.num_inputs]  # U comes first
        success = solved(answer.success, inputs)
        backup = False
        if not success and self._backup_solver is not None:
            result = self._backup_solver.Solve(self.program)
            elapsed = wall_clock.perf_counter() - start
            backup_inputs = result.get_x_val()[: self.num_inputs]
            backup = success = solved(result.is_success(), backup_inputs)
            if success:
                inputs = backup_inputs
        return QpSolution(
            inputs=inputs,
            success=success,
            iterations=answer.iterations,
            solve_time_s=elapsed,
            osqp_solve_time_s=answer.osqp_solve_time_s,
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
        """The box U_k of eqs (12)–(14) at ``nominal_state``
        (``rows.constant_input_bounds``)."""
        return constant_input_bounds(
            self.row_forced,
            self.row_free,
            self._stacked_range,
            nominal_state,
            self.num_steps,
            self.params.max_nominal_input,
        )

    def _project(self, nominal_state, unsaturated) -> np.ndarray:
        """Projection onto U_k; the midpoint where U_k is empty."""
        lower, upper = self.constant_input_bounds(nominal_state)
        projected = np.clip(unsaturated, lower, upper)
        empty = lower > upper
        projected[empty] = 0.5 * (lower[empty] + upper[empty])
        return projected

