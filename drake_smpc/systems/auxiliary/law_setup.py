"""What the auxiliary controller is built from: the tube's shape, the
per-joint learning rates, the controller's inertia model M̂ and the
constraint layer's barrier limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_smpc.config.auxiliary import AuxiliaryParams, RbfNetworkParams
from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.errors import ConfigError
from drake_smpc.systems.auxiliary.law import (
    A0,
    A1,
    B_RATES,
    EFFORT_LIMIT,
    F_RATES,
    K1,
    K2,
    POSITION_BOUND,
    POSITION_LOWER_BOUND,
    VELOCITY_BOUND,
    LawConstants,
    pack_constants,
)
from drake_smpc.systems.auxiliary.rbf import gaussian_activations, new_center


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
    """One evaluation of the control law: ``auxiliary_law.evaluate_law``'s
    buffer [τ | ẋ_c | x_e | γ | clipped | max φ_f | max φ_B], updated in
    place (``auxiliary_law.output_slices`` names its parts)."""

    values: np.ndarray


@dataclass
class ActiveCenters:
    """The active rows of the F̂ and B̂ center tables (changes only when a
    node grows)."""

    f_network: np.ndarray
    b_network: np.ndarray


def joint_learning_rates(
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


def controller_inertia_model(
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


def barrier_limits(
    params: AuxiliaryParams,
    position_limit,
    velocity_limit: np.ndarray | None,
    num_joints: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The constraint layer's (position lower, position upper, speed)
    limits: the constraints less its margins (``position_limit``: ranges,
    or a symmetric limit per joint; zeros when the layer is off)."""
    layer = params.constraint_layer
    if not layer.enabled:
        zeros = np.zeros(num_joints)
        return zeros, zeros.copy(), zeros.copy()
    if position_limit is None or velocity_limit is None:
        raise ConfigError(
            "auxiliary.constraint_layer needs the joint limits "
            "(position_limit_rad=, velocity_limit_rad_s=)"
        )
    ranges = PositionRanges.of(position_limit).tightened(
        layer.position_margin_rad
    )
    speed = (
        np.asarray(velocity_limit, dtype=float) - layer.velocity_margin_rad_s
    )
    if len(ranges) != num_joints or np.any(ranges.empty):
        raise ConfigError(
            "auxiliary.constraint_layer: the position ranges less the margin "
            f"must be {num_joints} non-empty ranges, got {ranges.describe()}"
        )
    if speed.shape != (num_joints,) or np.any(speed <= 0.0):
        raise ConfigError(
            "auxiliary.constraint_layer: the velocity limits less the "
            f"margin must be {num_joints} positive values, got {speed}"
        )
    return ranges.lower, ranges.upper, speed


def padded_centers(centers: np.ndarray, capacity: int) -> np.ndarray:
    padded = np.zeros((capacity, centers.shape[1]))
    padded[: len(centers)] = centers
    return padded


def check_capacities(
    params: AuxiliaryParams, f_nodes: int, b_nodes: int
) -> None:
    """ConfigError unless each network's capacity holds its initial
    nodes."""
    for name, network, initial in (
        ("f_network", params.f_network, f_nodes),
        ("b_network", params.b_network, b_nodes),
    ):
        if network.capacity < initial:
            raise ConfigError(
                f"auxiliary.{name}.capacity ({network.capacity}) is below "
                f"its {initial} initial nodes"
            )


def law_constants(
    params: AuxiliaryParams,
    a0: np.ndarray,
    a1: np.ndarray,
    effort_limit: np.ndarray,
    inertia: np.ndarray | None,
    bounds: tuple[np.ndarray, np.ndarray, np.ndarray],
    weight_sizes: tuple[int, int],
) -> LawConstants:
    """The compiled law's constants: gains, the HOFA coefficients, effort
    limits, Γ per output joint (the columns of Ŵ_f and Ŵ_B), the barrier
    limits, M̂ and the weight layout (Ŵ_f's size, all weights' size)."""
    n = len(effort_limit)
    k1, k2 = params.joint_gains(n)
    return pack_constants(
        params,
        {
            K1: k1,
            K2: k2,
            A0: a0,
            A1: a1,
            EFFORT_LIMIT: effort_limit,
            F_RATES: joint_learning_rates(params.f_network, n),
            B_RATES: joint_learning_rates(params.b_network, n),
            POSITION_LOWER_BOUND: bounds[0],
            POSITION_BOUND: bounds[1],
            VELOCITY_BOUND: bounds[2],
        },
        inertia,
        weight_sizes,
    )


def continuous_state_label(
    index: int, labels: list[str], f_weight_size: int, weight_size: int
) -> str:
    """What continuous state ``index`` of the auxiliary controller is:
    'W_f[node k, joint j]', 'W_B[node k, q̄̈ of joint i, joint j]' (0-based
    nodes) or 'v̂ of joint j', for the joints named ``labels``."""
    n = len(labels)
    if index >= weight_size:
        return f"v̂ of {labels[index - weight_size]}"
    if index < f_weight_size:
        node, output = divmod(index, n)
        return f"W_f[node {node}, {labels[output]}]"
    row, output = divmod(index - f_weight_size, n)
    node, source = divmod(row, n)
    return f"W_B[node {node}, q̄̈ of {labels[source]}, {labels[output]}]"


def networks_to_grow(
    networks: tuple[RbfNetworkParams, ...],
    counts: list[int],
    max_activations: np.ndarray,
) -> list[bool]:
    """Which networks get a node (44): room left and max φ < Φ."""
    return [
        counts[slot] < network.capacity
        and max_activations[slot] < network.growth_threshold
        for slot, network in enumerate(networks)
    ]


def grown_center(
    network: RbfNetworkParams, point: np.ndarray, centers: np.ndarray
) -> np.ndarray:
    """The new node's center for ``point`` (45)–(46)."""
    activations = gaussian_activations(point, centers, network.variance)
    return new_center(
        point,
        centers,
        activations,
        network.growth_neighbours,
        network.center_memory,
    )
