"""Typed configuration: scenarios, controller parameters, simulator options.

Everything is a dataclass loaded with ``pydrake.common.yaml.yaml_load_typed``
(the way ``manipulation/station.py`` loads scenarios). Unknown YAML keys are
rejected by the loader; sizes and signs are checked by ``validate_*``.

The paper's parameter table (docs/method.md §10) lives in
``drake_smpc/params/controllers.yaml``; the named scenarios in
``drake_smpc/scenarios/*.yaml``.
"""

import copy
import dataclasses
import math
import re
import types as types_module
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import SimulatorConfig

from drake_smpc.errors import ConfigError

PACKAGE_DIRECTORY = Path(__file__).resolve().parent
SCENARIO_DIRECTORY = PACKAGE_DIRECTORY / "scenarios"
PARAMS_DIRECTORY = PACKAGE_DIRECTORY / "params"
ARM_MODELS = ("xmate7pro_like_3dof", "xmate7pro_like")
# The open choices of the auxiliary controller (AuxiliaryParams).
FEEDBACK_UNITS = ("acceleration", "torque")
ADAPTATION_ERRORS = ("prediction", "tube")
BACKUP_SOLVERS = ("clarabel", "none")


# ----------------------------------------------------------------- scenario
@dataclass
class Sinusoid:
    """q_d,i(t) = offset_i + amplitude_i sin(2π frequency_hz t + phase_i)
    (units rad, rad, Hz, rad). YAML: ``reference: !Sinusoid {...}``, or an
    untagged mapping (the default reference)."""

    offset: list[float] = field(default_factory=lambda: [0.5, 0.3, -0.2])
    amplitude: list[float] = field(default_factory=lambda: [0.4, 0.5, 0.4])
    frequency_hz: float = 0.2
    phase: list[float] = field(default_factory=lambda: [0.0, 0.785, 1.571])

    def validate(self, num_joints: int) -> None:
        for name in ("offset", "amplitude", "phase"):
            _require_length(
                getattr(self, name), num_joints, f"reference.{name}"
            )
        _require_positive(self.frequency_hz, "reference.frequency_hz")


@dataclass
class QuinticWaypoints:
    """q_d moves from one waypoint (a joint vector, rad) to the next by
    rest-to-rest quintic segments of ``segment_duration_s`` each, and holds
    the last one: a reference that changes (the paper's Fig. 6). YAML:
    ``reference: !QuinticWaypoints {waypoints: [...], ...}``."""

    waypoints: list[list[float]] = field(default_factory=list)
    segment_duration_s: float = 2.0

    def validate(self, num_joints: int) -> None:
        _require(
            len(self.waypoints) >= 1,
            "reference.waypoints needs at least one waypoint",
        )
        for index, waypoint in enumerate(self.waypoints):
            _require_length(
                waypoint, num_joints, f"reference.waypoints[{index}]"
            )
        _require_positive(
            self.segment_duration_s, "reference.segment_duration_s"
        )


# The desired joint trajectory q_d(t): a tagged union, as
# manipulation/station.py's model drivers.
ReferenceConfig = Sinusoid | QuinticWaypoints


@dataclass
class JointConstraints:
    """Symmetric box |q_i| ≤ position_rad_i, |q̇_i| ≤ velocity_rad_s_i (eq 5)."""

    position_rad: list[float] = field(default_factory=lambda: [1.5, 2.0, 2.0])
    velocity_rad_s: list[float] = field(default_factory=lambda: [1.5, 1.5, 1.5])

    def validate(self, num_joints: int) -> None:
        for name in ("position_rad", "velocity_rad_s"):
            values = getattr(self, name)
            _require_length(values, num_joints, f"constraints.{name}")
            _require_positive(values, f"constraints.{name}")


@dataclass
class PlantOptions:
    """The simulated ("true") arm.

    Args:
        model: URDF stem in ``models/`` (``xmate7pro_like_3dof`` drives
            joints 2, 4, 6; ``xmate7pro_like`` all seven), or the path of
            a user's ``.urdf`` (a relative path is taken from the
            scenario file's folder) (links ``base_link`` and, for a payload,
            ``flange``; a ``<transmission>`` per moving joint).
        payload_kg: unmodelled point mass at the flange.
        gravity_compensation: fraction of the arm's own gravity torque that
            the robot's firmware feeds forward (docs/method.md §8); 0 turns it
            off.
        mass_scale: every link mass of the true arm is multiplied by this
            (the firmware's gravity model keeps the nominal masses).
        damping_scale: every joint's damping (the unmodelled friction) is
            multiplied by this.
    """

    model: str = "xmate7pro_like_3dof"
    payload_kg: float = 0.0
    gravity_compensation: float = 0.9
    mass_scale: float = 1.0
    damping_scale: float = 1.0

    def validate(self) -> None:
        _require(
            self.model in ARM_MODELS or self.model.endswith(".urdf"),
            f"plant.model '{self.model}' is not one of: "
            f"{', '.join(ARM_MODELS)}, or a path to a .urdf file",
        )
        _require(self.payload_kg >= 0, "plant.payload_kg must be ≥ 0")
        _require(
            0.0 <= self.gravity_compensation <= 1.0,
            "plant.gravity_compensation must be in [0, 1]",
        )
        _require_positive(self.mass_scale, "plant.mass_scale")
        _require(self.damping_scale >= 0, "plant.damping_scale must be ≥ 0")


@dataclass
class Disturbance:
    """Uniform random joint torque in ±amplitude_nm, redrawn every period_s."""

    amplitude_nm: float = 0.0
    period_s: float = 0.001

    def validate(self) -> None:
        _require(
            self.amplitude_nm >= 0, "disturbance.amplitude_nm must be ≥ 0"
        )
        _require_positive(self.period_s, "disturbance.period_s")


@dataclass
class ObservationNoise:
    """q_meas = q (1 + relative ξ), ξ ~ U(−1, 1) redrawn every period_s."""

    relative: float = 0.0
    period_s: float = 0.001

    def validate(self) -> None:
        _require(
            self.relative >= 0, "observation_noise.relative must be ≥ 0"
        )
        _require_positive(self.period_s, "observation_noise.period_s")


@dataclass
class DivergenceBounds:
    """A run stops as diverged when the arm's state is non-finite, beyond
    the URDF position limits by ``position_margin_rad``, or faster than
    ``velocity_factor`` times its velocity constraint."""

    position_margin_rad: float = 1.0
    velocity_factor: float = 5.0

    def validate(self) -> None:
        _require(
            self.position_margin_rad >= 0,
            "divergence.position_margin_rad must be ≥ 0",
        )
        _require_positive(self.velocity_factor, "divergence.velocity_factor")


def default_simulator_config() -> SimulatorConfig:
    """Error-controlled RK3 at 1e-4 accuracy, steps ≤ 10 ms (the MPC
    period); README, "Performance", measures the alternatives."""
    return SimulatorConfig(
        integration_scheme="runge_kutta3",
        max_step_size=0.01,
        accuracy=1e-4,
        use_error_control=True,
    )


# --------------------------------------------------------------- controller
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
        _require_positive(
            [self.eps_abs, self.eps_rel], "mpc.osqp eps_abs, eps_rel"
        )
        _require(self.max_iter >= 1, "mpc.osqp.max_iter must be ≥ 1")
        _require(
            self.check_termination >= 1,
            "mpc.osqp.check_termination must be ≥ 1",
        )
        _require(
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
                _require_length(values, num_joints, f"hofa.{name}")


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
    soft_constraints: bool = False
    slack_quadratic_weight: float = 1e6
    slack_linear_weight: float = 1e4
    osqp: OsqpOptions = field(default_factory=OsqpOptions)

    def num_steps(self) -> int:
        """N = T / Δt (checked to be whole by ``validate_controller``)."""
        return int(round(self.horizon_s / self.period_s))

    def validate(self, num_joints: int) -> None:
        _require_positive(self.period_s, "mpc.period_s")
        _require_whole_horizon(self.horizon_s, self.period_s, "mpc.horizon_s")
        if self.sliding_gain:
            _require_length(self.sliding_gain, num_joints, "mpc.sliding_gain")
            _require_positive(self.sliding_gain, "mpc.sliding_gain")
        for name in (
            "default_sliding_gain",
            "reaching_gain",
            "stage_weight",
            "input_regularization",
            "max_nominal_input",
        ):
            _require_positive(getattr(self, name), f"mpc.{name}")
        _require(self.position_margin_rad >= 0, "mpc.position_margin_rad ≥ 0")
        _require(
            self.velocity_approach_rate >= 0,
            "mpc.velocity_approach_rate must be ≥ 0 (0: off)",
        )
        _require(
            self.velocity_margin_rad_s >= 0, "mpc.velocity_margin_rad_s ≥ 0"
        )
        _require(
            self.input_rate_limit >= 0,
            "mpc.input_rate_limit must be ≥ 0 (0: off)",
        )
        _require(
            self.input_rate_limit_band_rad_s >= 0,
            "mpc.input_rate_limit_band_rad_s must be ≥ 0 (0: always on)",
        )
        _require(
            self.backup_solver in BACKUP_SOLVERS,
            f"mpc.backup_solver '{self.backup_solver}' is not one of: "
            f"{', '.join(BACKUP_SOLVERS)}",
        )
        self.osqp.validate()


@dataclass
class RbfNetworkParams:
    """One node-adaptive Gaussian RBF network (docs/method.md §5).

    Args:
        capacity: preallocated number of nodes (l_max).
        variance: σ² in φ = exp(−‖ξ − c‖² / (2σ²)).
        growth_threshold: Φ, a node is added when max φ < Φ (§5.2).
        growth_neighbours: m_0, how many strongest nodes give c̄ (44).
        center_memory: o, c_new = (1 − o) ξ + o c̄ (45).
        learning_rate: Γ of the adaptive law (50)/(51).
        sigma_modification: σ of the adaptive law.
        joint_learning_rate_scale: per-joint factors on Γ for the weights of
            each output joint, Γ_j = learning_rate × scale_j (a diagonal
            gain matrix); empty: 1 for every joint (the paper's scalar Γ).
    """

    capacity: int = 40
    variance: float = 25.0
    growth_threshold: float = 0.8
    growth_neighbours: int = 6
    center_memory: float = 0.4
    learning_rate: float = 500.0
    sigma_modification: float = 1e-3
    joint_learning_rate_scale: list[float] = field(default_factory=list)

    def validate(self, name: str, num_joints: int) -> None:
        """``name``: the network's field (f_network, b_network)."""
        _require_positive(self.variance, f"auxiliary.{name}.variance")
        _require(
            0.0 < self.growth_threshold < 1.0,
            f"auxiliary.{name}.growth_threshold must be in (0, 1)",
        )
        _require(
            0.0 < self.center_memory < 1.0,
            f"auxiliary.{name}.center_memory must be in (0, 1)",
        )
        _require(
            self.growth_neighbours >= 1,
            f"auxiliary.{name}.growth_neighbours must be ≥ 1",
        )
        if self.joint_learning_rate_scale:
            label = f"auxiliary.{name}.joint_learning_rate_scale"
            _require_length(self.joint_learning_rate_scale, num_joints, label)
            _require_positive(self.joint_learning_rate_scale, label)
        _require(
            self.learning_rate >= 0 and self.sigma_modification >= 0,
            f"auxiliary.{name} learning_rate and sigma_modification ≥ 0",
        )


@dataclass
class ConstraintLayerParams:
    """The constraint layer of the auxiliary torque (docs/method.md §14.5,
    PROPOSED): it keeps the *measured* state inside the joint limits,
    whatever the deviation from the nominal.

    The tube's commanded acceleration a = q̄̈ − (K2 z + â1 χ1) is kept, per
    joint, inside two control barriers on the measured q, q̇, whose limits
    q_b, v_b are the constraints less ``position_margin_rad`` and
    ``velocity_margin_rad_s``:

    * velocity, first order: a ≤ κ_v (v_b − q̇) and a ≥ −κ_v (v_b + q̇);
    * position, second order: a ≤ κ_p² (q_b − q) − 2κ_p q̇ (and the mirror),
      which brakes the joint critically damped onto its limit.

    The identifier's correction stays outside the clamp:
    τ = F̂ + B̂_net q̄̈ + M̂ (sat(a) − L e_p) is then allocated inside the
    effort range
    that the feed-forward added downstream leaves (the firmware's gravity
    torque, input ``feedforward_torque``), with the joints that saturate
    taking the acceleration their bound allows and the others keeping
    theirs (``auxiliary_law.allocate_torque``).

    Args:
        enabled: the layer is on (needs ``feedback_units: acceleration`` and
            ``inertia_prior: true``, which give the commanded acceleration).
        velocity_rate: κ_v [1/s]; ≥ position_rate, so the two barriers
            agree at the corner (q at its limit, q̇ at its limit), and ≥
            ``mpc.velocity_approach_rate``, so it never binds on a nominal
            motion (docs/method.md §14.5).
        position_rate: κ_p [1/s]; it does not bind on a nominal motion
            (braking rows, ``mpc.braking_rows``) when κ_p ≥ 2ū/q̇_max and
            κ_p² (q_b − q̄_max) ≥ ū, q̄_max the MPC's tightened limit
            (§14.5).
        position_margin_rad, velocity_margin_rad_s: how far inside the
            constraints the barriers hold the arm (room for what the inner
            loop does not realise of a).
        prediction_gain: L_c [1/s], the identifier's gain near the speed
            limits: one L for all joints, rising linearly from
            ``auxiliary.prediction_gain`` to L_c as the largest |q̄̇_j| of
            the *nominal* goes from v_b,j − 2w to v_b,j − w (w =
            ``prediction_gain_band_rad_s``, v_b the layer's speed limit).
            After a step d in the acceleration the networks have not
            learned (the coupling of another joint's braking through
            M ≠ M̂), the arm runs ahead of the commanded motion by
            ≈ d / (λ L), λ = λ_min(M⁻¹M̂); L_c is sized so that this fits
            under the physical limit (§14.5). One gain, not one per joint:
            M⁻¹M̂ diag(L) can be unstable. Equal to
            ``auxiliary.prediction_gain``: no scheduling.
        prediction_gain_band_rad_s: w [rad/s].
    """

    enabled: bool = True
    velocity_rate: float = 30.0
    position_rate: float = 20.0
    position_margin_rad: float = 0.01
    velocity_margin_rad_s: float = 0.05
    prediction_gain: float = 1000.0
    prediction_gain_band_rad_s: float = 0.2

    def validate(self, params: "AuxiliaryParams") -> None:
        if not self.enabled:
            return
        _require_positive(
            [self.velocity_rate, self.position_rate],
            "auxiliary.constraint_layer velocity_rate, position_rate",
        )
        _require(
            self.velocity_rate >= self.position_rate,
            "auxiliary.constraint_layer.velocity_rate must be ≥ "
            "position_rate (the barriers would conflict at the limits)",
        )
        _require(
            self.position_margin_rad >= 0 and self.velocity_margin_rad_s >= 0,
            "auxiliary.constraint_layer margins must be ≥ 0",
        )
        _require(
            self.prediction_gain >= params.prediction_gain,
            "auxiliary.constraint_layer.prediction_gain must be ≥ "
            "auxiliary.prediction_gain (the gain near the limits rises)",
        )
        _require_positive(
            self.prediction_gain_band_rad_s,
            "auxiliary.constraint_layer.prediction_gain_band_rad_s",
        )
        _require(
            params.feedback_units == "acceleration" and params.inertia_prior,
            "auxiliary.constraint_layer needs feedback_units: acceleration "
            "and inertia_prior: true (it bounds the commanded acceleration);"
            " set constraint_layer.enabled: false for these choices",
        )


@dataclass
class AuxiliaryParams:
    """Node-adaptive RBF auxiliary controller, docs/method.md §4–§5.

    Tube γ(t) = tube_amplitude e^{−tube_decay_rate t} + tube_floor (PAPER).
    Gains K1, K2 are diagonals (PAPER values for 3 joints; empty lists take
    the paper's values for 3 joints). ``node_growth_period_s`` is how often
    the growth rule (§5.2) is checked.

    The choices the paper leaves open (README, "Design choices"; the first
    reconstruction's are in ``params/reconstruction-v1.yaml``):

    Args:
        feedback_units: ``"acceleration"``: the backstepping feedback of
            (48) acts through the inertia estimate, τ_fb = −M̂ (K2 z + â1
            χ1), so K2 is in 1/s and every joint's loop has the same
            bandwidth K2/γ whatever its inertia; ``"torque"``: τ_fb =
            −(K2 z + â1 χ1) in N·m (docs/method.md §4.4).
        inertia_prior: B̂(q) = M̂ + Ŵ_Bᵀ(φ_B ⊗ ·): the network learns the
            inertia error instead of the whole inertia from zero.
        inertia_estimate_kg_m2: M̂ = diag(this) [kg·m²]; empty: the nominal
            arm's whole mass matrix at q_d(0) (the controller's model of
            the arm; it never reads the true plant).
        inertia_model_payload_kg: the payload [kg] the controller's model
            of the arm carries at the flange when M̂ comes from that model
            (docs/method.md §14.5): 0 models none; the default 0.5 kg puts
            the eigenvalues of M⁻¹M̂ over the design class (0–2 kg, masses
            ±30 %) around 1 on a log scale (0.37–2.92).
        adaptation_error: ``"prediction"``: the laws (50)–(51) are driven by
            the velocity prediction error e_p = q̇ − v̂ of a series-parallel
            identifier M̂ v̂̇ = τ − F̂ − B̂_net q̄̈ + M̂ L e_p, with e_a = M̂ e_p
            and Γ normalised by 1 + ‖regressor‖² (learning_rate is then the
            identifier's squared bandwidth ω² [1/s²]); ``"tube"``: e_a = a2
            z, the gradient surrogate of docs/method.md §4.5.
        prediction_gain: L of the identifier [1/s] (ζ = L / (2ω)).
        constraint_layer: keeps the measured state inside the limits
            (``ConstraintLayerParams``).
    """

    tube_amplitude: float = 3.0
    tube_decay_rate: float = 0.4
    tube_floor: float = 0.5
    k1: list[float] = field(default_factory=lambda: [1.5, 1.0, 1.0])
    k2: list[float] = field(default_factory=lambda: [25.0, 6.0, 10.0])
    tube_clip: float = 1e-6
    node_growth_period_s: float = 0.01
    feedback_units: str = "acceleration"
    inertia_prior: bool = True
    inertia_estimate_kg_m2: list[float] = field(default_factory=list)
    inertia_model_payload_kg: float = 0.5
    adaptation_error: str = "prediction"
    prediction_gain: float = 200.0
    f_network: RbfNetworkParams = field(
        default_factory=lambda: RbfNetworkParams(
            learning_rate=10000.0, sigma_modification=1e-4
        )
    )
    b_network: RbfNetworkParams = field(
        default_factory=lambda: RbfNetworkParams(
            capacity=10,
            growth_threshold=0.7,
            growth_neighbours=3,
            center_memory=0.2,
            learning_rate=100.0,
            sigma_modification=1e-3,
        )
    )
    constraint_layer: ConstraintLayerParams = field(
        default_factory=ConstraintLayerParams
    )

    def validate(self, num_joints: int) -> None:
        for name in ("k1", "k2"):
            values = getattr(self, name)
            _require_length(values, num_joints, f"auxiliary.{name}")
            _require_positive(values, f"auxiliary.{name}")
        _require_positive(self.tube_floor, "auxiliary.tube_floor")
        _require(
            self.tube_amplitude >= 0, "auxiliary.tube_amplitude must be ≥ 0"
        )
        _require_positive(
            self.node_growth_period_s, "auxiliary.node_growth_period_s"
        )
        _require(
            self.feedback_units in FEEDBACK_UNITS,
            f"auxiliary.feedback_units '{self.feedback_units}' is not one "
            f"of: {', '.join(FEEDBACK_UNITS)}",
        )
        _require(
            self.adaptation_error in ADAPTATION_ERRORS,
            f"auxiliary.adaptation_error '{self.adaptation_error}' is not "
            f"one of: {', '.join(ADAPTATION_ERRORS)}",
        )
        _require_positive(self.prediction_gain, "auxiliary.prediction_gain")
        _require(
            self.inertia_model_payload_kg >= 0,
            "auxiliary.inertia_model_payload_kg must be ≥ 0",
        )
        _require(
            not (self.inertia_estimate_kg_m2 and self.inertia_model_payload_kg),
            "auxiliary.inertia_model_payload_kg applies to the model's M̂; "
            "with auxiliary.inertia_estimate_kg_m2 set it would be ignored "
            "(set auxiliary.inertia_model_payload_kg: 0 with it)",
        )
        if self.inertia_estimate_kg_m2:
            label = "auxiliary.inertia_estimate_kg_m2"
            _require_length(self.inertia_estimate_kg_m2, num_joints, label)
            _require_positive(self.inertia_estimate_kg_m2, label)
        self.f_network.validate("f_network", num_joints)
        self.b_network.validate("b_network", num_joints)
        self.constraint_layer.validate(self)
        _require(
            not (
                self.feedback_units == "torque"
                and self.adaptation_error == "prediction"
            ),
            "auxiliary.feedback_units: torque with auxiliary.adaptation_error:"
            " prediction is not supported (the identifier's correction −M̂ L "
            "e_p of (48') would be applied in N·m without M̂ and no longer "
            "cancel; docs/method.md §14.2): use feedback_units: acceleration,"
            " or adaptation_error: tube as reconstruction v1 does",
        )


@dataclass
class PdParams:
    """Backstepping-style PD baseline, docs/method.md §7.1 (PAPER).

    z1 = q_d − q, α1 = q̇_d + K1 z1, z2 = α1 − q̇,
    K1 = (1 + k1_boost e^{−k1_boost_rate ‖z1‖}) k1_base I,
    τ = Kp z2 + position_error_sign · z1 + Kq q̇ (the paper prints −z1).
    """

    k1_base: float = 2.0
    k1_boost: float = 3.0
    k1_boost_rate: float = 5.0
    kp: list[float] = field(default_factory=lambda: [25.0, 10.0, 18.0])
    kq: list[float] = field(default_factory=lambda: [18.0, 8.0, 10.0])
    position_error_sign: float = -1.0

    def validate(self, num_joints: int) -> None:
        for name in ("kp", "kq"):
            _require_length(getattr(self, name), num_joints, f"pd.{name}")
        _require_positive(self.kp, "pd.kp")


@dataclass
class AnncParams:
    """Adaptive NN control baseline, docs/method.md §7.2.

    τ = position_error_sign · z1 + Kp z2 + Ŵᵀφ(Z), Z = [q; q̇; α1; α̇1],
    64 fixed Gaussian nodes on {±1}³ × 0 × {±1}³ × 0, Ŵ̇ = Γ_w(φ z2ᵀ − σ_w Ŵ).
    """

    k1: list[float] = field(default_factory=lambda: [1.5, 1.0, 1.0])
    kp: list[float] = field(default_factory=lambda: [18.0, 10.0, 8.0])
    variance: float = 25.0
    learning_rate: float = 50.0
    sigma_modification: float = 1e-3
    position_error_sign: float = -1.0

    def validate(self, num_joints: int) -> None:
        for name in ("k1", "kp"):
            _require_length(getattr(self, name), num_joints, f"annc.{name}")
            _require_positive(getattr(self, name), f"annc.{name}")
        _require_positive(self.variance, "annc.variance")


@dataclass
class ConstrainedMpcParams:
    """The CMPC baseline's standard cost (docs/method.md §3.6).

    Q = diag(position_weight I, velocity_weight I), R = input_weight I,
    Q_N from the CARE; horizon T = horizon_s (a whole number of mpc.period_s).
    Everything else (nominal model, limits, solver) is the SM-MPC's.
    """

    position_weight: float = 100.0
    velocity_weight: float = 1.0
    input_weight: float = 0.01
    horizon_s: float = 0.05

    def num_steps(self, period_s: float) -> int:
        return int(round(self.horizon_s / period_s))

    def validate(self, variant: str, period_s: float) -> None:
        _require_whole_horizon(
            self.horizon_s, period_s, f"cmpc.{variant}.horizon_s"
        )
        for name in ("position_weight", "velocity_weight", "input_weight"):
            _require_positive(getattr(self, name), f"cmpc.{variant}.{name}")


def _default_cmpc_variants() -> dict[str, ConstrainedMpcParams]:
    return {
        "cmpc": ConstrainedMpcParams(),
        "cmpc-2": ConstrainedMpcParams(input_weight=0.05),
        "cmpc-3": ConstrainedMpcParams(horizon_s=0.08),
    }


@dataclass
class ComputedTorqueParams:
    """Drake's ``InverseDynamicsController`` baseline.

    τ = M̂(q)(q̈_d + kp e + kd ė + ki ∫e) + Ĉ(q, q̇)q̇ + Ĝ(q), e = q_d − q,
    with M̂, Ĉ, Ĝ from a controller plant whose link masses are scaled by
    (1 + model_mass_error). It models gravity itself, so the firmware's
    gravity feed-forward is off for it.
    """

    kp: float = 300.0
    kd: float = 30.0
    ki: float = 1000.0
    model_mass_error: float = -0.2

    def validate(self) -> None:
        _require_positive([self.kp, self.kd], "computed_torque kp, kd")
        _require(self.ki >= 0, "computed_torque.ki must be ≥ 0")
        _require(
            self.model_mass_error > -1.0,
            "computed_torque.model_mass_error must be > -1",
        )


@dataclass
class ControllerParams:
    """Every controller parameter in one place (docs/method.md §10)."""

    hofa: HofaParams = field(default_factory=HofaParams)
    mpc: SlidingModeMpcParams = field(default_factory=SlidingModeMpcParams)
    auxiliary: AuxiliaryParams = field(default_factory=AuxiliaryParams)
    pd: PdParams = field(default_factory=PdParams)
    annc: AnncParams = field(default_factory=AnncParams)
    cmpc: dict[str, ConstrainedMpcParams] = field(
        default_factory=_default_cmpc_variants
    )
    computed_torque: ComputedTorqueParams = field(
        default_factory=ComputedTorqueParams
    )

    def validate_tube_mpc(self, num_joints: int) -> None:
        """HOFA model, MPC and auxiliary controller (SM-ATMPC and CMPC)."""
        self.hofa.validate(num_joints)
        self.mpc.validate(num_joints)
        self.auxiliary.validate(num_joints)

    def non_interference_warnings(self) -> list[str]:
        """Where the constraint layer would bind on the nominal's own
        motions (docs/method.md §14.5, "Non-interference"): it then makes a
        deviation the slow tube loop keeps for seconds. The limits still
        hold, so these are warnings, not errors. Checked: κ_v ≥ κ_n, the
        layer's speed limit at or beyond the nominal's, and κ_p² (δ_q −
        layer margin) ≥ ū (κ_p ≥ 2ū/q̄̇_max needs the limits)."""
        layer, mpc = self.auxiliary.constraint_layer, self.mpc
        if not layer.enabled:
            return []
        found = []
        if layer.velocity_rate < mpc.velocity_approach_rate:
            found.append(
                "auxiliary.constraint_layer.velocity_rate < "
                "mpc.velocity_approach_rate: the velocity barrier binds on "
                "the nominal's approach to its speed limit"
            )
        if layer.velocity_margin_rad_s > mpc.velocity_margin_rad_s:
            found.append(
                "auxiliary.constraint_layer.velocity_margin_rad_s > "
                "mpc.velocity_margin_rad_s: the velocity barrier binds "
                "below the nominal's speed limit"
            )
        gap = mpc.position_margin_rad - layer.position_margin_rad
        if mpc.braking_rows and layer.position_rate**2 * gap < (
            mpc.max_nominal_input
        ):
            found.append(
                "auxiliary.constraint_layer.position_rate² × "
                "(mpc.position_margin_rad − position_margin_rad) < "
                "mpc.max_nominal_input: the position barrier binds on the "
                "nominal's braking"
            )
        return found


# ------------------------------------------------- the scenario's controller
@dataclass
class SmAtmpc:
    """``controller: !SmAtmpc {hofa: ..., mpc: ..., auxiliary: ...}``: the
    scenario runs SM-ATMPC. Each section states only what differs from the
    parameter table the scenario names (``controller_params``)."""

    hofa: HofaParams = field(default_factory=HofaParams)
    mpc: SlidingModeMpcParams = field(default_factory=SlidingModeMpcParams)
    auxiliary: AuxiliaryParams = field(default_factory=AuxiliaryParams)

    @property
    def controller_name(self) -> str:
        return "sm-atmpc"

    @classmethod
    def from_table(cls, table: "ControllerParams", block: dict) -> "SmAtmpc":
        """This choice as the table has it (``block``: the YAML mapping)."""
        return cls(
            hofa=copy.deepcopy(table.hofa),
            mpc=copy.deepcopy(table.mpc),
            auxiliary=copy.deepcopy(table.auxiliary),
        )

    def apply_to(self, table: "ControllerParams") -> "ControllerParams":
        return dataclasses.replace(
            table, hofa=self.hofa, mpc=self.mpc, auxiliary=self.auxiliary
        )


@dataclass
class Cmpc(SmAtmpc):
    """``controller: !Cmpc {variant: cmpc-2, cost: {...}, ...}``: a CMPC
    baseline (its ``cost`` overrides the variant's; the tube sections as
    for ``!SmAtmpc``)."""

    variant: str = "cmpc"
    cost: ConstrainedMpcParams = field(default_factory=ConstrainedMpcParams)

    @property
    def controller_name(self) -> str:
        return self.variant

    @classmethod
    def from_table(cls, table: "ControllerParams", block: dict) -> "Cmpc":
        tube = SmAtmpc.from_table(table, block)
        variant = block.get("variant", "cmpc")
        cost = table.cmpc.get(variant, ConstrainedMpcParams())
        return cls(
            tube.hofa, tube.mpc, tube.auxiliary, variant, copy.deepcopy(cost)
        )

    def apply_to(self, table: "ControllerParams") -> "ControllerParams":
        _require(
            self.variant in CMPC_VARIANTS,
            f"controller: !Cmpc variant '{self.variant}' is not one of: "
            f"{', '.join(CMPC_VARIANTS)}",
        )
        cmpc = dict(table.cmpc)
        cmpc[self.variant] = self.cost
        return dataclasses.replace(super().apply_to(table), cmpc=cmpc)


def _section_choice(section: str, params_type: type, name: str, doc: str):
    """A choice whose YAML mapping is one section of the table."""

    @dataclass
    class Choice(params_type):
        @property
        def controller_name(self) -> str:
            return name

        @classmethod
        def from_table(cls, table: "ControllerParams", block: dict):
            return cls(**dataclasses.asdict(getattr(table, section)))

        def apply_to(self, table: "ControllerParams") -> "ControllerParams":
            values = params_type(**dataclasses.asdict(self))
            return dataclasses.replace(table, **{section: values})

    Choice.__doc__ = doc
    return Choice


Pd = _section_choice(
    "pd", PdParams, "pd", "``controller: !Pd {kp: ..., ...}``: PD baseline."
)
Pd.__name__ = Pd.__qualname__ = "Pd"
Annc = _section_choice(
    "annc", AnncParams, "annc", "``controller: !Annc {...}``: ANNC baseline."
)
Annc.__name__ = Annc.__qualname__ = "Annc"
ComputedTorque = _section_choice(
    "computed_torque",
    ComputedTorqueParams,
    "computed-torque",
    "``controller: !ComputedTorque {kp: ..., ...}``: Drake's "
    "InverseDynamicsController baseline.",
)
ComputedTorque.__name__ = ComputedTorque.__qualname__ = "ComputedTorque"


@dataclass
class Registered:
    """``controller: !Registered {name: joint-pd}``: a controller registered
    with ``controllers.register_controller`` (e.g. by a ``--plugin``)."""

    name: str = ""

    @property
    def controller_name(self) -> str:
        return self.name

    @classmethod
    def from_table(cls, table: "ControllerParams", block: dict) -> "Registered":
        return cls()

    def apply_to(self, table: "ControllerParams") -> "ControllerParams":
        return table


# Which controller a scenario runs, and how: a tagged union, like
# manipulation/station.py's model drivers. None: SM-ATMPC with the table.
ControllerChoice = SmAtmpc | Cmpc | Pd | Annc | ComputedTorque | Registered


@dataclass
class Scenario:
    """One closed-loop experiment: the reference, the arm and its troubles.

    ``initial_offset`` is q(0) − q_d(0) in rad; q̇(0) = 0.
    ``controller_params`` names the parameter file (in
    ``drake_smpc/params``) used when none is given; empty means the paper's
    3-joint table ``controllers.yaml``. ``simulator_config`` is Drake's
    ``SimulatorConfig`` (integration scheme, accuracy, maximum step);
    ``log_period_s`` the sampling period of every logger; ``divergence``
    when a run stops as diverged. ``controller`` (a ``ControllerChoice``,
    e.g. ``!Pd {kp: [...]}``) selects the controller the commands run by
    default and overrides its sections of the table. A file without
    ``name:`` is named after its stem.
    """

    name: str = "nominal"
    description: str = ""
    duration_s: float = 10.0
    seed: int = 0
    reference: ReferenceConfig = field(default_factory=Sinusoid)
    initial_offset: list[float] = field(
        default_factory=lambda: [0.15, -0.15, 0.15]
    )
    constraints: JointConstraints = field(default_factory=JointConstraints)
    plant: PlantOptions = field(default_factory=PlantOptions)
    disturbance: Disturbance = field(default_factory=Disturbance)
    observation_noise: ObservationNoise = field(
        default_factory=ObservationNoise
    )
    controller_params: str = ""
    simulator_config: SimulatorConfig = field(
        default_factory=lambda: default_simulator_config()
    )
    log_period_s: float = 0.01
    divergence: DivergenceBounds = field(
        default_factory=lambda: DivergenceBounds()
    )
    controller: ControllerChoice | None = None

    def validate(self, num_joints: int) -> None:
        """Sizes and signs for an arm of ``num_joints``."""
        _require(
            0 <= self.seed < 2**32,
            f"seed must be a whole number in [0, 2**32), got {self.seed}",
        )
        self.reference.validate(num_joints)
        _require_length(self.initial_offset, num_joints, "initial_offset")
        self.constraints.validate(num_joints)
        _require_positive(self.duration_s, "duration_s")
        _require_positive(
            self.simulator_config.max_step_size,
            "simulator_config.max_step_size",
        )
        _require_positive(
            self.simulator_config.accuracy, "simulator_config.accuracy"
        )
        _require_positive(self.log_period_s, "log_period_s")
        self.divergence.validate()
        self.plant.validate()
        self.disturbance.validate()
        self.observation_noise.validate()


# ------------------------------------------------------------------ loading
def scenario_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return sorted(path.stem for path in SCENARIO_DIRECTORY.glob("*.yaml"))


def paper_scenario_names() -> list[str]:
    """The named scenarios of the paper's 3-joint arm (``compare all``)."""
    return [
        name
        for name in scenario_names()
        if load_scenario(name).plant.model == ARM_MODELS[0]
    ]


def load_scenario(name: str) -> Scenario:
    """Loads a named scenario shipped in ``drake_smpc/scenarios``."""
    names = scenario_names()
    if name not in names:
        raise ConfigError(
            f"unknown scenario '{name}'; choose one of: {', '.join(names)}"
        )
    return load_scenario_file(SCENARIO_DIRECTORY / f"{name}.yaml")


def load_scenario_file(path: str | Path) -> "Scenario":
    """Loads a scenario YAML file; unknown keys are an error. Without a
    ``name:`` the scenario is named after the file's stem."""
    path = Path(path)
    scenario, data = _load_with_data(Scenario, path)
    if not isinstance(data, dict):
        return scenario
    if "name" not in data:
        scenario.name = path.stem
    model = Path(scenario.plant.model)
    if scenario.plant.model.endswith(".urdf") and not model.is_absolute():
        # A relative URDF path means: next to the scenario file.
        scenario.plant.model = str((path.parent / model).resolve())
    if data.get("controller") is not None:
        scenario.controller = _resolved_choice(
            scenario, data["controller"], path
        )
    return scenario


def _resolved_choice(scenario: "Scenario", block, path: Path):
    """The scenario's controller choice with every field the file leaves
    out taken from the parameter table the scenario names."""
    choice_type = type(scenario.controller)
    block = _plain(block) if isinstance(block, dict) else {}
    defaults = choice_type.from_table(
        scenario_controller_params(scenario), block
    )
    try:
        return yaml_load_typed(
            schema=choice_type,
            data=yaml.safe_dump(block),
            defaults=defaults,
        )
    except (RuntimeError, ValueError, TypeError, AssertionError) as error:
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise ConfigError(f"{path}: controller: {first}") from None


def _plain(value):
    """YAML data without the type tags (``_Tagged`` → dict)."""
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_plain(item) for item in value]
    return value


def selected_controller(scenario: "Scenario") -> str:
    """The controller a scenario runs by default (its ``controller:``
    choice, else SM-ATMPC)."""
    if scenario.controller is None:
        return "sm-atmpc"
    return scenario.controller.controller_name


def load_scenario_source(source: str) -> "Scenario":
    """A shipped scenario by name, or a scenario file by path (anything
    ending in .yaml/.yml or naming an existing file)."""
    if source.endswith((".yaml", ".yml")) or Path(source).is_file():
        return load_scenario_file(source)
    return load_scenario(source)


CMPC_VARIANTS = tuple(_default_cmpc_variants())


def load_controller_params(
    path: str | Path | None = None, defaults: ControllerParams | None = None
) -> ControllerParams:
    """Loads controller parameters (default: the paper's table).

    A file states only what differs from ``defaults`` (default: the
    dataclass defaults, which are the paper's 3-joint table). ``cmpc`` may
    only hold the paper's variants (a misspelt one would silently become
    another controller); a new controller is registered with
    ``controllers.register_controller`` instead."""
    path = Path(path or PARAMS_DIRECTORY / "controllers.yaml")
    params = _load(ControllerParams, path, defaults)
    for variant in params.cmpc:
        if variant not in CMPC_VARIANTS:
            raise ConfigError(
                f"{path}: unknown CMPC variant 'cmpc.{variant}'; allowed: "
                f"{', '.join(CMPC_VARIANTS)}"
            )
    return params


def scenario_controller_params(scenario: "Scenario") -> "ControllerParams":
    """The parameters a scenario asks for (its ``controller_params``)."""
    if not scenario.controller_params:
        return load_controller_params()
    return load_controller_params(PARAMS_DIRECTORY / scenario.controller_params)


def controller_params_for(
    scenario: "Scenario", params_file: str | Path | None = None
) -> "ControllerParams":
    """The parameters a run of ``scenario`` uses: the table it names, its
    ``controller:`` choice's sections over it, then ``params_file`` (the
    command line's ``--params``) over those, each stating only what
    differs."""
    table = scenario_controller_params(scenario)
    if scenario.controller is not None:
        table = scenario.controller.apply_to(table)
    if not params_file:
        return table
    return load_controller_params(params_file, defaults=table)


def _load(schema: type, path: Path, defaults=None):
    return _load_with_data(schema, path, defaults)[0]


def load_typed_file(schema: type, path: str | Path):
    """A YAML file typed as the dataclass ``schema`` (fields it does not
    state keep their defaults); ConfigError naming the file and the field
    for any mistake."""
    return _load(schema, Path(path))


def _load_with_data(schema: type, path: Path, defaults=None):
    """(the typed object, the plain YAML data) of one file, read once.

    Fields the file does not state keep ``defaults`` (a ``schema`` object;
    default: ``schema()``), the way ``yaml_load_typed(defaults=...)``
    merges them."""
    if not path.is_file():
        raise ConfigError(f"configuration file not found: {path}")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{path}: cannot read it: {error}") from None
    try:
        data = yaml.load(text, Loader=_TaggedLoader)
    except yaml.YAMLError as error:
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise ConfigError(f"{path}: not valid YAML: {first}") from None
    if data is None:  # an empty file: every field keeps its default
        data = {}
    _check_schema(schema, data, "", path)
    defaults = defaults if defaults is not None else schema()
    if not data:
        return copy.deepcopy(defaults), data
    try:
        typed = yaml_load_typed(schema=schema, data=text, defaults=defaults)
    except (RuntimeError, ValueError, TypeError, AssertionError) as error:
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise ConfigError(f"{path}: {first}") from None
    return typed, data


class _Tagged(dict):
    """A YAML mapping with a type tag (``!QuinticWaypoints {...}``)."""

    tag = ""


class _TaggedLoader(yaml.SafeLoader):
    """PyYAML's safe loader that keeps ``!Tag`` mappings as ``_Tagged``."""


def _construct_tagged(loader: yaml.SafeLoader, suffix: str, node):
    if not isinstance(node, yaml.MappingNode):
        return loader.construct_object(
            yaml.ScalarNode("tag:yaml.org,2002:str", "")
        )
    value = _Tagged(loader.construct_mapping(node, deep=True))
    value.tag = suffix
    return value


_TaggedLoader.add_multi_constructor("!", _construct_tagged)
# YAML 1.2 floats (1e6, 1.0e-4: PyYAML's YAML 1.1 reads them as strings;
# Drake's loader, which types the file, reads them as numbers).
_TaggedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+][0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _union_member(field_type, value, where: str, path: Path):
    """The class a (possibly tagged) mapping selects from a union type."""
    members = [m for m in typing.get_args(field_type) if m is not type(None)]
    if not isinstance(value, _Tagged):
        return members[0]
    for member in members:
        if member.__name__ == value.tag:
            return member
    names = ", ".join(f"!{member.__name__}" for member in members)
    raise ConfigError(
        f"{path}: '{where}' has the unknown type tag !{value.tag}; allowed: "
        f"{names}"
    )


def _check_schema(schema: type, data, prefix: str, path: Path) -> None:
    """Checks the plain YAML ``data`` against the dataclass ``schema``
    before the typed loader sees it, so every mistake names its field: an
    unknown key (with the allowed ones), a mapping where a number belongs,
    a number where a list belongs, a word where a number belongs."""
    where = prefix.rstrip(".") or "the file"
    if not isinstance(data, dict):
        raise ConfigError(
            f"{path}: {where} must be a mapping of fields "
            f"({', '.join(f.name for f in dataclasses.fields(schema))}), "
            f"got {_describe(data)}"
        )
    types = {f.name: f.type for f in dataclasses.fields(schema)}
    for key, value in data.items():
        field_where = f"{prefix}{key}"
        if key not in types:
            raise ConfigError(
                f"{path}: unknown field '{field_where}'; allowed: "
                f"{', '.join(types)}"
            )
        _check_value(types[key], value, field_where, path)


def _check_value(field_type, value, where: str, path: Path) -> None:
    if isinstance(field_type, types_module.UnionType):
        if value is None and type(None) in typing.get_args(field_type):
            return
        field_type = _union_member(field_type, value, where, path)
    origin = typing.get_origin(field_type)
    if dataclasses.is_dataclass(field_type):
        _check_schema(field_type, value, f"{where}.", path)
    elif origin is dict:
        _require_kind(isinstance(value, dict), "a mapping", value, where, path)
        _, item_type = typing.get_args(field_type)
        for name, item in value.items():
            _check_value(item_type, item, f"{where}.{name}", path)
    elif origin is list:
        _require_kind(isinstance(value, list), "a list", value, where, path)
        (item_type,) = typing.get_args(field_type)
        for index, item in enumerate(value):
            _check_value(item_type, item, f"{where}[{index}]", path)
    elif field_type is float:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        _require_kind(number, "a number", value, where, path)
        _require_kind(math.isfinite(value), "finite", value, where, path)
    elif field_type is int:
        whole = isinstance(value, int) and not isinstance(value, bool)
        _require_kind(whole, "a whole number", value, where, path)
    elif field_type is bool:
        is_bool = isinstance(value, bool)
        _require_kind(is_bool, "true or false", value, where, path)
    elif field_type is str:
        _require_kind(isinstance(value, str), "a string", value, where, path)
    else:  # a Drake config struct (SimulatorConfig): its loader checks it
        _require_kind(isinstance(value, dict), "a mapping", value, where, path)


def _require_kind(ok: bool, kind: str, value, where: str, path: Path) -> None:
    if not ok:
        raise ConfigError(
            f"{path}: '{where}' must be {kind}, got {_describe(value)}"
        )


def _describe(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list {value!r}"
    return repr(value)


# --------------------------------------------------------------- validation
def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def _require_length(values: list[float], size: int, name: str) -> None:
    _require(
        len(values) == size,
        f"{name} has {len(values)} entries; the arm has {size} joints",
    )


def _require_positive(values: list[float] | float, name: str) -> None:
    items = values if isinstance(values, list) else [values]
    _require(
        all(math.isfinite(v) and v > 0 for v in items),
        f"{name} must be positive, got {values}",
    )


def validate_plant_options(options: PlantOptions) -> None:
    """Checks the plant options (before the plant is built)."""
    options.validate()


def validate_scenario(scenario: Scenario, num_joints: int) -> None:
    """Checks sizes and signs of a scenario for an arm of ``num_joints``."""
    scenario.validate(num_joints)


def _require_whole_horizon(horizon: float, period: float, name: str) -> None:
    _require_positive(horizon, name)
    steps = horizon / period
    _require(
        abs(steps - round(steps)) < 1e-9 and round(steps) >= 1,
        f"{name} ({horizon}) must be a whole number of mpc.period_s ({period})",
    )


def validate_controller(
    params: ControllerParams, num_joints: int, controller: str = "sm-atmpc"
) -> None:
    """Checks the parameters ``controller`` uses (``sm-atmpc``, ``pd``,
    ``annc``, ``computed-torque`` or a ``cmpc`` variant): each section
    validates itself."""
    if controller == "pd":
        params.pd.validate(num_joints)
    elif controller == "annc":
        params.annc.validate(num_joints)
    elif controller == "computed-torque":
        params.computed_torque.validate()
    else:
        params.validate_tube_mpc(num_joints)
        if controller in params.cmpc:
            params.cmpc[controller].validate(controller, params.mpc.period_s)
