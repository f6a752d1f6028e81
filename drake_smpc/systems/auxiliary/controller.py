"""Node-adaptive RBF auxiliary (tube) controller (docs/method.md §4–§5).

The deviation x_e = x − x̄ between the arm and the nominal model is kept
inside the tube |x_e| < γ(t) by an artanh transform (28), backstepping
(33)–(41) and two adaptive RBF networks, F̂(X) for the unknown dynamics and
B̂(q) for the inertia, whose weights are continuous state (50)–(51).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RigidBody
from pydrake.systems.framework import (
    Context,
    DiscreteValues,
    LeafSystem,
    ValueProducer,
)

from drake_smpc.config.auxiliary import AuxiliaryParams
from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.systems.auxiliary.inertia import ConfigurationInertia
from drake_smpc.systems.auxiliary.law import (
    evaluate_law,
    load_compiled_law,
    output_size,
    output_slices,
)
from drake_smpc.systems.auxiliary.law_setup import (
    ActiveCenters,
    AuxiliaryTerms,
    TubeShape,
    barrier_limits,
    check_capacities,
    continuous_state_label,
    controller_inertia_model,
    grown_center,
    law_constants,
    networks_to_grow,
    padded_centers,
)
from drake_smpc.systems.auxiliary.rbf import (
    gaussian_activations,
    paper_b_network_centers,
    paper_f_network_centers,
)
from drake_smpc.systems.checks import require_finite_ports
from drake_smpc.systems.kernels import unchecked
from drake_smpc.systems.leaf_systems import first_tick

# The law as called at every integrator stage: its arguments are Drake's
# vectors and this system's own C-contiguous tables, so without the
# compiled form's type check (kernels.unchecked).
_EVALUATE_LAW = unchecked(evaluate_law)


class NodeAdaptiveAuxiliaryController(LeafSystem):
    """Tube controller with node-adaptive RBF networks (docs/method.md eq 48).

    τ = F̂(X) + B̂(q) q̄̈ − τ_fb, saturated at the effort limits, with
    χ_j = artanh(x_ej / γ) (28), α1 = −K1 χ1 + (γ̇/γ) tanh χ1 (37),
    z = χ2 − α1, â1 = a1 β2 (35), and the adaptive laws (50)–(51)
    Ŵ̇_f = −Γ_f(φ_f e_aᵀ + σ_f Ŵ_f), Ŵ̇_B = −Γ_B((φ_B ⊗ q̄̈) e_aᵀ + σ_B Ŵ_B).
    If |x_e| reaches γ the ratio is clipped to 1 − tube_clip (reported as
    tube_clipped, never inf or NaN).

    The open choices (``AuxiliaryParams``): τ_fb = M̂ (K2 z + â1 χ1)
    (``feedback_units: acceleration``) or K2 z + â1 χ1 (``torque``);
    B̂ = M̂ + network (``inertia_prior``) or the network alone; e_a = M̂ e_p,
    e_p = q̇ − v̂ from the identifier M̂ v̂̇ = τ − F̂ − B̂_net q̄̈ + M̂ L e_p with
    Γ / (1 + ‖regressor‖²) (``adaptation_error: prediction``), or e_a = a2 z
    (``tube``). M̂ is the constant inertia estimate given at construction,
    or, with ``inertia_model: configuration``, the controller plant's mass
    matrix M(q̄) at the nominal configuration, refreshed every
    ``inertia_update_period_s``.

    With ``constraint_layer.enabled`` (docs/method.md §14.5) the tube's
    commanded acceleration q̄̈ − (K2 z + â1 χ1) is kept inside control
    barriers of the measured state (joint position and velocity limits less
    the layer's margins), the identifier's −L e_p is added outside them,
    and τ is allocated, joints coupled through M̂, inside the effort range
    left by ``feedforward_torque``.

    Inputs:
        estimated_state: measured x = [q; q̇], size 2n [rad, rad/s].
        nominal_state: x̄ = [q̄; q̄̇] of the HOFA model, size 2n.
        nominal_input: τ̄ from the MPC, size n [rad/s²].
        feedforward_torque: torque added to τ downstream (the robot
            firmware's gravity feed-forward), size n [N·m]; the effort
            limits hold for the sum. Optional: unconnected means zero.
    Outputs:
        actuation: τ, size n [N·m].
        deviation: x_e = x − x̄, size 2n [rad, rad/s].
        tube_radius: γ(t) (eq 27), size 1 [rad, rad/s].
        node_counts: active nodes [l_f, l_B] of F̂ and B̂, size 2.
        tube_clipped: 1 if |x_e| reached γ (the ratio was clipped), else 0,
            size 1.
    State:
        continuous: Ŵ_f (capacity_f × n) and Ŵ_B (capacity_B·n × n),
            row-major; rows of inactive nodes stay 0; then, with
            ``adaptation_error: prediction``, the identifier's predicted
            joint velocity v̂ (n) [rad/s]. In the sampled form
            (``sample_period_s``) the same vector is discrete state, with
            the tick count k (1) beside it.
        discrete: F̂ centers (capacity_f × (4n+1)), B̂ centers
            (capacity_B × n), active node counts [l_f, l_B]. The growth rule
            (44)–(46) runs every ``node_growth_period_s``. With
            ``inertia_model: configuration``, also [M̂; M̂⁻¹] (2 n × n,
            row-major) [kg·m², 1/(kg·m²)].
    """

    def __init__(
        self,
        params: AuxiliaryParams,
        a0: np.ndarray,
        a1: np.ndarray,
        effort_limit_nm: np.ndarray,
        inertia_estimate: np.ndarray | None = None,
        position_limit_rad: PositionRanges | np.ndarray | None = None,
        velocity_limit_rad_s: np.ndarray | None = None,
        controller_plant: MultibodyPlant | None = None,
        tool_body: RigidBody | None = None,
        sample_period_s: float | None = None,
    ) -> None:
        """``inertia_estimate``: M̂ (n × n, kg·m²); needed unless
        ``params.inertia_estimate_kg_m2`` gives it or the v1 choices
        (torque feedback, no prior, tube error) use none.
        ``controller_plant``: the controller's own model of the arm (a
        finalized MultibodyPlant with n positions), needed by
        ``inertia_model: configuration``; ``tool_body``: its link that
        carries the model payload (``inertia_model_payload_kg``).
        ``position_limit_rad``, ``velocity_limit_rad_s``: the joint
        constraints (n each), needed by the constraint layer.
        ``sample_period_s``: the servo period T of the sampled form
        (docs/method.md §15): the law is evaluated once per period at t_k
        on the held inputs, and its state is discrete, advanced at each
        tick by x_(k+1) = x_k + T ẋ_k (exact for v̂, whose rate is constant
        over a period; forward Euler for the weights); None: the
        continuous-time form."""
        super().__init__()
        n = len(effort_limit_nm)
        self._num_joints = n
        self._params = params
        self._a0 = np.asarray(a0, dtype=float)
        self._a1 = np.asarray(a1, dtype=float)
        self._effort_limit = np.asarray(effort_limit_nm, dtype=float)
        self._tube = TubeShape(
            params.tube_amplitude, params.tube_decay_rate, params.tube_floor
        )
        self._f = params.f_network
        self._b = params.b_network
        self._predicts = params.adaptation_error == "prediction"
        f_centers = paper_f_network_centers(n)
        b_centers = paper_b_network_centers(n)
        check_capacities(params, len(f_centers), len(b_centers))
        self._f_weight_size = self._f.capacity * n
        self._b_weight_size = self._b.capacity * n * n
        self._weight_size = self._f_weight_size + self._b_weight_size
        self._inertia_model = ConfigurationInertia.maybe(
            params, controller_plant, n, tool_body
        )
        if self._inertia_model is not None and inertia_estimate is None:
            inertia_estimate = self._inertia_model.matrix_at(np.zeros(n))
        self._constants = law_constants(
            params,
            self._a0,
            self._a1,
            self._effort_limit,
            controller_inertia_model(params, inertia_estimate, n),
            barrier_limits(
                params, position_limit_rad, velocity_limit_rad_s, n
            ),
            (self._f_weight_size, self._weight_size),
        )
        state_size = self._weight_size + (n if self._predicts else 0)
        self._slices = output_slices(n, state_size)
        load_compiled_law(self._constants, state_size)

        self._estimated_state_port = self.DeclareVectorInputPort(
            "estimated_state", 2 * n
        )
        self._nominal_state_port = self.DeclareVectorInputPort(
            "nominal_state", 2 * n
        )
        self._nominal_input_port = self.DeclareVectorInputPort(
            "nominal_input", n
        )
        self._feedforward_port = self.DeclareVectorInputPort(
            "feedforward_torque", n
        )
        self._no_feedforward = np.zeros(n)
        self._declare_law_state(state_size, sample_period_s)
        self._f_centers_index = self.DeclareDiscreteState(
            padded_centers(f_centers, self._f.capacity).reshape(-1)
        )
        self._b_centers_index = self.DeclareDiscreteState(
            padded_centers(b_centers, self._b.capacity).reshape(-1)
        )
        self._node_counts_index = self.DeclareDiscreteState(
            np.array([len(f_centers), len(b_centers)], dtype=float)
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=params.node_growth_period_s,
            offset_sec=0.0,
            update=self._grow_nodes,
        )
        if self._inertia_model is not None:
            self._inertia_model.declare_state(
                self,
                (self._constants.inertia, self._constants.inverse_inertia),
                params.inertia_update_period_s,
                self._estimated_state_port,
                self._nominal_state_port,
            )
        self._active_centers_cache = self.DeclareCacheEntry(
            description="active RBF centers",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(
                    ActiveCenters(np.zeros((0, 0)), np.zeros((0, 0)))
                ).Clone,
                calc=self._calc_active_centers,
            ),
            prerequisites_of_calc={self.xd_ticket()},
        )
        self._terms_cache = self.DeclareCacheEntry(
            description="auxiliary control terms",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(
                    AuxiliaryTerms(np.zeros(output_size(n, state_size)))
                ).Clone,
                calc=self._calc_terms,
            ),
            prerequisites_of_calc={
                self.time_ticket() if sample_period_s is None else
                self.nothing_ticket(),
                self.xc_ticket(),
                self._active_centers_cache.ticket(),
                self._estimated_state_port.ticket(),
                self._nominal_state_port.ticket(),
                self._nominal_input_port.ticket(),
                self._feedforward_port.ticket(),
                self.xd_ticket(),
            },
        )
        self.DeclareVectorOutputPort(
            "actuation",
            n,
            self._calc_actuation,
            prerequisites_of_calc={self._terms_cache.ticket()},
        )
        terms = {self._terms_cache.ticket()}
        self.DeclareVectorOutputPort(
            "deviation",
            2 * n,
            self._calc_deviation,
            prerequisites_of_calc=terms,
        )
        self.DeclareVectorOutputPort(
            "tube_radius",
            1,
            self._calc_tube_radius,
            prerequisites_of_calc={
                self.time_ticket()
                if sample_period_s is None
                else self.discrete_state_ticket(self._tick_index)
            },
        )
        self.DeclareStateOutputPort("node_counts", self._node_counts_index)
        self.DeclareVectorOutputPort(
            "tube_clipped",
            1,
            self._calc_tube_clipped,
            prerequisites_of_calc=terms,
        )

    # The state [Ŵ_f; Ŵ_B; v̂] (continuous, or discrete in the sampled form)
    # and the node counts, read from a Context.

    @property
    def num_joints(self) -> int:
        return self._num_joints

    def node_counts(self, context: Context) -> tuple[int, int]:
        """Active (l_f, l_B) in ``context``."""
        counts = context.get_discrete_state(self._node_counts_index).value()
        return int(counts[0]), int(counts[1])

    def weights(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(Ŵ_f, Ŵ_B) of the active nodes in ``context``."""
        f_weights, b_weights = self._split_weights(
            self._law_state(context).copy()
        )
        l_f, l_b = self.node_counts(context)
        return f_weights[:l_f], b_weights[: l_b * self._num_joints]

    def learned_inertia(self, context: Context) -> np.ndarray:
        """B̂(q) = M̂ + B_net(q) of (48''), n × n [kg·m²], at the measured q
        in ``context``: the matrix the law multiplies q̄̈ by, with
        B_net[j, i] = Σ_k φ_B,k(q) Ŵ_B[k n + i, j] (M̂ is zero where no
        design choice uses it; B̂ is not symmetric in general)."""
        n = self._num_joints
        _, b_weights = self.weights(context)
        _, b_centers = self._centers(context)
        position = self._estimated_state_port.Eval(context)[:n]
        activations = gaussian_activations(
            position, b_centers, self._b.variance
        )
        learned = np.einsum(
            "k,kij->ji", activations, b_weights.reshape(-1, n, n)
        )
        return self.model_inertia(context) + learned

    def model_inertia(self, context: Context) -> np.ndarray:
        """M̂ in ``context`` (constant, or M̂(q̄) held with ``inertia_model:
        configuration``), n × n [kg·m²]."""
        return self._inertia(context)[0].copy()

    def weight_name(
        self, index: int, joint_labels: list[str] | None = None
    ) -> str:
        """What entry ``index`` of the law's state [Ŵ_f; Ŵ_B; v̂] is
        (continuous, or discrete in the sampled form): 'W_f[node k, joint
        j]' or 'W_B[node k, q̄̈ of joint i, joint j]' (0-based nodes;
        joints by ``joint_labels``, else by position 0..n−1)."""
        n = self._num_joints
        labels = joint_labels or [str(joint) for joint in range(n)]
        if len(labels) != n:
            raise ValueError(f"need {n} joint labels, got {len(labels)}")
        if not 0 <= index < self.law_state_size:
            raise IndexError(f"no law state {index}")
        return continuous_state_label(
            index,
            labels,
            self._f_weight_size,
            self._weight_size,
        )

    @property
    def law_state_size(self) -> int:
        """The size of [Ŵ_f; Ŵ_B; v̂] (v̂ with the identifier only)."""
        return self._weight_size + (self._num_joints if self._predicts else 0)

    @property
    def law_state_index(self):
        """The discrete group of [Ŵ_f; Ŵ_B; v̂] in the sampled form."""
        return self._law_state_index

    @property
    def fastest_rate_per_s(self) -> float:
        """The fastest mode the identifier and the speed barrier can put in
        a continuous loop [1/s] (``AuxiliaryParams.
        fastest_identifier_rate_per_s``); 0 in the sampled form, whose
        modes are not integrated."""
        if self._sample_period is not None:
            return 0.0
        return self._params.fastest_identifier_rate_per_s()

    def _law_state(self, context: Context) -> np.ndarray:
        """[Ŵ_f; Ŵ_B; v̂] in ``context`` (a read-only view): continuous
        state, or discrete in the sampled form."""
        if self._sample_period is None:
            return context.get_continuous_state_vector().value()
        return context.get_discrete_state(self._law_state_index).value()

    def _declare_law_state(
        self, size: int, sample_period_s: float | None
    ) -> None:
        """[Ŵ_f; Ŵ_B; v̂] as continuous state, or (the sampled form) as
        discrete state with the tick count, advanced every period after
        t = 0; and the identifier's start v̂(0) = q̇(0)."""
        self._sample_period = sample_period_s
        if sample_period_s is None:
            self.DeclareContinuousState(size)
            if self._predicts:
                self.DeclareInitializationUnrestrictedUpdateEvent(
                    self._start_identifier
                )
            return
        self._law_state_index = self.DeclareDiscreteState(size)
        self._tick_index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=sample_period_s,
            offset_sec=0.0,  # and nothing at t = 0 (first_tick)
            update=self._advance_law,
        )
        if self._predicts:
            # After the servo sensor's (unrestricted) first sample.
            self.DeclareInitializationDiscreteUpdateEvent(
                self._start_sampled_identifier
            )

    def _law_time(self, context: Context) -> float:
        """t, or t_k = k T of the tick the held inputs were sampled at."""
        if self._sample_period is None:
            return context.get_time()
        tick = context.get_discrete_state(self._tick_index).GetAtIndex(0)
        return tick * self._sample_period

    def _advance_law(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """x_(k+1) = x_k + T ẋ_k from the law at t_k (the inputs held since
        t_k, read before this tick's samples replace them)."""
        if first_tick(context, self._sample_period):
            return
        rates = self._terms(context)[self._slices["state_derivatives"]]
        state = self._law_state(context)
        discrete_state.get_mutable_vector(self._law_state_index).SetFromVector(
            state + self._sample_period * rates
        )
        tick = context.get_discrete_state(self._tick_index).GetAtIndex(0)
        discrete_state.get_mutable_vector(self._tick_index).SetAtIndex(
            0, tick + 1.0
        )

    def _split_weights(
        self, weights: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        n = self._num_joints
        f_weights = weights[: self._f_weight_size].reshape(-1, n)
        b_weights = weights[self._f_weight_size : self._weight_size]
        return f_weights, b_weights.reshape(-1, n)

    def _start_identifier(self, context: Context, state) -> None:
        """v̂(0) = the measured q̇(0) (an initialization event)."""
        self._write_predicted_velocity(
            state.get_mutable_continuous_state().get_mutable_vector(),
            self._estimated_state_port.Eval(context)[self._num_joints :],
        )

    def _start_sampled_identifier(self, context: Context, discrete_state):
        """v̂(0) = the sampled q̇(0) (the sampled form's initialization)."""
        self._write_predicted_velocity(
            discrete_state.get_mutable_vector(self._law_state_index),
            self._estimated_state_port.Eval(context)[self._num_joints :],
        )

    def set_initial_velocity(
        self, context: Context, velocity: np.ndarray
    ) -> None:
        """v̂(0) = q̇(0) for the identifier (nothing without one), by hand."""
        if not self._predicts:
            return
        if self._sample_period is None:
            vector = context.get_mutable_continuous_state_vector()
        else:
            vector = context.get_mutable_discrete_state(self._law_state_index)
        self._write_predicted_velocity(vector, velocity)

    def _write_predicted_velocity(self, vector, velocity) -> None:
        for joint, value in enumerate(velocity):
            vector.SetAtIndex(self._weight_size + joint, value)

    def _centers(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        l_f, l_b = self.node_counts(context)
        f_centers = (
            context.get_discrete_state(self._f_centers_index)
            .value()
            .reshape(self._f.capacity, -1)
        )
        b_centers = (
            context.get_discrete_state(self._b_centers_index)
            .value()
            .reshape(self._b.capacity, -1)
        )
        return f_centers[:l_f], b_centers[:l_b]

    # -------------------------------------------------------------- law
    def _calc_active_centers(
        self, context: Context, value: AbstractValue
    ) -> None:
        f_centers, b_centers = self._centers(context)
        value.set_value(ActiveCenters(f_centers.copy(), b_centers.copy()))

    def _calc_terms(self, context: Context, value: AbstractValue) -> None:
        # It runs at every integrator stage: the law is one compiled call
        # (auxiliary_law.py) that writes into the cached buffer.
        centers = self._active_centers_cache.Eval(context)
        constants = self._constants
        status = _EVALUATE_LAW(
            self._law_time(context),
            self._estimated_state_port.EvalBasicVector(context).value(),
            self._nominal_state_port.EvalBasicVector(context).value(),
            self._nominal_input_port.EvalBasicVector(context).value(),
            self._feedforward(context),
            self._law_state(context),  # a view; read only
            centers.f_network,
            centers.b_network,
            constants.joint_gains,
            *self._inertia(context),
            constants.scalars,
            constants.layout,
            value.get_mutable_value().values,
        )
        require_finite_ports(
            status,
            (
                self._estimated_state_port,
                self._nominal_state_port,
                self._nominal_input_port,
                self._feedforward_port,
            ),
            context,
            "auxiliary_controller",
        )

    def _inertia(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(M̂, M̂⁻¹): the constants, or the ones held in ``context``."""
        if self._inertia_model is None:
            return self._constants.inertia, self._constants.inverse_inertia
        return self._inertia_model.in_context(context)

    def _feedforward(self, context: Context) -> np.ndarray:
        if not self._feedforward_port.HasValue(context):
            return self._no_feedforward
        return self._feedforward_port.EvalBasicVector(context).value()

    def _terms(self, context: Context) -> np.ndarray:
        return self._terms_cache.Eval(context).values

    def _calc_actuation(self, context: Context, output) -> None:
        output.SetFromVector(self._terms(context)[self._slices["torque"]])

    def _calc_deviation(self, context: Context, output) -> None:
        output.SetFromVector(self._terms(context)[self._slices["deviation"]])

    def _calc_tube_radius(self, context: Context, output) -> None:
        output.SetAtIndex(0, self._tube.radius(self._law_time(context)))

    def _calc_tube_clipped(self, context: Context, output) -> None:
        output.SetFromVector(
            self._terms(context)[self._slices["tube_clipped"]]
        )

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        if self._sample_period is not None:
            return
        derivatives.get_mutable_vector().SetFromVector(
            self._terms(context)[self._slices["state_derivatives"]]
        )

    # ----------------------------------------------------------- growth
    def _grow_nodes(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """Adds at most one node per network (44)–(46); new weights are 0.

        The growth test max φ < Φ reads the activations of the law's own
        evaluation at this time; only a growing network computes more.
        """
        terms = self._terms(context)
        max_activations = terms[self._slices["max_activations"]]
        counts = list(self.node_counts(context))
        networks = (self._f, self._b)
        growing = networks_to_grow(networks, counts, max_activations)
        if not any(growing):
            return
        state = self._estimated_state_port.Eval(context)
        radius = terms[self._slices["tube_radius"]]
        points = (
            np.concatenate([state, terms[self._slices["deviation"]], radius]),
            state[: self._num_joints],
        )
        indices = (self._f_centers_index, self._b_centers_index)
        for slot, centers in enumerate(self._centers(context)):
            if not growing[slot]:
                continue
            point = points[slot]
            grown = grown_center(networks[slot], point, centers)
            stored = discrete_state.get_mutable_vector(indices[slot])
            width = len(point)
            for column in range(width):
                stored.SetAtIndex(counts[slot] * width + column, grown[column])
            counts[slot] += 1
        discrete_state.get_mutable_vector(
            self._node_counts_index
        ).SetFromVector(np.array(counts, dtype=float))
