"""Parameters of the HOFA nominal model and the sliding-mode MPC
(docs/method.md §10).
"""

from dataclasses import dataclass, field

from drake_smpc.config.requirements import (
    require,
    require_length,
    require_positive,
    require_whole_horizon,
)

BACKUP_SOLVERS = ("clarabel", "none")
# Where ū is sized (max_nominal_input_configurations).
INPUT_CONFIGURATIONS = ("reference_start", "joint_ranges")
QP_SOLVERS = ("osqp", "osqp-workspace")


@dataclass
class OsqpOptions:
    """Options passed to Drake's OsqpSolver (OSQP 1.x names).

    OSQP's own default adapts ρ on a timed interval (not reproducible), so
    Drake fixes the interval at 100 iterations, which these QPs rarely
    reach: ρ stays at its initial value. Adapting every
    ``adaptive_rho_interval`` iterations is just as deterministic, and with
    10 the iteration count hardly grows with the horizon (15–20 for N = 5,
    8, 20 instead of 25, 50, 125). ``check_termination``: test convergence
    every that many iterations. The soft-constraint variant prefers
    Drake's 100 / 25 (docs/experiments/soft_constraints.yaml).
    """

    eps_abs: float = 1e-7
    eps_rel: float = 1e-7
    max_iter: int = 4000
    polishing: bool = False
    adaptive_rho: bool = True
    adaptive_rho_interval: int = 10
    check_termination: int = 5

    def validate(self) -> None:
        require_positive(
            [self.eps_abs, self.eps_rel], "mpc.osqp eps_abs, eps_rel"
        )
        require(self.max_iter >= 1, "mpc.osqp.max_iter must be ≥ 1")
        require(
            self.check_termination >= 1,
            "mpc.osqp.check_termination must be ≥ 1",
        )
        require(
            self.adaptive_rho_interval >= 1,
            "mpc.osqp.adaptive_rho_interval must be ≥ 1 (0, OSQP's timed "
            "interval, would make runs irreproducible)",
        )


@dataclass
class HofaParams:
    """Nominal model q̄̈ + A1 q̄̇ + A0 q̄ = τ̄ (eq 6), A0 = diag(a0), A1 = diag(a1).

    Empty lists mean zeros of the arm's size (a double integrator).
    """

    a0: list[float] = field(default_factory=list)
    a1: list[float] = field(default_factory=list)

    def validate(self, num_joints: int) -> None:
        for name in ("a0", "a1"):
            values = getattr(self, name)
            if values:
                require_length(values, num_joints, f"hofa.{name}")


@dataclass
class SlidingModeMpcParams:
    """Sliding-mode nominal MPC, docs/method.md §3 (see §10 for the values).

    Args:
        period_s: Δt, the MPC solving interval [s].
        horizon_s: T; N = T / Δt must be a whole number.
        sliding_gain: c in s = c ě1 + ě2 (eq RECON §3.2), per joint [1/s];
            empty means ``default_sliding_gain`` for every joint.
        default_sliding_gain: c used when ``sliding_gain`` is empty.
        reaching_gain: k_s of the terminal controller (19) [1/s].
        stage_weight: Q_s = stage_weight · I (eq 16).
        terminal_weight_margin: ε in P = (1+ε) Δt Q_s / (1 − e^{−2 k_s Δt}).
        input_regularization: ρ, weight of ‖U − U_ref‖² (×Δt).
        position_margin_rad / velocity_margin_rad_s: δ_q, δ_v tightening.
        max_nominal_input: ū, bound on |τ̄| [rad/s²].
        max_nominal_input_effort_share: s > 0 makes ū follow from the arm:
            ū = min(max_nominal_input, s · min_j τ_max,j / Σ_k |M̂_jk|), M̂
            at q_d(0), so that M̂ ū of all joints at once takes at most the
            share s of any joint's effort limit (docs/method.md §14.7);
            0: ū = max_nominal_input.
        max_nominal_input_configurations: where that share is counted:
            ``reference_start`` (M̂ at q_d(0), as above) or
            ``joint_ranges``: ū = min(max_nominal_input, s · min over q in
            the driven joints' ranges and j of (τ_max,j − |G_j(q)|) /
            Σ_k |M̂_jk(q)|), so that the braking the MPC plans with is
            there in every configuration, after holding the arm against
            gravity (an arm whose shoulder is weak against its own weight,
            docs/method.md §14.8).
        braking_rows: also keep |q̄_j + (q̇̄_max / ū) q̄̇_j| ≤ q̄_max at every
            predicted step (docs/method.md §14.5): the nominal can then
            always brake within its tightened limits with |τ̄| ≤ ū, so the
            QP stays feasible for any reference (recursive feasibility).
        velocity_approach_rate: κ [1/s] of the rows |q̄̇_j − ρ q̄̇_{j−1}| ≤
            (1 − ρ) q̄̇_max, ρ = e^{−κΔt} (§14.5): the nominal nears its speed
            limit exponentially; 0 turns them off.
        input_rate_limit: J [rad/s³] of the rows |τ̄_j − τ̄_{j−1}| ≤ J Δt
            (τ̄_0 the input applied last period): a bound on the nominal's
            jerk, so its acceleration, which the arm is fed forward, has no
            steps (§14.5); 0 turns them off. Not covered by the recursive
            feasibility argument of the braking rows.
        input_rate_limit_band_rad_s: w [rad/s] of the schedule of those rows
            (§14.5): they bind only while some joint's nominal speed is near
            its tightened limit q̄̇_max, fully from |q̄̇_k| ≥ q̄̇_max − w, not
            at all below q̄̇_max − 2w, the step bound linear in between; 0:
            always on.
        rate_rows_exempt_braking: lift those rows from a joint whose braking
            row can become active within the horizon (§14.5), so the
            instant −ū the braking rows' feasibility argument needs stays
            available there.
        backup_solver: ``"clarabel"``: a program OSQP does not solve (a
            degenerate active set on the braking and approach rows runs it
            out of iterations) is solved again with Drake's Clarabel
            interior-point solver before the terminal controller (19)
            takes over; ``"none"``: straight to (19).
        qp_solver: ``"osqp"``: Drake's ``OsqpSolver``, which sets OSQP up
            again at every solve; ``"osqp-workspace"``: one OSQP workspace
            per MPC, set up once, its data updated in place
            (``systems/mpc/workspace.py``; the ``osqp`` package). Both
            start every solve from the Context's warm start, zero duals and
            the initial ρ; their solutions agree to OSQP's tolerance, not
            bit for bit.
        soft_constraints: add slacks to the state rows (§3.4).
        slack_quadratic_weight / slack_linear_weight: ρ_s, ρ_1.
    """

    period_s: float = 0.01
    horizon_s: float = 0.05
    sliding_gain: list[float] = field(default_factory=list)
    default_sliding_gain: float = 10.0
    reaching_gain: float = 20.0
    stage_weight: float = 1e3
    terminal_weight_margin: float = 0.05
    input_regularization: float = 1e-2
    position_margin_rad: float = 0.05
    velocity_margin_rad_s: float = 0.15
    max_nominal_input: float = 10.0
    braking_rows: bool = True
    velocity_approach_rate: float = 10.0
    input_rate_limit: float = 200.0
    input_rate_limit_band_rad_s: float = 0.2
    rate_rows_exempt_braking: bool = True
    backup_solver: str = "clarabel"
    qp_solver: str = "osqp"
    soft_constraints: bool = False
    slack_quadratic_weight: float = 1e6
    slack_linear_weight: float = 1e4
    osqp: OsqpOptions = field(default_factory=OsqpOptions)
    max_nominal_input_effort_share: float = 0.0
    max_nominal_input_configurations: str = "reference_start"

    def num_steps(self) -> int:
        """N = T / Δt (checked to be whole by ``validate``)."""
        return int(round(self.horizon_s / self.period_s))

    def validate(self, num_joints: int) -> None:
        require_positive(self.period_s, "mpc.period_s")
        require_whole_horizon(self.horizon_s, self.period_s, "mpc.horizon_s")
        if self.sliding_gain:
            require_length(self.sliding_gain, num_joints, "mpc.sliding_gain")
            require_positive(self.sliding_gain, "mpc.sliding_gain")
        for name in (
            "default_sliding_gain",
            "reaching_gain",
            "stage_weight",
            "input_regularization",
            "max_nominal_input",
        ):
            require_positive(getattr(self, name), f"mpc.{name}")
        require(self.position_margin_rad >= 0, "mpc.position_margin_rad ≥ 0")
        require(
            0.0 <= self.max_nominal_input_effort_share <= 1.0,
            "mpc.max_nominal_input_effort_share must be in [0, 1] (0: off)",
        )
        require(
            self.max_nominal_input_configurations in INPUT_CONFIGURATIONS,
            "mpc.max_nominal_input_configurations must be one of: "
            + ", ".join(INPUT_CONFIGURATIONS),
        )
        require(
            self.max_nominal_input_configurations == "reference_start"
            or self.max_nominal_input_effort_share > 0.0,
            "mpc.max_nominal_input_configurations: joint_ranges needs "
            "mpc.max_nominal_input_effort_share > 0 (ū is fixed at 0)",
        )
        require(
            self.velocity_approach_rate >= 0,
            "mpc.velocity_approach_rate must be ≥ 0 (0: off)",
        )
        require(
            self.velocity_margin_rad_s >= 0, "mpc.velocity_margin_rad_s ≥ 0"
        )
        require(
            self.input_rate_limit >= 0,
            "mpc.input_rate_limit must be ≥ 0 (0: off)",
        )
        require(
            self.input_rate_limit_band_rad_s >= 0,
            "mpc.input_rate_limit_band_rad_s must be ≥ 0 (0: always on)",
        )
        require(
            self.qp_solver in QP_SOLVERS,
            f"mpc.qp_solver '{self.qp_solver}' is not one of: "
            f"{', '.join(QP_SOLVERS)}",
        )
        require(
            self.backup_solver in BACKUP_SOLVERS,
            f"mpc.backup_solver '{self.backup_solver}' is not one of: "
            f"{', '.join(BACKUP_SOLVERS)}",
        )
        self.osqp.validate()
