"""Node-adaptive RBF auxiliary (tube) controller (docs/method.md §4–§5).

The deviation x_e = x − x̄ between the arm and the nominal model is kept
inside the tube |x_e| < γ(t) by an artanh transform (28), backstepping
(33)–(41) and two adaptive RBF networks, F̂(X) for the unknown dynamics and
B̂(q) for the inertia, whose weights are continuous state (50)–(51).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    Context,
    DiscreteValues,
    LeafSystem,
    ValueProducer,
)

from drake_smpc.checks import require_finite
from drake_smpc.config import AuxiliaryParams, RbfNetworkParams
from drake_smpc.errors import ConfigError
from drake_smpc.rbf import (
    gaussian_activations,
    new_center,
    paper_b_network_centers,
    paper_f_network_centers,
)


@dataclass
class TubeShape:
    """γ(t) = amplitude e^{−rate t} + floor (docs/method.md §4.2, PAPER)."""

    amplitude: float
    rate: float
    floor: float

    def radius(self, time: float) -> float:
        return self.radius_and_rate(time)[0]

    def radius_and_rate(self, time: float) -> tuple[float, float]:
        """(γ, γ̇) at ``time``, from one exponential."""
        decay = self.amplitude * math.exp(-self.rate * time)
        return decay + self.floor, -self.rate * decay


@dataclass
class AuxiliaryTerms:
    """Everything one evaluation of the control law produces."""

    torque: np.ndarray
    weight_derivatives: np.ndarray
    deviation: np.ndarray
    tube_radius: float
    tube_clipped: bool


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
    (``tube``). M̂ is the constant inertia estimate given at construction.

    Inputs:
        estimated_state: measured x = [q; q̇], size 2n [rad, rad/s].
        nominal_state: x̄ = [q̄; q̄̇] of the HOFA model, size 2n.
        nominal_input: τ̄ from the MPC, size n [rad/s²].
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
            joint velocity v̂ (n) [rad/s].
        discrete: F̂ centers (capacity_f × (4n+1)), B̂ centers
            (capacity_B × n), active node counts [l_f, l_B]. The growth rule
            (44)–(46) runs every ``node_growth_period_s``.
    """

    def __init__(
        self,
        params: AuxiliaryParams,
        a0: np.ndarray,
        a1: np.ndarray,
        effort_limit_nm: np.ndarray,
        inertia_estimate: np.ndarray | None = None,
    ) -> None:
        """``inertia_estimate``: M̂ (n × n, kg·m²); needed unless
        ``params.inertia_estimate_kg_m2`` gives it or the v1 choices
        (torque feedback, no prior, tube error) use none."""
        super().__init__()
        n = len(effort_limit_nm)
        self._num_joints = n
        self._params = params
        self._a0 = np.asarray(a0, dtype=float)
        self._a1 = np.asarray(a1, dtype=float)
        self._effort_limit = np.asarray(effort_limit_nm, dtype=float)
        self._k1 = np.asarray(params.k1, dtype=float)
        self._k2 = np.asarray(params.k2, dtype=float)
        self._tube = TubeShape(
            params.tube_amplitude, params.tube_decay_rate, params.tube_floor
        )
        self._f = params.f_network
        self._b = params.b_network
        self._has_hofa_terms = bool(np.any(self._a0) or np.any(self._a1))
        self._acceleration_feedback = params.feedback_units == "acceleration"
        self._inertia_prior = params.inertia_prior
        self._predicts = params.adaptation_error == "prediction"
        self._inertia = _inertia_estimate(params, inertia_estimate, n)
        self._inverse_inertia = (
            np.linalg.inv(self._inertia) if self._inertia is not None else None
        )
        f_centers = paper_f_network_centers(n)
        b_centers = paper_b_network_centers(n)
        for name, network, initial in (
            ("f_network", self._f, f_centers),
            ("b_network", self._b, b_centers),
        ):
            if network.capacity < len(initial):
                raise ConfigError(
                    f"auxiliary.{name}.capacity ({network.capacity}) is below "
                    f"its {len(initial)} initial nodes"
                )
        self._f_weight_size = self._f.capacity * n
        self._b_weight_size = self._b.capacity * n * n
        # Γ per output joint (the columns of Ŵ_f and Ŵ_B).
        self._f_rates = _joint_learning_rates(self._f, n)
        self._b_rates = _joint_learning_rates(self._b, n)

        self._estimated_state_port = self.DeclareVectorInputPort(
            "estimated_state", 2 * n
        )
        self._nominal_state_port = self.DeclareVectorInputPort(
            "nominal_state", 2 * n
        )
        self._nominal_input_port = self.DeclareVectorInputPort(
            "nominal_input", n
        )
        self._weight_size = self._f_weight_size + self._b_weight_size
        self.DeclareContinuousState(
            self._weight_size + (n if self._predicts else 0)
        )
        self._f_centers_index = self.DeclareDiscreteState(
            _padded(f_centers, self._f.capacity).reshape(-1)
        )
        self._b_centers_index = self.DeclareDiscreteState(
            _padded(b_centers, self._b.capacity).reshape(-1)
        )
        self._node_counts_index = self.DeclareDiscreteState(
            np.array([len(f_centers), len(b_centers)], dtype=float)
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=params.node_growth_period_s,
            offset_sec=0.0,
            update=self._grow_nodes,
        )
        self._terms_cache = self.DeclareCacheEntry(
            description="auxiliary control terms",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(
                    AuxiliaryTerms(
                        np.zeros(n), np.zeros(0), np.zeros(2 * n), 0.0, False
                    )
                ).Clone,
                calc=self._calc_terms,
            ),
            prerequisites_of_calc={
                self.time_ticket(),
                self.xc_ticket(),
                self.xd_ticket(),
                self._estimated_state_port.ticket(),
                self._nominal_state_port.ticket(),
                self._nominal_input_port.ticket(),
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
            prerequisites_of_calc={self.time_ticket()},
        )
        self.DeclareStateOutputPort("node_counts", self._node_counts_index)
        self.DeclareVectorOutputPort(
            "tube_clipped",
            1,
            self._calc_tube_clipped,
            prerequisites_of_calc=terms,
        )

    # ------------------------------------------------------------ access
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
            context.get_continuous_state_vector().CopyToVector()
        )
        l_f, l_b = self.node_counts(context)
        return f_weights[:l_f], b_weights[: l_b * self._num_joints]

    def weight_name(
        self, index: int, joint_labels: list[str] | None = None
    ) -> str:
        """What continuous state ``index`` is: 'W_f[node k, joint j]' or
        'W_B[node k, q̄̈ of joint i, joint j]' (0-based nodes; joints by
        ``joint_labels``, else by position 0..n−1)."""
        n = self._num_joints
        labels = joint_labels or [str(joint) for joint in range(n)]
        if len(labels) != n:
            raise ValueError(f"need {n} joint labels, got {len(labels)}")
        if not 0 <= index < self.num_continuous_states():
            raise IndexError(f"no continuous state {index}")
        if index >= self._weight_size:
            return f"v̂ of {labels[index - self._weight_size]}"
        if index < self._f_weight_size:
            node, output = divmod(index, n)
            return f"W_f[node {node}, {labels[output]}]"
        row, output = divmod(index - self._f_weight_size, n)
        node, source = divmod(row, n)
        return f"W_B[node {node}, q̄̈ of {labels[source]}, {labels[output]}]"

    def _split_weights(
        self, weights: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        n = self._num_joints
        f_weights = weights[: self._f_weight_size].reshape(-1, n)
        b_weights = weights[self._f_weight_size : self._weight_size]
        return f_weights, b_weights.reshape(-1, n)

    def set_initial_velocity(
        self, context: Context, velocity: np.ndarray
    ) -> None:
        """v̂(0) = q̇(0) for the identifier (nothing without one)."""
        if self._predicts:
            state = context.get_mutable_continuous_state_vector()
            for joint, value in enumerate(velocity):
                state.SetAtIndex(self._weight_size + joint, value)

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
    def _states(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(measured x, nominal x̄), both checked finite."""
        name = "auxiliary_controller"
        state = require_finite(
            self._estimated_state_port.Eval(context), "estimated_state", name
        )
        nominal = require_finite(
            self._nominal_state_port.Eval(context), "nominal_state", name
        )
        return state, nominal

    @staticmethod
    def _network_input(
        state: np.ndarray, deviation: np.ndarray, radius: float
    ) -> np.ndarray:
        """X = [q; q̇; x_e1; x_e2; γ] (docs/method.md §5.1)."""
        return np.concatenate([state, deviation, [radius]])

    def _calc_terms(self, context: Context, value: AbstractValue) -> None:
        # Written for speed (it runs at every integrator stage): few numpy
        # calls on small arrays, the cached object updated in place.
        n = self._num_joints
        state, nominal = self._states(context)
        nominal_input = require_finite(
            self._nominal_input_port.Eval(context),
            "nominal_input",
            "auxiliary_controller",
        )
        radius, radius_rate = self._tube.radius_and_rate(context.get_time())
        deviation = state - nominal
        ratio = deviation / radius
        limit = 1.0 - self._params.tube_clip
        clipped = bool(np.abs(ratio).max() > limit)
        if clipped:
            ratio = np.clip(ratio, -limit, limit)
        chi = np.arctanh(ratio)  # (28)
        chi1, chi2 = chi[:n], chi[n:]
        gain = 1.0 / (radius * (1.0 - ratio * ratio))  # a_j (32)
        # β2 = γ tanh(χ2)/χ2 = γ ρ2/χ2, and γ where χ2 = 0 (35).
        zero = chi2 == 0.0
        beta2 = radius * np.where(
            zero, 1.0, ratio[n:] / np.where(zero, 1.0, chi2)
        )
        # α1 = −K1 χ1 + (γ̇/γ) tanh χ1, and tanh χ1 = ρ1 (37).
        alpha1 = (radius_rate / radius) * ratio[:n] - self._k1 * chi1
        z2 = chi2 - alpha1  # (33)
        nominal_acceleration = nominal_input
        if self._has_hofa_terms:
            nominal_acceleration = (
                nominal_input - self._a1 * nominal[n:] - self._a0 * nominal[:n]
            )

        f_centers, b_centers = self._centers(context)
        l_f, l_b = len(f_centers), len(b_centers)
        weights = context.get_continuous_state_vector().CopyToVector()
        active_f = weights[: l_f * n].reshape(l_f, n)
        b_start = self._f_weight_size
        active_b = weights[b_start : b_start + l_b * n * n].reshape(-1, n)

        phi_f = gaussian_activations(
            self._network_input(state, deviation, radius),
            f_centers,
            self._f.variance,
        )
        phi_b = gaussian_activations(state[:n], b_centers, self._b.variance)
        b_features = (phi_b[:, None] * nominal_acceleration).reshape(-1)
        learned = phi_f @ active_f + b_features @ active_b
        feedback = self._k2 * z2 + gain[:n] * beta2 * chi1
        if self._predicts:
            # The identifier's correction L e_p is fed back too, so that the
            # arm follows the commanded acceleration up to a type-2 residual.
            prediction_error = state[n:] - weights[self._weight_size :]
            feedback = feedback + self._params.prediction_gain * (
                prediction_error
            )
        if self._acceleration_feedback:
            feedback = self._inertia @ feedback
        torque = learned - feedback  # (48)
        if self._inertia_prior:
            torque = torque + self._inertia @ nominal_acceleration
        torque = np.minimum(
            np.maximum(torque, -self._effort_limit), self._effort_limit
        )

        rates = np.zeros_like(weights)
        f_rates, b_rates = self._f_rates, self._b_rates
        if self._predicts:
            error_signal = self._inertia @ prediction_error  # e_a = M̂ e_p
            f_rates = f_rates / (1.0 + phi_f @ phi_f)
            b_rates = b_rates / (1.0 + b_features @ b_features)
            rates[self._weight_size :] = (
                self._inverse_inertia @ (torque - learned)
                + self._params.prediction_gain * prediction_error
            )  # the identifier's v̂̇
        else:
            error_signal = gain[n:] * z2  # e_a = a2 z
        rates[: l_f * n] = (
            -f_rates
            * (
                phi_f[:, None] * error_signal
                + self._f.sigma_modification * active_f
            )
        ).reshape(-1)  # (50)
        rates[b_start : b_start + l_b * n * n] = (
            -b_rates
            * (
                b_features[:, None] * error_signal
                + self._b.sigma_modification * active_b
            )
        ).reshape(-1)  # (51)
        terms = value.get_mutable_value()
        terms.torque = torque
        terms.weight_derivatives = rates
        terms.deviation = deviation
        terms.tube_radius = radius
        terms.tube_clipped = clipped

    def _terms(self, context: Context) -> AuxiliaryTerms:
        return self._terms_cache.Eval(context)

    def _calc_actuation(self, context: Context, output) -> None:
        output.SetFromVector(self._terms(context).torque)

    def _calc_deviation(self, context: Context, output) -> None:
        output.SetFromVector(self._terms(context).deviation)

    def _calc_tube_radius(self, context: Context, output) -> None:
        output.SetAtIndex(0, self._tube.radius(context.get_time()))  # (27)

    def _calc_tube_clipped(self, context: Context, output) -> None:
        output.SetAtIndex(0, float(self._terms(context).tube_clipped))

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        derivatives.get_mutable_vector().SetFromVector(
            self._terms(context).weight_derivatives
        )

    # ----------------------------------------------------------- growth
    def _grow_nodes(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """Adds at most one node per network (44)–(46); new weights are 0."""
        state, nominal = self._states(context)
        radius = self._tube.radius(context.get_time())
        network_input = self._network_input(state, state - nominal, radius)
        positions = state[: self._num_joints]
        f_centers, b_centers = self._centers(context)
        counts = [len(f_centers), len(b_centers)]
        for slot, (network, centers, point, index) in enumerate(
            (
                (self._f, f_centers, network_input, self._f_centers_index),
                (self._b, b_centers, positions, self._b_centers_index),
            )
        ):
            grown = _grown_center(network, centers, point)
            if grown is None:
                continue
            row = counts[slot]
            stored = discrete_state.get_mutable_vector(index)
            width = len(point)
            for column in range(width):
                stored.SetAtIndex(row * width + column, grown[column])
            counts[slot] += 1
        discrete_state.get_mutable_vector(
            self._node_counts_index
        ).SetFromVector(np.array(counts, dtype=float))


def _grown_center(
    network: RbfNetworkParams, centers: np.ndarray, point: np.ndarray
) -> np.ndarray | None:
    """The new center if the growth test max φ < Φ fires and room is left."""
    if len(centers) >= network.capacity:
        return None
    activations = gaussian_activations(point, centers, network.variance)
    if activations.max() >= network.growth_threshold:
        return None
    return new_center(
        point,
        centers,
        activations,
        network.growth_neighbours,
        network.center_memory,
    )


def _joint_learning_rates(
    network: RbfNetworkParams, num_joints: int
) -> np.ndarray:
    """Γ_j = Γ × scale_j for each output joint (scale 1 if none given)."""
    scale = network.joint_learning_rate_scale or [1.0] * num_joints
    if len(scale) != num_joints:
        raise ConfigError(
            f"joint_learning_rate_scale needs {num_joints} entries, got "
            f"{len(scale)}"
        )
    return network.learning_rate * np.asarray(scale, dtype=float)


def needs_inertia_model(params: AuxiliaryParams) -> bool:
    """Whether the controller must be given M̂ from a model of the arm: some
    choice uses M̂ and ``inertia_estimate_kg_m2`` does not give it."""
    uses_inertia = (
        params.feedback_units == "acceleration"
        or params.inertia_prior
        or params.adaptation_error == "prediction"
    )
    return uses_inertia and not params.inertia_estimate_kg_m2


def _inertia_estimate(
    params: AuxiliaryParams, given: np.ndarray | None, num_joints: int
) -> np.ndarray | None:
    """M̂: ``params.inertia_estimate_kg_m2`` as a diagonal, else ``given``;
    None when no choice needs one."""
    if params.inertia_estimate_kg_m2:
        return np.diag(np.asarray(params.inertia_estimate_kg_m2, dtype=float))
    if given is None:
        if needs_inertia_model(params):
            raise ConfigError(
                "auxiliary: these choices need an inertia estimate M̂ "
                "(auxiliary.inertia_estimate_kg_m2, or inertia_estimate=)"
            )
        return None
    inertia = np.asarray(given, dtype=float)
    if inertia.shape != (num_joints, num_joints):
        raise ConfigError(
            f"auxiliary: inertia estimate of shape {inertia.shape}, expected "
            f"({num_joints}, {num_joints})"
        )
    if not np.allclose(inertia, inertia.T) or np.any(
        np.linalg.eigvalsh(inertia) <= 0.0
    ):
        raise ConfigError(
            "auxiliary: the inertia estimate must be symmetric positive "
            "definite"
        )
    return inertia


def _padded(centers: np.ndarray, capacity: int) -> np.ndarray:
    padded = np.zeros((capacity, centers.shape[1]))
    padded[: len(centers)] = centers
    return padded
