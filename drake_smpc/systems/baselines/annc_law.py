"""The ANNC baseline's law (docs/method.md §7.2), compiled like the
SM-ATMPC auxiliary law (``auxiliary_law.py``): one call gives τ and Ŵ̇
into one buffer, so the controller evaluates its 64 features once per
integrator stage instead of once per output and once per derivative.
"""

from __future__ import annotations

import math

import numpy as np

from drake_smpc.systems.auxiliary.law import FINITE, all_finite
from drake_smpc.systems.kernels import kernel

# Entries of the scalar table.
POSITION_ERROR_SIGN, VARIANCE, LEARNING_RATE, SIGMA_MODIFICATION = range(4)
SCALARS = 4


# evaluate_annc's status: FINITE, or k when its k-th input (1-based) was not
# finite.
ESTIMATED_STATE_NOT_FINITE, DESIRED_STATE_NOT_FINITE = 1, 2
DESIRED_ACCELERATION_NOT_FINITE = 3


@kernel(
    "i8(f8[::1], f8[::1], f8[::1], f8[::1], f8[:,::1], f8[::1], f8[::1],"
    " f8[::1], f8[::1], f8[::1])"
)
def evaluate_annc(
    state: np.ndarray,
    desired: np.ndarray,
    acceleration: np.ndarray,
    weights: np.ndarray,
    centers: np.ndarray,
    k1: np.ndarray,
    kp: np.ndarray,
    effort_limit: np.ndarray,
    scalars: np.ndarray,
    out: np.ndarray,
) -> int:
    """Writes [τ (n) | Ŵ̇ (nodes × n, row-major)] into ``out``; returns
    FINITE or the first input that is not finite."""
    if not all_finite(state):
        return ESTIMATED_STATE_NOT_FINITE
    if not all_finite(desired):
        return DESIRED_STATE_NOT_FINITE
    if not all_finite(acceleration):
        return DESIRED_ACCELERATION_NOT_FINITE
    n = acceleration.shape[0]
    nodes = centers.shape[0]
    # z1 = q_d − q, α1 = q̇_d + K1 z1, α̇1 = q̈_d + K1 (q̇_d − q̇), z2 = α1 − q̇.
    z1 = np.empty(n)
    z2 = np.empty(n)
    network_input = np.empty(4 * n)
    for j in range(n):
        z1[j] = desired[j] - state[j]
        alpha1 = desired[n + j] + k1[j] * z1[j]
        z2[j] = alpha1 - state[n + j]
        network_input[j] = state[j]
        network_input[n + j] = state[n + j]
        network_input[2 * n + j] = alpha1
        network_input[3 * n + j] = acceleration[j] + k1[j] * (
            desired[n + j] - state[n + j]
        )
    phi = np.empty(nodes)
    for k in range(nodes):
        distance = 0.0
        for i in range(4 * n):
            offset = centers[k, i] - network_input[i]
            distance += offset * offset
        phi[k] = math.exp(-distance / (2.0 * scalars[VARIANCE]))
    # τ = sign · z1 + Kp z2 + Ŵᵀφ, saturated.
    for j in range(n):
        learned = 0.0
        for k in range(nodes):
            learned += weights[k * n + j] * phi[k]
        torque = scalars[POSITION_ERROR_SIGN] * z1[j] + kp[j] * z2[j] + learned
        out[j] = min(max(torque, -effort_limit[j]), effort_limit[j])
    # Ŵ̇ = Γ_w (φ z2ᵀ − σ_w Ŵ).
    sigma = scalars[SIGMA_MODIFICATION]
    for k in range(nodes):
        for j in range(n):
            index = k * n + j
            out[n + index] = scalars[LEARNING_RATE] * (
                phi[k] * z2[j] - sigma * weights[index]
            )
    return FINITE


def load_compiled_law(num_joints: int, nodes: int) -> None:
    """Calls ``evaluate_annc`` once with the simulation's argument types,
    before the first integrator stage (numba's JIT form compiles it
    here)."""
    n = num_joints
    evaluate_annc(
        np.zeros(2 * n),
        np.zeros(2 * n),
        np.zeros(n),
        np.zeros(nodes * n),
        np.zeros((nodes, 4 * n)),
        np.zeros(n),
        np.zeros(n),
        np.ones(n),
        np.ones(SCALARS),
        np.zeros(n + nodes * n),
    )
