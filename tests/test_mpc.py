"""The sliding-mode MPC's QP against an independent formulation."""

import copy
import sys

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.solvers import ClarabelSolver, MathematicalProgram
from pydrake.systems.analysis import Simulator
from scipy.signal import cont2discrete

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.simulation import timing_logs
from drake_smpc.config.loading import (
    PARAMS_DIRECTORY,
    controller_params_for,
    load_controller_params,
    load_scenario,
)
from drake_smpc.config.scenario import Sinusoid
from drake_smpc.errors import ConfigError
from drake_smpc.systems.hofa_model import hofa_state_space
from drake_smpc.systems.mpc.formulations import SlidingModeQp
from drake_smpc.systems.mpc.preview import (
    PreviewTable,
    ReferencePreview,
    preview_reference,
)
from drake_smpc.systems.mpc.system import STATISTICS_FIELDS, NominalMpc
from drake_smpc.systems.reference import (
    QuinticWaypointTrajectory,
    SinusoidTrajectory,
    make_reference,
    sample_reference_derivatives,
)

POSITION_LIMIT = np.array([1.5, 2.0, 2.0])
VELOCITY_LIMIT = np.array([1.5, 1.5, 1.5])
SLIDING_GAIN = np.array([8.0, 6.0, 10.0])


V1_PARAMS = PARAMS_DIRECTORY / "reconstruction-v1.yaml"


def _qp(a0=None, a1=None, **overrides):
    a0 = np.zeros(3) if a0 is None else a0
    a1 = np.zeros(3) if a1 is None else a1
    # The random cases below were made for ū = 30 rad/s² (reconstruction
    # v1's bound): near the limits they move "slowly enough to stop in
    # time" at that deceleration. The default ū = 10 leaves most of them
    # barely feasible and every input at its bound.
    params = copy.deepcopy(load_controller_params(V1_PARAMS).mpc)
    for key, value in overrides.items():
        setattr(params, key, value)
    a_bar, b_bar = hofa_state_space(a0, a1)
    return SlidingModeQp(
        a_bar, b_bar, params, SLIDING_GAIN, POSITION_LIMIT, VELOCITY_LIMIT
    )


def _independent_solution(qp, a0, a1, state, virtual, reference):
    """Same problem, written with states as variables (multiple shooting),
    discretised by scipy and solved by Clarabel."""
    params = qp.params
    n, steps, dt = 3, qp.num_steps, params.period_s
    a_bar = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-np.diag(a0), -np.diag(a1)]]
    )
    b_bar = np.vstack([np.zeros((n, n)), np.eye(n)])
    phi, gamma, *_ = cont2discrete(
        (a_bar, b_bar, np.eye(2 * n), np.zeros((2 * n, n))),
        dt,
        method="zoh",
    )
    sliding = np.hstack([np.diag(SLIDING_GAIN), np.eye(n)])
    stage = params.stage_weight * dt * np.eye(n)
    decay = np.exp(-2.0 * params.reaching_gain * dt)
    terminal = (
        (1 + params.terminal_weight_margin)
        * dt
        * params.stage_weight
        / (1 - decay)
        * np.eye(n)
    )
    tightened = np.concatenate(
        [
            POSITION_LIMIT - params.position_margin_rad,
            VELOCITY_LIMIT - params.velocity_margin_rad_s,
        ]
    )
    prog = MathematicalProgram()
    inputs = prog.NewContinuousVariables(n, steps, "u")
    states = prog.NewContinuousVariables(2 * n, steps + 1, "x")
    surfaces = prog.NewContinuousVariables(n, steps, "s")
    prog.AddLinearEqualityConstraint(np.eye(2 * n), state, states[:, 0])
    virtual_j = virtual.copy()
    for j in range(steps):
        prog.AddLinearEqualityConstraint(
            np.hstack([phi, gamma, -np.eye(2 * n)]),
            np.zeros(2 * n),
            np.concatenate([states[:, j], inputs[:, j], states[:, j + 1]]),
        )
        virtual_j = phi @ virtual_j
        # s_j = C_s (x_j − x_d,j − ϑ_j)
        prog.AddLinearEqualityConstraint(
            np.hstack([sliding, -np.eye(n)]),
            sliding @ (reference.states[:, j] + virtual_j),
            np.concatenate([states[:, j + 1], surfaces[:, j]]),
        )
        weight = terminal if j == steps - 1 else stage
        prog.AddQuadraticCost(weight, np.zeros(n), surfaces[:, j])
        rho = params.input_regularization * dt
        prog.AddQuadraticCost(
            rho * np.eye(n),
            -rho * reference.feedforward[:, j],
            inputs[:, j],
        )
        prog.AddBoundingBoxConstraint(-tightened, tightened, states[:, j + 1])
        prog.AddBoundingBoxConstraint(
            -params.max_nominal_input, params.max_nominal_input, inputs[:, j]
        )
    result = ClarabelSolver().Solve(prog)
    assert result.is_success()
    return result.GetSolution(inputs).T.reshape(-1)


def _assert_same_minimizer(qp, state, virtual, reference, solution, expected):
    """Same applied input and objective; the whole sequence to OSQP's
    tolerance (the last moves barely change the cost)."""
    linear, _, _ = qp.problem_data(state, virtual, reference)

    def objective(inputs):
        return 0.5 * inputs @ qp.hessian @ inputs + linear @ inputs

    n = qp.num_joints
    np.testing.assert_allclose(solution.inputs[:n], expected[:n], atol=2e-4)
    np.testing.assert_allclose(solution.inputs, expected, atol=1e-3)
    assert objective(solution.inputs) == pytest.approx(
        objective(expected), rel=1e-6, abs=1e-9
    )


def _random_case(generator, qp, near_limits):
    n, steps, dt = 3, qp.num_steps, qp.period_s
    if near_limits:
        # Just inside the tightened position limit and moving towards it
        # (slowly enough to stop in time): the limits bind.
        sign = generator.choice([-1.0, 1.0], n)
        tightened = POSITION_LIMIT - qp.params.position_margin_rad
        q = sign * (tightened - generator.uniform(0.03, 0.08, n))
        v = sign * generator.uniform(0.3, 1.0, n)
    else:
        q = generator.uniform(-1.0, 1.0, n)
        v = generator.uniform(-1.0, 1.0, n)
    times = dt * np.arange(steps + 1)
    frequency = generator.uniform(0.1, 0.5)
    amplitude = generator.uniform(0.1, 0.6, n)
    offset = generator.uniform(-0.6, 0.6, n)
    omega = 2 * np.pi * frequency
    qd = offset[:, None] + amplitude[:, None] * np.sin(omega * times)
    vd = amplitude[:, None] * omega * np.cos(omega * times)
    ad = -amplitude[:, None] * omega**2 * np.sin(omega * times)
    reference = ReferencePreview(
        states=np.vstack([qd, vd])[:, 1:],
        feedforward=ad[:, :-1],
        current_state=np.concatenate([qd[:, 0], vd[:, 0]]),
    )
    return np.concatenate([q, v]), reference


QP_SOLVERS = ["osqp", "osqp-workspace"]


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
@pytest.mark.parametrize("near_limits", [False, True])
def test_qp_solution_matches_an_independent_solve(near_limits, qp_solver):
    qp = _qp(qp_solver=qp_solver)
    generator = np.random.default_rng(11 + near_limits)
    active_cases = 0
    for _ in range(15):
        state, reference = _random_case(generator, qp, near_limits)
        virtual = np.zeros(6)
        qp.update(state, virtual, reference)
        solution = qp.solve()
        assert solution.success
        expected = _independent_solution(
            qp, np.zeros(3), np.zeros(3), state, virtual, reference
        )
        _assert_same_minimizer(
            qp, state, virtual, reference, solution, expected
        )
        predicted = qp.predicted_states(state, solution.inputs)
        limit = qp.tightened_state_range[1][:, None]
        assert np.all(np.abs(predicted) <= limit + 1e-6)
        at_limit = np.isclose(np.abs(predicted), limit, atol=1e-4).any()
        at_input_bound = np.isclose(
            np.abs(solution.inputs), qp.params.max_nominal_input, atol=1e-4
        ).any()
        active_cases += bool(at_limit or at_input_bound)
    if near_limits:
        assert active_cases >= 10, "the near-limit cases must bind"


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_hurwitz_nominal_model_and_virtual_state_match_independent_solve(
    qp_solver,
):
    a0, a1 = np.array([2.0, 4.0, 1.0]), np.array([3.0, 4.0, 0.5])
    qp = _qp(a0, a1, qp_solver=qp_solver)
    generator = np.random.default_rng(5)
    for _ in range(8):
        state, reference = _random_case(generator, qp, near_limits=False)
        virtual = generator.uniform(-0.05, 0.05, 6)
        qp.update(state, virtual, reference)
        solution = qp.solve()
        assert solution.success
        expected = _independent_solution(qp, a0, a1, state, virtual, reference)
        _assert_same_minimizer(
            qp, state, virtual, reference, solution, expected
        )


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_in_place_updates_equal_a_freshly_built_program(qp_solver):
    """With the workspace too: a solve depends on this step's data and
    warm start only, not on what the workspace solved before."""
    updated = _qp(qp_solver=qp_solver)
    fresh = _qp(qp_solver=qp_solver)
    generator = np.random.default_rng(3)
    for case in range(12):
        state, reference = _random_case(generator, updated, case % 2 == 0)
        updated.update(state, np.zeros(6), reference)
        in_place = updated.solve()
        rebuilt = fresh.solve_fresh(state, np.zeros(6), reference)
        np.testing.assert_allclose(in_place.inputs, rebuilt.inputs, atol=1e-9)


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_soft_constraints_agree_with_hard_ones_when_feasible(qp_solver):
    hard = _qp(qp_solver=qp_solver)
    soft = _qp(soft_constraints=True, qp_solver=qp_solver)
    generator = np.random.default_rng(8)
    for _ in range(6):
        state, reference = _random_case(generator, hard, near_limits=True)
        hard.update(state, np.zeros(6), reference)
        soft.update(state, np.zeros(6), reference)
        hard_solution = hard.solve()
        assert hard_solution.success
        np.testing.assert_allclose(
            soft.solve().inputs, hard_solution.inputs, atol=1e-3
        )


def test_terminal_controller_respects_the_constant_input_box():
    qp = _qp()
    generator = np.random.default_rng(4)
    for _ in range(20):
        state, reference = _random_case(generator, qp, near_limits=True)
        applied, correction = qp.terminal_control(state, np.zeros(6), reference)
        lower, upper = qp.constant_input_bounds(state)
        assert np.all(np.isfinite(applied))
        feasible = lower <= upper
        assert np.all(applied[feasible] >= lower[feasible] - 1e-12)
        assert np.all(applied[feasible] <= upper[feasible] + 1e-12)
        # Holding the projected input keeps the prediction in the box.
        held = qp.predicted_states(state, np.tile(applied, qp.num_steps))
        if feasible.all():
            assert np.all(
                np.abs(held) <= qp.tightened_state_range[1][:, None] + 1e-9
            )
        np.testing.assert_allclose(
            applied - correction,
            _unsaturated_terminal_law(qp, state, reference),
        )


def _unsaturated_terminal_law(qp, state, reference):
    """τ̄_u = τ_r + A0 ě1 − (c − A1) ě2 − k_s s with A = 0 (eq 19)."""
    deviation = state - reference.current_state
    surface = SLIDING_GAIN * deviation[:3] + deviation[3:]
    return (
        reference.feedforward[:, 0]
        - SLIDING_GAIN * deviation[3:]
        - qp.params.reaching_gain * surface
    )


def _lone_mpc(qp):
    reference = make_reference(Sinusoid())
    mpc = NominalMpc(qp, np.zeros(3), np.zeros(3))
    context = mpc.CreateDefaultContext()
    mpc.GetInputPort("reference_trajectory").FixValue(
        context, AbstractValue.Make(reference)
    )
    state = np.concatenate([reference.value(0.0)[:, 0] + 0.1, np.zeros(3)])
    mpc.GetInputPort("nominal_state").FixValue(context, state)
    return mpc, context, state, reference


def _default_qp(osqp_max_iter: int | None = None, **mpc_fields):
    """The default MPC's QP (double-integrator HOFA) with ``mpc_fields``
    (and OSQP's ``max_iter``) changed."""
    params = copy.deepcopy(load_controller_params().mpc)
    for name, value in mpc_fields.items():
        setattr(params, name, value)
    if osqp_max_iter is not None:
        params.osqp.max_iter = osqp_max_iter
    a_bar, b_bar = hofa_state_space(np.zeros(3), np.zeros(3))
    return SlidingModeQp(
        a_bar, b_bar, params, SLIDING_GAIN, POSITION_LIMIT, VELOCITY_LIMIT
    )


def _first_update(qp: SlidingModeQp):
    """Runs a lone MPC's update at t = 0; (mpc, context, state, statistics
    by field name)."""
    mpc, context, state, _ = _lone_mpc(qp)
    Simulator(mpc, context).AdvanceTo(0.005)
    statistics = dict(
        zip(
            STATISTICS_FIELDS,
            mpc.GetOutputPort("solver_statistics").Eval(context),
            strict=True,
        )
    )
    return mpc, context, state, statistics


def _one_iteration_osqp(
    backup_solver: str, qp_solver: str = "osqp"
) -> SlidingModeQp:
    # OSQP cannot converge in one iteration.
    return _default_qp(
        osqp_max_iter=1, backup_solver=backup_solver, qp_solver=qp_solver
    )


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_forced_solver_failure_applies_the_finite_fallback(qp_solver):
    qp = _one_iteration_osqp("none", qp_solver)
    mpc, context, state, statistics = _first_update(qp)
    applied = mpc.GetOutputPort("nominal_input").Eval(context)
    assert statistics["success"] == 0.0
    assert statistics["failures_total"] == 1.0
    assert np.all(np.isfinite(applied))
    expected, _ = qp.terminal_control(
        state, np.zeros(6), mpc.preview(context, 0.0)
    )
    np.testing.assert_allclose(applied, expected)


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_a_program_osqp_does_not_solve_goes_to_the_backup_solver(qp_solver):
    """mpc.backup_solver: OSQP stopped after one iteration fails; Clarabel
    then solves the same program, and the MPC applies its u_0, which is the
    converged OSQP solution's (no fallback, one backup solve counted)."""
    assert load_controller_params().mpc.backup_solver == "clarabel"
    mpc, context, state, statistics = _first_update(
        _one_iteration_osqp("clarabel", qp_solver)
    )
    assert statistics["success"] == 1.0
    assert statistics["failures_total"] == 0.0
    assert statistics["backup_solves_total"] == 1.0
    converged = _default_qp()
    converged.update(state, np.zeros(6), mpc.preview(context, 0.0))
    expected = converged.solve()
    assert expected.success and not expected.backup
    np.testing.assert_allclose(
        mpc.GetOutputPort("nominal_input").Eval(context),
        expected.inputs[:3],
        atol=1e-5,
    )


def test_mpc_output_is_a_zero_order_hold_of_the_solution():
    qp = _qp()
    mpc, context, state, _ = _lone_mpc(qp)
    assert not mpc.HasDirectFeedthrough(0, 0)
    simulator = Simulator(mpc, context)
    simulator.AdvanceTo(0.005)
    qp.update(state, np.zeros(6), mpc.preview(context, 0.0))
    expected = qp.solve().inputs[:3]
    np.testing.assert_allclose(
        mpc.GetOutputPort("nominal_input").Eval(context), expected, atol=1e-9
    )


@pytest.mark.parametrize(
    "trajectory",
    [
        SinusoidTrajectory(
            np.array([0.2, -0.1, 0.3]),
            np.array([0.3, 0.2, 0.1]),
            0.5,
            np.array([0.0, 1.0, 2.0]),
        ),
        QuinticWaypointTrajectory(
            np.array([[0.0, 0.0, 0.0], [1.0, -1.0, 0.5], [0.2, 0.3, 0.4]]),
            1.5,
        ),
    ],
    ids=["sinusoid", "quintic"],
)
def test_vectorised_reference_samples_equal_drakes_pointwise_values(
    trajectory,
):
    """The MPC previews q_d, q̇_d, q̈_d in one vectorised call; each value
    equals the Trajectory's own EvalDerivative (segment ends, holds)."""
    times = np.concatenate([np.linspace(0.0, 5.0, 41), [1.5, 3.0, 3.0001]])
    sampled = sample_reference_derivatives(trajectory, times, (0, 1, 2))
    for order in (0, 1, 2):
        pointwise = np.column_stack(
            [trajectory.EvalDerivative(t, order)[:, 0] for t in times]
        )
        np.testing.assert_allclose(
            sampled[order], pointwise, rtol=1e-12, atol=1e-12
        )


@pytest.mark.parametrize("scenario", ["nominal", "reference-change"])
def test_preview_table_equals_direct_sampling(scenario):
    """The MPC samples the reference a chunk of updates at a time; every
    preview (chunk starts and ends, a restart, a time off the grid) equals
    the direct sample to rounding."""
    loaded = load_scenario(scenario)
    closed_loop = build_closed_loop(loaded, controller_params_for(loaded))
    mpc, qp = closed_loop.mpc, closed_loop.mpc.qp
    context = mpc.GetMyContextFromRoot(
        closed_loop.diagram.CreateDefaultContext()
    )
    chunk = PreviewTable.CHUNK_STEPS
    steps = [0, 1, chunk - 1, chunk, chunk + 1, 3 * chunk + 7, 2, 999]
    times = [k * qp.period_s for k in steps] + [0.123456]
    for time in times:
        table = mpc.preview(context, time)
        direct = preview_reference(
            closed_loop.reference, time, qp.period_s, qp.num_steps,
            mpc._a0, mpc._a1,
        )  # fmt: skip
        for field in ("states", "feedforward", "current_state"):
            np.testing.assert_allclose(
                getattr(table, field), getattr(direct, field),
                rtol=1e-13, atol=1e-13,
            )  # fmt: skip
        np.testing.assert_allclose(
            table.stacked_data(), direct.stacked_data(), rtol=1e-13,
            atol=1e-13,
        )  # fmt: skip


@pytest.mark.parametrize("controller", ["sm-atmpc", "cmpc", "cmpc-3"])
def test_linear_map_equals_the_term_by_term_linear_cost(controller):
    """In place, f = M [x̄; ϑ; x_d; τ_r] + f0; it equals the subclass's
    own formula (what a rebuilding MPC evaluates)."""
    loaded = load_scenario("nominal")
    closed_loop = build_closed_loop(
        loaded, controller_params_for(loaded), controller=controller
    )
    qp = closed_loop.mpc.qp
    generator = np.random.default_rng(3)
    n, steps = qp.num_joints, qp.num_steps
    for _ in range(10):
        state = generator.normal(size=2 * n)
        virtual = generator.normal(0.0, 0.05, 2 * n)
        reference = ReferencePreview(
            states=generator.normal(size=(2 * n, steps)),
            feedforward=generator.normal(size=(n, steps)),
            current_state=generator.normal(size=2 * n),
        )
        in_place = qp.problem_data(state, virtual, reference)
        direct = qp._linear_term(
            qp.prediction_free @ state, virtual, reference
        )
        np.testing.assert_allclose(
            in_place[0], direct, rtol=1e-12, atol=1e-12 * np.abs(direct).max()
        )


def test_input_rate_rows_bound_the_nominal_jerk():
    """mpc.input_rate_limit J: |τ̄_j − τ̄_{j−1}| ≤ J Δt along the horizon,
    starting from the input applied last period; with J = 0 the same cases
    step by more (so the rows bind)."""
    jerk = 200.0
    limited = _qp(input_rate_limit=jerk, input_rate_limit_band_rad_s=0.0)
    free = _qp()
    step = jerk * limited.period_s
    generator = np.random.default_rng(3)
    bound = 0
    for _ in range(10):
        state, reference = _random_case(generator, limited, False)
        previous = generator.uniform(-5.0, 5.0, 3)
        limited.update(state, np.zeros(6), reference, previous)
        solution = limited.solve()
        assert solution.success
        inputs = np.concatenate([previous, solution.inputs]).reshape(-1, 3)
        # OSQP meets its rows to ~1e-6 of inputs ~10 rad/s² (eps 1e-7 rel.).
        assert np.all(np.abs(np.diff(inputs, axis=0)) <= step + 1e-5)
        free.update(state, np.zeros(6), reference, previous)
        unlimited = np.concatenate([previous, free.solve().inputs])
        bound += np.abs(np.diff(unlimited.reshape(-1, 3), axis=0)).max() > step
    assert bound >= 5, "the rate rows must bind on these cases"


def test_input_rate_rows_bind_only_near_the_speed_limits():
    """With the band w (the default design): J Δt once a nominal speed is
    within w of its tightened limit q̄̇_max, 2ū (never binding) below
    q̄̇_max − 2w, linear in between; the QP's inputs then step freely far
    from the limits."""
    qp = _qp(input_rate_limit=200.0, input_rate_limit_band_rad_s=0.2)
    limit = qp.tightened_state_range[1][3:]
    free, bound = 2.0 * qp.params.max_nominal_input, 200.0 * qp.period_s

    def step(*speeds):
        steps = qp.rate_steps(np.concatenate([np.zeros(3), speeds]))
        assert np.all(steps == steps[0])  # one bound for all joints
        return steps[0]

    assert step(0.0, 0.0, 0.0) == free
    assert step(0.0, limit[1] - 0.4, 0.0) == pytest.approx(free)
    assert step(0.0, 0.0, -(limit[2] - 0.3)) == pytest.approx(
        (free + bound) / 2
    )
    assert step(limit[0] - 0.2, 0.0, 0.0) == pytest.approx(bound)
    assert step(0.0, -limit[1], 0.0) == pytest.approx(bound)
    generator = np.random.default_rng(3)
    state, reference = _random_case(generator, qp, False)
    state[3:] = 0.0
    previous = np.full(3, -qp.params.max_nominal_input)
    qp.update(state, np.zeros(6), reference, previous)
    solution = qp.solve()
    assert solution.success
    # At rest the first input may go anywhere in [−ū, ū].
    assert np.abs(solution.inputs[:3] - previous).max() > 10 * bound


def _resting_reference() -> ReferencePreview:
    """q_d = 0 over the 5-step horizon (3 joints)."""
    return ReferencePreview(
        states=np.zeros((6, 5)),
        feedforward=np.zeros((3, 5)),
        current_state=np.zeros(6),
    )


@pytest.mark.parametrize(
    "nominal_state, previous_input",
    [
        # Seed 11's constraint-study draws 92 and 95 (rounded): the
        # shoulder nears its braking row |q̄ + c q̄̇| ≤ q̄_max while some
        # nominal speed is near its limit, so the jerk rows are on.
        ([1.254, -0.03, 1.0, 1.331, 1.35, -1.332], [-1.25, 0.0, -0.19]),
        ([1.286, -0.172, -0.902, 1.132, 1.139, 1.139], [2.23, 2.23, 2.23]),
    ],
)
def test_rate_rows_leave_a_joint_at_its_braking_row_free(
    nominal_state, previous_input
):
    """The braking rows keep the QP feasible only if −ū is available at
    once on the braking boundary (docs/method.md §14.5). With the jerk rows
    on every joint these states have no feasible program (the constraint
    study's MPC fallbacks); with the joint whose braking row is within a
    horizon's reach exempt (2ū) they do, whatever the reference."""
    state = np.asarray(nominal_state)
    reference = _resting_reference()
    outcomes = {}
    for exempt in (True, False):
        qp = _default_qp(rate_rows_exempt_braking=exempt)
        params = qp.params
        steps = qp.rate_steps(state)
        bound = params.input_rate_limit * params.period_s
        assert steps[1:] == pytest.approx([steps[1]] * 2)
        assert steps[1] < 2 * bound  # the other joints keep their jerk rows
        margin = qp.tightened_state_range[1][0] - abs(
            state[0] + qp.tightened_state_range[1][3] / params.max_nominal_input
            * state[3]
        )
        assert margin < qp.braking_reach()[0]
        assert steps[0] == (
            2 * params.max_nominal_input if exempt else steps[1]
        )
        qp.update(state, np.zeros(6), reference, np.asarray(previous_input))
        outcomes[exempt] = ClarabelSolver().Solve(qp.program).is_success()
    assert outcomes == {True: True, False: False}


def test_solve_times_are_a_side_channel_not_state():
    """Wall-clock solve times go to ``NominalMpc.solve_times``, one entry
    per solve; the MPC's state (and so a Context) holds none, so two runs
    end in the same discrete state to the bit."""
    scenario = load_scenario("nominal")
    closed_loop = build_closed_loop(scenario, controller_params_for(scenario))
    mpc = closed_loop.mpc
    states = []
    for _ in range(2):
        mpc.solve_times.clear()
        simulator = Simulator(closed_loop.diagram, closed_loop.create_context())
        simulator.AdvanceTo(0.1)
        context = mpc.GetMyContextFromRoot(simulator.get_context())
        discrete = context.get_discrete_state()
        groups = range(discrete.num_groups())
        states.append(
            np.concatenate([discrete.get_vector(i).value() for i in groups])
        )
        times = mpc.solve_times.arrays()
        assert len(times["time"]) >= 10
        np.testing.assert_allclose(
            times["time"], 0.01 * np.arange(len(times["time"])), atol=1e-12
        )
        assert np.all(times["solve_time_s"] > 0.0)
        assert np.all(times["solve_time_s"] >= times["osqp_solve_time_s"])
    np.testing.assert_array_equal(states[0], states[1])
    statistics = mpc.GetOutputPort("solver_statistics")
    assert statistics.size() == len(STATISTICS_FIELDS) == 4
    kept = timing_logs(closed_loop, until_s=0.05)["mpc_solve_at_s"]
    np.testing.assert_allclose(kept, 0.01 * np.arange(6), atol=1e-12)


def test_update_writes_the_rate_rows_about_the_applied_input():
    """The jerk rows bound τ̄_0 − τ̄_{−1} about the input applied last
    period and τ̄_j − τ̄_{j−1} about 0 after, by the per-joint steps
    (``rate_steps``), whatever the state; a previous input of the wrong
    size is refused rather than read out of bounds."""
    qp = _default_qp()
    reference = _resting_reference()
    generator = np.random.default_rng(5)
    rows = qp._rate_rows.evaluator()
    for _ in range(20):
        limits = np.r_[1.4, 1.9, 1.9, 1.3, 1.3, 1.3]
        state = generator.uniform(-1.0, 1.0, 6) * limits
        previous = generator.uniform(-10.0, 10.0, 3)
        qp.update(state, np.zeros(6), reference, previous)
        steps = np.tile(qp.rate_steps(state), qp.num_steps)
        start = np.concatenate([previous, np.zeros(3 * (qp.num_steps - 1))])
        np.testing.assert_array_equal(rows.lower_bound(), start - steps)
        np.testing.assert_array_equal(rows.upper_bound(), start + steps)
    with pytest.raises(ValueError, match="previous input"):
        qp.update(state, np.zeros(6), reference, np.zeros(2))


def test_the_qp_solver_is_checked_and_the_workspace_needs_osqp(monkeypatch):
    params = load_controller_params()
    params.mpc.qp_solver = "gurobi"
    with pytest.raises(ConfigError, match="mpc.qp_solver .gurobi. is not"):
        params.mpc.validate(3)
    monkeypatch.setitem(sys.modules, "osqp", None)  # not installed
    with pytest.raises(ConfigError, match="needs the osqp package"):
        _default_qp(qp_solver="osqp-workspace")


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_bad_data_and_guesses_are_handled_as_drakes_solver_does(qp_solver):
    """Bounds OSQP refuses (lower above upper) are a failed solve, not the
    last step's answer; a guess of the wrong size is an error; a
    non-finite guess is ignored."""
    qp = _default_qp(qp_solver=qp_solver, backup_solver="none")
    generator = np.random.default_rng(4)
    state, reference = _random_case(generator, qp, near_limits=False)
    qp.update(state, np.zeros(6), reference)
    solved = qp.solve()
    assert solved.success
    ignored = qp.solve(np.full(qp.num_inputs, np.nan))
    assert ignored.success
    np.testing.assert_allclose(ignored.inputs, solved.inputs, atol=1e-4)
    with pytest.raises((ValueError, RuntimeError), match="initial guess"):
        qp.solve(np.zeros(3))
    rows = qp.program.linear_constraints()[0].evaluator()
    upper = rows.upper_bound()
    rows.set_bounds(upper + 1.0, upper)
    assert not qp.solve().success


def test_the_workspace_refuses_a_program_it_cannot_write():
    from drake_smpc.config.mpc import OsqpOptions
    from drake_smpc.systems.mpc.workspace import OsqpWorkspace

    program = MathematicalProgram()
    x = program.NewContinuousVariables(2)
    program.AddQuadraticCost(np.eye(2), np.zeros(2), x)
    program.AddLinearEqualityConstraint(np.ones((1, 2)), [1.0], x)
    with pytest.raises(ValueError, match="linear constraints and linear"):
        OsqpWorkspace(program, OsqpOptions(), np.ones(2))
