"""The pieces of the MPC's QP that do not change from step to step: the
prediction matrices of eq (10) and its block-diagonal weights, the
constraint rows (eq 11 and docs/
method.md §14.5), the braking rows' reach, the constant-input box of eqs
(12)–(14), and OSQP's options. ``NominalMpcQp`` (``qp.py``) builds its
program from them once.
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import OsqpSolver, SolverOptions

from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.config.mpc import OsqpOptions, SlidingModeMpcParams
from drake_smpc.systems.auxiliary.law import near_limit_share
from drake_smpc.systems.kernels import kernel


def prediction_matrices(
    phi: np.ndarray, gamma: np.ndarray, num_steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """F, S of eq (10): stacked x̄_j = F_j x̄_k + S_j U, j = 1..N."""
    n, steps = gamma.shape[1], num_steps
    states = 2 * n
    free = np.zeros((states * steps, states))
    forced = np.zeros((states * steps, n * steps))
    power = np.eye(states)
    for j in range(steps):
        power = phi @ power
        free[j * states : (j + 1) * states] = power
        for move in range(j + 1):
            block = np.linalg.matrix_power(phi, j - move) @ gamma
            rows = slice(j * states, (j + 1) * states)
            forced[rows, move * n : (move + 1) * n] = block
    return free, forced


def block_diagonal(blocks: list[np.ndarray]) -> np.ndarray:
    """The blocks on the diagonal of one matrix, zeros elsewhere
    (``scipy.linalg.block_diag`` without importing SciPy, 0.2 s of every
    command's start)."""
    rows = sum(block.shape[0] for block in blocks)
    columns = sum(block.shape[1] for block in blocks)
    matrix = np.zeros((rows, columns))
    row = column = 0
    for block in blocks:
        height, width = block.shape
        matrix[row : row + height, column : column + width] = block
        row, column = row + height, column + width
    return matrix


def constraint_rows(
    ranges: PositionRanges,
    speed_limit: np.ndarray,
    braking_coefficient: np.ndarray,
    params: SlidingModeMpcParams,
    num_steps: int,
) -> tuple[np.ndarray | None, np.ndarray | None, tuple[np.ndarray, np.ndarray]]:
    """(R, R0, (lower, upper)): the constraint rows are
    lower ≤ R [x̄_1; …; x̄_N] + R0 x̄_k ≤ upper, for the tightened position
    ``ranges`` [q̄_min, q̄_max] and speed limits q̄̇_max (a joint without a
    range has ±inf position rows, which OSQP drops).

    R is None for the state box alone (eq 11). Each step j = 1..N adds
    (docs/method.md §14.5), where chosen:

    * ``braking_rows``: q̄_min ≤ q̄_j + c q̄̇_j ≤ q̄_max, c = q̄̇_max / ū per
      joint. From any state of the set, braking with u = −ū sign(q̄̇)
      keeps it, so the QP that was feasible once stays feasible
      whatever the reference does.
    * ``velocity_approach_rate`` κ > 0: |q̄̇_j − ρ q̄̇_{j−1}| ≤ (1 − ρ)
      q̄̇_max, ρ = e^{−κΔt}: the nominal nears its speed limit
      exponentially instead of at full ū, so the arm's acceleration
      changes smoothly there (and the constraint layer's velocity
      barrier, at least as fast, never binds on a nominal motion).
    """
    n, steps = len(speed_limit), num_steps
    velocity = np.asarray(speed_limit, dtype=float)
    lower_box = np.concatenate([ranges.lower, -velocity])
    upper_box = np.concatenate([ranges.upper, velocity])
    approach = params.velocity_approach_rate
    if not params.braking_rows and approach <= 0.0:
        return (
            None,
            None,
            (np.tile(lower_box, steps), np.tile(upper_box, steps)),
        )
    states = 2 * n
    if approach > 0.0:
        # The approach rows imply |q̄̇_j| ≤ q̄̇_max (by induction from
        # |q̄̇_k| ≤ q̄̇_max); with the velocity box too, both are active
        # at the speed limit: a degenerate active set on which OSQP
        # ran out of iterations (0.003 rad/s² from the optimum).
        blocks = [np.hstack([np.eye(n), np.zeros((n, n))])]
        lowers, uppers = [ranges.lower], [ranges.upper]
    else:
        blocks = [np.eye(states)]
        lowers, uppers = [lower_box], [upper_box]
    if params.braking_rows:
        blocks.append(np.hstack([np.eye(n), np.diag(braking_coefficient)]))
        lowers.append(ranges.lower)
        uppers.append(ranges.upper)
    if approach > 0.0:
        blocks.append(np.hstack([np.zeros((n, n)), np.eye(n)]))
        lowers.append(-velocity)
        uppers.append(velocity)
    step_rows = np.vstack(blocks)
    rows_per_step = step_rows.shape[0]
    row_map = np.kron(np.eye(steps), step_rows)
    start_map = np.zeros((rows_per_step * steps, states))
    lower = np.tile(np.concatenate(lowers), steps)
    upper = np.tile(np.concatenate(uppers), steps)
    if approach > 0.0:
        decay = float(np.exp(-approach * params.period_s))
        previous = np.hstack([np.zeros((n, n)), -decay * np.eye(n)])
        first = rows_per_step - n  # the approach rows of each step
        for j in range(steps):
            rows = slice(j * rows_per_step + first, (j + 1) * rows_per_step)
            if j == 0:
                start_map[rows] = previous
            else:
                row_map[rows, (j - 1) * states : j * states] = previous
            upper[rows] = (1.0 - decay) * velocity
            lower[rows] = -upper[rows]
    return row_map, start_map, (lower, upper)


def horizon_braking_reach(
    speed_limit: np.ndarray,
    braking_coefficient: np.ndarray,
    params: SlidingModeMpcParams,
    num_steps: int,
) -> np.ndarray:
    """How far [rad] q̄ + c q̄̇ can move over the horizon, per joint:
    N (q̄̇_max Δt + ū (Δt²/2 + c Δt)), c = q̄̇_max / ū."""
    dt = params.period_s
    per_step = speed_limit * dt + params.max_nominal_input * (
        dt * dt / 2.0 + braking_coefficient * dt
    )
    return num_steps * per_step


def constant_input_bounds(
    row_forced: np.ndarray,
    row_free: np.ndarray,
    stacked_range: tuple[np.ndarray, np.ndarray],
    nominal_state: np.ndarray,
    num_steps: int,
    max_input: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The box U_k of eqs (12)–(14): constant inputs that keep x̄_j, j =
    1..N, inside the constraint rows, intersected with |u| ≤ ū."""
    n = row_forced.shape[1] // num_steps
    hold = row_forced @ np.kron(np.ones((num_steps, 1)), np.eye(n))
    free = row_free @ nominal_state
    row_lower, row_upper = stacked_range
    lower = np.full(n, -max_input)
    upper = np.full(n, max_input)
    for row in range(hold.shape[0]):
        joint = int(np.argmax(np.abs(hold[row])))
        coefficient = hold[row, joint]
        if abs(coefficient) < 1e-12:
            continue
        bounds = (
            np.array([row_lower[row] - free[row], row_upper[row] - free[row]])
            / coefficient
        )
        lower[joint] = max(lower[joint], bounds.min())
        upper[joint] = min(upper[joint], bounds.max())
    return lower, upper


def osqp_options(osqp: OsqpOptions) -> SolverOptions:
    """OSQP's options for every solve (quiet)."""
    options = SolverOptions()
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


def input_rate_steps(
    params: SlidingModeMpcParams,
    nominal_state: np.ndarray,
    tightened: tuple[np.ndarray, np.ndarray],
    braking_coefficient: np.ndarray,
    braking_reach: np.ndarray,
) -> np.ndarray:
    """The bound on each joint's |τ̄_j − τ̄_{j−1}| [rad/s²] at
    ``nominal_state`` (docs/method.md §14.5), size n: J Δt while some
    joint's nominal speed is within w of its tightened limit, 2ū (never
    binding, |τ̄| ≤ ū) below q̄̇_max − 2w, linear in between; J Δt
    everywhere when w = 0. A joint whose braking row can be reached
    within the horizon is exempt (2ū): the rows' recursive feasibility
    needs an instant −ū there (``braking_reach``)."""
    return _rate_steps(
        *_rate_arguments(
            params, nominal_state, tightened, braking_coefficient,
            braking_reach,
        )
    )  # fmt: skip


def input_rate_row_bounds(
    params: SlidingModeMpcParams,
    nominal_state: np.ndarray,
    tightened: tuple[np.ndarray, np.ndarray],
    braking_coefficient: np.ndarray,
    braking_reach: np.ndarray,
    previous_input: np.ndarray,
    num_steps: int,
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the input-rate rows τ̄_j − τ̄_{j−1}, j = 0..N−1,
    size nN: ± ``input_rate_steps``, about ``previous_input`` (τ̄_{−1})
    for j = 0 and about 0 after. Compiled: it runs every update."""
    arguments = _rate_arguments(
        params, nominal_state, tightened, braking_coefficient, braking_reach
    )
    previous = np.ascontiguousarray(previous_input, dtype=float)
    if previous.shape != arguments[4].shape:
        raise ValueError(
            f"previous input of shape {previous.shape}, expected "
            f"{arguments[4].shape}"
        )
    return _rate_row_bounds(_rate_steps(*arguments), previous, int(num_steps))


def _rate_arguments(
    params: SlidingModeMpcParams,
    nominal_state: np.ndarray,
    tightened: tuple[np.ndarray, np.ndarray],
    braking_coefficient: np.ndarray,
    braking_reach: np.ndarray,
) -> tuple:
    """The kernels' arguments: the state, the tightened position ranges
    (from ``tightened``, the state box (lower, upper) of x̄), J Δt, 2ū,
    the share of the way to the speed limit
    (``near_limit_share``; 1 when w = 0) and whether joints at their
    braking row are exempt. The share is computed here, not inside the
    kernels: in the JIT form (``systems/kernels.py``), numba's cache of
    this module would not see a change of the law's module."""
    # The kernels take C-contiguous float arrays (a log's column is not).
    state = np.ascontiguousarray(nominal_state, dtype=float)
    braking_coefficient = np.ascontiguousarray(braking_coefficient, float)
    braking_reach = np.ascontiguousarray(braking_reach, dtype=float)
    n = len(braking_reach)
    lower, upper = (np.ascontiguousarray(side, float) for side in tightened)
    if state.shape != (2 * n,) or len(upper) != 2 * n:
        raise ValueError(
            f"nominal state of shape {state.shape}, expected ({2 * n},)"
        )
    band = params.input_rate_limit_band_rad_s
    share = 1.0
    if band > 0.0:
        share = near_limit_share(state[n:], upper[n:], band)
    return (
        state,
        lower[:n],
        upper[:n],
        braking_coefficient,
        braking_reach,
        params.input_rate_limit * params.period_s,
        2.0 * params.max_nominal_input,
        share,
        bool(params.braking_rows and params.rate_rows_exempt_braking),
    )


@kernel("f8[::1](f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8, f8, f8, b1)")
def _rate_steps(
    state: np.ndarray,
    position_lower: np.ndarray,
    position_upper: np.ndarray,
    braking_coefficient: np.ndarray,
    braking_reach: np.ndarray,
    bound: float,
    free: float,
    share: float,
    exempt_braking: bool,
) -> np.ndarray:
    """``input_rate_steps`` on ``_rate_arguments``."""
    n = braking_reach.shape[0]
    steps = np.empty(n)
    for j in range(n):
        steps[j] = bound + (1.0 - share) * max(free - bound, 0.0)
        if exempt_braking:
            braked = state[j] + braking_coefficient[j] * state[n + j]
            margin = min(position_upper[j] - braked, braked - position_lower[j])
            reach = braking_reach[j]
            exempt = min(max((2.0 * reach - margin) / reach, 0.0), 1.0)
            steps[j] += exempt * max(free - steps[j], 0.0)
    return steps


@kernel("UniTuple(f8[::1], 2)(f8[::1], f8[::1], i8)")
def _rate_row_bounds(
    steps: np.ndarray, previous_input: np.ndarray, num_steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """``input_rate_row_bounds`` from the steps ``_rate_steps`` gives."""
    n = steps.shape[0]
    lower = np.empty(n * num_steps)
    upper = np.empty(n * num_steps)
    for k in range(num_steps):
        for j in range(n):
            start = previous_input[j] if k == 0 else 0.0
            lower[k * n + j] = start - steps[j]
            upper[k * n + j] = start + steps[j]
    return lower, upper
