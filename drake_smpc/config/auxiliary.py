"""Parameters of the node-adaptive auxiliary controller (docs/method.md §10,
§14).
"""

from dataclasses import dataclass, field

import numpy as np

from drake_smpc.config.requirements import (
    require,
    require_length,
    require_positive,
)

# The open choices of the auxiliary controller (AuxiliaryParams).
FEEDBACK_UNITS = ("acceleration", "torque")
ADAPTATION_ERRORS = ("prediction", "tube")
INERTIA_MODELS = ("constant", "configuration")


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
        require_positive(self.variance, f"auxiliary.{name}.variance")
        require(
            0.0 < self.growth_threshold < 1.0,
            f"auxiliary.{name}.growth_threshold must be in (0, 1)",
        )
        require(
            0.0 < self.center_memory < 1.0,
            f"auxiliary.{name}.center_memory must be in (0, 1)",
        )
        require(
            self.growth_neighbours >= 1,
            f"auxiliary.{name}.growth_neighbours must be ≥ 1",
        )
        if self.joint_learning_rate_scale:
            label = f"auxiliary.{name}.joint_learning_rate_scale"
            require_length(self.joint_learning_rate_scale, num_joints, label)
            require_positive(self.joint_learning_rate_scale, label)
        require(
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

    @property
    def barrier_speed_gain(self) -> float:
        """The barriers' gain on the measured speed where one binds [1/s]:
        κ_v for the speed barrier, 2κ_p for the position one
        (κ_p²(q̄ − q) − 2κ_p q̇); 0 without the layer."""
        if not self.enabled:
            return 0.0
        return max(self.velocity_rate, 2.0 * self.position_rate)

    def validate(self, params: "AuxiliaryParams") -> None:
        if not self.enabled:
            return
        require_positive(
            [self.velocity_rate, self.position_rate],
            "auxiliary.constraint_layer velocity_rate, position_rate",
        )
        require(
            self.velocity_rate >= self.position_rate,
            "auxiliary.constraint_layer.velocity_rate must be ≥ "
            "position_rate (the barriers would conflict at the limits)",
        )
        require(
            self.position_margin_rad >= 0 and self.velocity_margin_rad_s >= 0,
            "auxiliary.constraint_layer margins must be ≥ 0",
        )
        require(
            self.prediction_gain >= params.prediction_gain,
            "auxiliary.constraint_layer.prediction_gain must be ≥ "
            "auxiliary.prediction_gain (the gain near the limits rises)",
        )
        require_positive(
            self.prediction_gain_band_rad_s,
            "auxiliary.constraint_layer.prediction_gain_band_rad_s",
        )
        require(
            params.feedback_units == "acceleration" and params.inertia_prior,
            "auxiliary.constraint_layer needs feedback_units: acceleration "
            "and inertia_prior: true (it bounds the commanded acceleration);"
            " set constraint_layer.enabled: false for these choices",
        )


@dataclass
class AuxiliaryParams:
    """Node-adaptive RBF auxiliary controller, docs/method.md §4–§5.

    Tube γ(t) = tube_amplitude e^{−tube_decay_rate t} + tube_floor (PAPER).
    Gains K1, K2 are diagonals (PAPER values for 3 joints); an empty list
    gives every joint ``default_k1`` or ``default_k2`` (with
    ``feedback_units: acceleration`` both are rates in 1/s whatever the
    joint's inertia, so one value serves any arm). ``node_growth_period_s``
    is how often the growth rule (§5.2) is checked.

    The choices the paper leaves open (docs/design.md, "Design choices"; the
    first reconstruction's are in ``params/reconstruction-v1.yaml``):

    Args:
        feedback_units: ``"acceleration"``: the backstepping feedback of
            (48) acts through the inertia estimate, τ_fb = −M̂ (K2 z + â1
            χ1), so K2 is in 1/s and every joint's loop has the same
            bandwidth K2/γ whatever its inertia; ``"torque"``: τ_fb =
            −(K2 z + â1 χ1) in N·m (docs/method.md §4.4).
        inertia_prior: B̂(q) = M̂ + Ŵ_Bᵀ(φ_B ⊗ ·): the network learns the
            inertia error instead of the whole inertia from zero.
        inertia_estimate_kg_m2: M̂ = diag(this) [kg·m²]; empty: the
            mass matrix of the controller's model of the arm (it never
            reads the true plant), as ``inertia_model`` says.
        inertia_model: ``"constant"``: M̂ = M(q_d(0)); ``"configuration"``:
            M̂ = M(q̄), the model's mass matrix at the nominal configuration,
            refreshed every ``inertia_update_period_s`` (docs/method.md
            §14.2).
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
        inertia_ratio_max, inertia_ratio_min: the range of the
            eigenvalues λ of M⁻¹M̂ over the arms the controller is designed
            for (the class's 0.37–2.92 with the 0.5 kg model payload,
            docs/method.md §14.5): the sampled form designs its gains for
            it (§15), and the integrator's step follows from the fastest
            identifier mode λ_max (L + κ_v) it allows.
        servo_identifier_damping: the least equivalent damping ζ of the
            sampled identifier loop at that λ; L and L_c are lowered until
            it holds.
        servo_learning_damping: with the lowered L, each network's
            learning rate ω² is lowered until the pair s² + λLs + λω² has
            ζ = L√λ/(2ω) ≥ this at λ = inertia_ratio_min.
        servo_barrier_share: the largest share of the sampled loop's speed
            gain g*/(λ_max T) that the constraint layer's barriers
            (max(κ_v, 2κ_p)) may take; above it κ_v and κ_p are scaled down
            so that L_c keeps the rest.
        servo_coupling_acceleration: d [rad/s²], the coupling disturbance
            of another joint's change of acceleration through M ≠ M̂
            (≈ ‖M⁻¹M̂ − I‖ ū, docs/method.md §14.5) that the sampled form's
            speed margin is sized for.
    """

    tube_amplitude: float = 3.0
    tube_decay_rate: float = 0.4
    tube_floor: float = 0.5
    k1: list[float] = field(default_factory=lambda: [1.5, 1.0, 1.0])
    k2: list[float] = field(default_factory=lambda: [25.0, 6.0, 10.0])
    default_k1: float = 0.0
    default_k2: float = 0.0
    tube_clip: float = 1e-6
    node_growth_period_s: float = 0.01
    feedback_units: str = "acceleration"
    inertia_prior: bool = True
    inertia_estimate_kg_m2: list[float] = field(default_factory=list)
    inertia_model_payload_kg: float = 0.5
    inertia_model: str = "constant"
    inertia_update_period_s: float = 0.01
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
    inertia_ratio_max: float = 3.0
    servo_identifier_damping: float = 0.45
    inertia_ratio_min: float = 0.37
    servo_learning_damping: float = 0.3
    servo_coupling_acceleration: float = 14.0
    servo_barrier_share: float = 0.4

    def fastest_identifier_rate_per_s(self) -> float:
        """λ_max (max(L, L_c) + max(κ_v, 2κ_p)) [1/s]: the fastest mode
        the identifier's correction and the barriers can put in the loop
        (0 without the identifier), which the integrator's step must
        resolve (config/simulator.py, ``derived_simulator_config``)."""
        if self.adaptation_error != "prediction":
            return 0.0
        layer = self.constraint_layer
        gain = self.prediction_gain
        if layer.enabled:
            gain = max(gain, layer.prediction_gain)
        return self.inertia_ratio_max * (gain + layer.barrier_speed_gain)

    def joint_gains(self, num_joints: int) -> tuple[np.ndarray, np.ndarray]:
        """(K1, K2) diagonals for ``num_joints`` joints (1/s with
        acceleration feedback)."""
        return tuple(
            np.asarray(values, dtype=float)
            if values
            else np.full(num_joints, default)
            for values, default in (
                (self.k1, self.default_k1),
                (self.k2, self.default_k2),
            )
        )

    def validate(self, num_joints: int) -> None:
        for name in ("k1", "k2"):
            values = getattr(self, name)
            if not values:
                default = f"default_{name}"
                require_positive(getattr(self, default), f"auxiliary.{default}")
                continue
            require_length(values, num_joints, f"auxiliary.{name}")
            require_positive(values, f"auxiliary.{name}")
        require(
            self.inertia_model in INERTIA_MODELS,
            f"auxiliary.inertia_model '{self.inertia_model}' is not one of: "
            f"{', '.join(INERTIA_MODELS)}",
        )
        require_positive(
            self.inertia_update_period_s, "auxiliary.inertia_update_period_s"
        )
        require_positive(self.tube_floor, "auxiliary.tube_floor")
        require(
            self.tube_amplitude >= 0, "auxiliary.tube_amplitude must be ≥ 0"
        )
        require_positive(
            self.node_growth_period_s, "auxiliary.node_growth_period_s"
        )
        require(
            self.feedback_units in FEEDBACK_UNITS,
            f"auxiliary.feedback_units '{self.feedback_units}' is not one "
            f"of: {', '.join(FEEDBACK_UNITS)}",
        )
        require(
            self.adaptation_error in ADAPTATION_ERRORS,
            f"auxiliary.adaptation_error '{self.adaptation_error}' is not "
            f"one of: {', '.join(ADAPTATION_ERRORS)}",
        )
        require_positive(self.prediction_gain, "auxiliary.prediction_gain")
        self._validate_servo_design()
        require(
            self.inertia_model_payload_kg >= 0,
            "auxiliary.inertia_model_payload_kg must be ≥ 0",
        )
        require(
            not (self.inertia_estimate_kg_m2 and self.inertia_model_payload_kg),
            "auxiliary.inertia_model_payload_kg applies to the model's M̂; "
            "with auxiliary.inertia_estimate_kg_m2 set it would be ignored "
            "(set auxiliary.inertia_model_payload_kg: 0 with it)",
        )
        if self.inertia_estimate_kg_m2:
            label = "auxiliary.inertia_estimate_kg_m2"
            require_length(self.inertia_estimate_kg_m2, num_joints, label)
            require_positive(self.inertia_estimate_kg_m2, label)
        self.f_network.validate("f_network", num_joints)
        self.b_network.validate("b_network", num_joints)
        self.constraint_layer.validate(self)
        require(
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

    def _validate_servo_design(self) -> None:
        """The fields the sampled form designs its gains with."""
        require_positive(
            self.inertia_ratio_max, "auxiliary.inertia_ratio_max"
        )
        for name in (
            "servo_identifier_damping",
            "servo_learning_damping",
            "servo_barrier_share",
        ):
            value = getattr(self, name)
            require(
                0.0 < value < 1.0,
                f"auxiliary.{name} must be in (0, 1), got {value}",
            )
        require_positive(
            self.servo_coupling_acceleration,
            "auxiliary.servo_coupling_acceleration",
        )
        require(
            0.0 < self.inertia_ratio_min <= self.inertia_ratio_max,
            "auxiliary.inertia_ratio_min must be in (0, "
            "inertia_ratio_max]",
        )
