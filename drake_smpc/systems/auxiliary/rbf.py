"""Gaussian RBF networks with node growth (docs/method.md §5).

Pure numpy helpers, shared by the SM-ATMPC auxiliary controller and the
baselines: activations φ_j(ξ) = exp(−‖ξ − c_j‖² / (2σ²)), the node-growth
rule (44)–(46), and the paper's initial center grids.
"""

from __future__ import annotations

import numpy as np

from drake_smpc.errors import ConfigError


def gaussian_activations(
    point: np.ndarray, centers: np.ndarray, variance: float
) -> np.ndarray:
    """φ_j = exp(−‖ξ − c_j‖² / (2σ²)) for each row c_j of ``centers``."""
    offsets = centers - point
    return np.exp(-np.einsum("ij,ij->i", offsets, offsets) / (2.0 * variance))


def new_center(
    point: np.ndarray,
    centers: np.ndarray,
    activations: np.ndarray,
    neighbours: int,
    memory: float,
) -> np.ndarray:
    """c_{l+1} = (1 − o) ξ + o c̄, c̄ the mean of the m strongest (44)–(45)."""
    count = min(neighbours, len(centers))
    strongest = np.argpartition(-activations, count - 1)[:count]
    mean_center = centers[strongest].mean(axis=0)
    return (1.0 - memory) * point + memory * mean_center


def f_network_input_size(num_joints: int) -> int:
    """X = [q; q̇; x_e1; x_e2; γ] (docs/method.md §5.1): 4n + 1."""
    return 4 * num_joints + 1


def paper_f_network_centers(num_joints: int) -> np.ndarray:
    """The 8 initial F̂ centers of docs/method.md §5.1 (literal reading).

    (q_1, q_2, q_3) ∈ {±1}³, q̇_1 = −1, q̇_2 = +1, every other coordinate 0.
    For more than three joints the extra coordinates are 0 too.
    """
    if num_joints < 2:
        raise ConfigError("the F-network center grid needs at least 2 joints")
    size = f_network_input_size(num_joints)
    corners = np.array(
        [[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)],
        dtype=float,
    )
    centers = np.zeros((8, size))
    joints = min(3, num_joints)
    centers[:, :joints] = corners[:, :joints]
    centers[:, num_joints] = -1.0
    centers[:, num_joints + 1] = 1.0
    return centers


def paper_b_network_centers(num_joints: int) -> np.ndarray:
    """The 2 initial B̂ centers [−1.6, 1.6] × 0 × … × 0 (docs/method.md §5.1)."""
    centers = np.zeros((2, num_joints))
    centers[:, 0] = (-1.6, 1.6)
    return centers
