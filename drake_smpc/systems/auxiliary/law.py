"""The auxiliary control law (docs/method.md eqs 27–51), compiled.

One call of ``evaluate_law`` is one evaluation of the tube controller: τ,
the weight (and identifier) derivatives, x_e, γ, the clip flag and the
growth test's largest activations, written into one preallocated buffer.
It runs at every integrator stage, where numpy's per-call overhead on 3–7
joints and ≤ 40 nodes costs far more than the arithmetic, so it is a loop
kernel written for numba and compiled ahead of time (``systems/kernels.py``:
built once per version of the kernels' sources, then imported without
numba). With ``DRAKE_SMPC_KERNELS=jit`` it is numba's ``njit`` instead,
and ``NUMBA_DISABLE_JIT=1`` then runs it as Python, for a debugger.

Everything but the signals is packed once at construction
(``pack_constants``); the named indices below say where each value sits.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from drake_smpc.config.auxiliary import AuxiliaryParams
from drake_smpc.systems.kernels import kernel

# Rows of the joint-gain table (one column per joint). POSITION_LOWER_BOUND,
# POSITION_BOUND (upper) and VELOCITY_BOUND are the constraint layer's
# limits (the constraints less its margins, docs/method.md §14.5).
K1, K2, A0, A1, EFFORT_LIMIT, F_RATES, B_RATES = range(7)
POSITION_BOUND, VELOCITY_BOUND, POSITION_LOWER_BOUND = 7, 8, 9
JOINT_GAIN_ROWS = 10


# Entries of the scalar table.
(
    TUBE_AMPLITUDE,
    TUBE_DECAY_RATE,
    TUBE_FLOOR,
    TUBE_CLIP,
    F_VARIANCE,
    B_VARIANCE,
    F_SIGMA,
    B_SIGMA,
    PREDICTION_GAIN,
    VELOCITY_BARRIER_RATE,
    POSITION_BARRIER_RATE,
    LIMIT_PREDICTION_GAIN,
    PREDICTION_GAIN_BAND,
) = range(13)
SCALARS = 13


# Entries of the layout table (integers).
F_WEIGHT_SIZE, WEIGHT_SIZE, HAS_HOFA_TERMS, ACCELERATION_FEEDBACK = range(4)
INERTIA_PRIOR, PREDICTS, CONSTRAINT_LAYER = 4, 5, 6
LAYOUT = 7


# evaluate_law's status: 0, or k when its k-th input (1-based, in argument
# order) was not finite (checks.require_finite_ports turns it into the error).
FINITE, ESTIMATED_STATE_NOT_FINITE, NOMINAL_STATE_NOT_FINITE = 0, 1, 2
NOMINAL_INPUT_NOT_FINITE, FEEDFORWARD_TORQUE_NOT_FINITE = 3, 4


def output_size(num_joints: int, state_size: int) -> int:
    """[τ (n) | ẋ_c (state_size) | x_e (2n) | γ | clipped | max φ_f |
    max φ_B]."""
    return num_joints + state_size + 2 * num_joints + 4


def output_slices(num_joints: int, state_size: int) -> dict[str, slice]:
    """Where each result sits in ``evaluate_law``'s output buffer."""
    n = num_joints
    deviation = n + state_size
    return {
        "torque": slice(0, n),
        "state_derivatives": slice(n, deviation),
        "deviation": slice(deviation, deviation + 2 * n),
        "tube_radius": slice(deviation + 2 * n, deviation + 2 * n + 1),
        "tube_clipped": slice(deviation + 2 * n + 1, deviation + 2 * n + 2),
        # The growth test's max φ of each network (44).
        "max_activations": slice(deviation + 2 * n + 2, deviation + 2 * n + 4),
    }


@kernel("b1(f8[::1])")
def all_finite(values: np.ndarray) -> bool:
    """No NaN or infinity in ``values`` (shared by the compiled laws)."""
    for value in values:
        if not math.isfinite(value):
            return False
    return True


@kernel("f8[::1](f8[:,::1], f8[::1])")
def _multiply(matrix: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """matrix @ vector, summed left to right."""
    product = np.zeros(matrix.shape[0])
    for row in range(matrix.shape[0]):
        for column in range(matrix.shape[1]):
            product[row] += matrix[row, column] * vector[column]
    return product


@kernel("f8(f8[::1], f8[::1], f8)")
def near_limit_share(
    speed: np.ndarray, speed_limit: np.ndarray, band: float
) -> float:
    """How near the fastest joint is to its speed limit (docs/method.md
    §14.5): 0 while every |speed_j| ≤ limit_j − 2w, 1 once some |speed_j| ≥
    limit_j − w, linear in between (w = ``band`` > 0). Schedules both the
    identifier's gain and the MPC's jerk rows."""
    share = 0.0
    for j in range(speed.shape[0]):
        excess = abs(speed[j]) - (speed_limit[j] - 2.0 * band)
        share = max(share, excess / band)
    return min(share, 1.0)


@kernel("f8(f8[::1], f8[::1], f8, f8, f8)")
def scheduled_prediction_gain(
    velocity: np.ndarray,
    velocity_bound: np.ndarray,
    gain: float,
    limit_gain: float,
    band: float,
) -> float:
    """The identifier's L, one for all joints (docs/method.md §14.5):
    ``gain`` while every |velocity_j| ≤ v_b,j − 2w, ``limit_gain`` once
    some |velocity_j| ≥ v_b,j − w, linear in between (v_b the layer's speed
    limits, w = ``band``). One L for all joints keeps ė_p = −L M⁻¹M̂ e_p
    stable for any M, M̂ and any schedule (V = e_pᵀM̂e_p); per-joint gains
    diag(L) are not: M⁻¹M̂ diag(L) can have eigenvalues in the right half
    plane."""
    share = near_limit_share(velocity, velocity_bound, band)
    return gain + share * (limit_gain - gain)


@kernel("UniTuple(f8, 2)(f8, f8, f8, f8, f8, f8, f8)")
def barrier_bounds(
    position: float,
    velocity: float,
    position_lower_bound: float,
    position_bound: float,
    velocity_bound: float,
    velocity_rate: float,
    position_rate: float,
) -> tuple[float, float]:
    """(lower, upper) on one joint's commanded acceleration [rad/s²] that
    keep |q̇| ≤ velocity_bound and q in [position_lower_bound,
    position_bound] (docs/method.md §14.5): the velocity barrier
    h_v = v̄ ∓ q̇ with ḣ_v ≥ −κ_v h_v, and the second-order position
    barriers h_p = q̄_max − q and q − q̄_min, ψ = ḣ_p + κ_p h_p,
    ψ̇ ≥ −κ_p ψ (±inf, no bound, for a joint without a range). Where
    they conflict (beyond both limits at once), the position barrier
    alone."""
    upper_velocity = velocity_rate * (velocity_bound - velocity)
    lower_velocity = -velocity_rate * (velocity_bound + velocity)
    squared = position_rate * position_rate
    damping = 2.0 * position_rate * velocity
    upper_position = squared * (position_bound - position) - damping
    lower_position = squared * (position_lower_bound - position) - damping
    lower = max(lower_velocity, lower_position)
    upper = min(upper_velocity, upper_position)
    if lower > upper:
        return lower_position, upper_position
    return lower, upper


@kernel("f8[::1](f8[:,::1], f8[::1])")
def _solve(matrix: np.ndarray, right: np.ndarray) -> np.ndarray:
    """matrix⁻¹ right, by Gaussian elimination with partial pivoting: the
    ≤ 7 × 7 blocks of ``allocate_torque``, without LAPACK (the compiled
    module would import SciPy for it at its first call, mid-run)."""
    n = right.shape[0]
    reduced = matrix.copy()
    values = right.copy()
    for column in range(n):
        pivot = column
        for row in range(column + 1, n):
            if abs(reduced[row, column]) > abs(reduced[pivot, column]):
                pivot = row
        if reduced[pivot, column] == 0.0:
            raise ZeroDivisionError("allocate_torque: singular inertia block")
        if pivot != column:
            for k in range(n):
                swapped = reduced[column, k]
                reduced[column, k] = reduced[pivot, k]
                reduced[pivot, k] = swapped
            swapped = values[column]
            values[column] = values[pivot]
            values[pivot] = swapped
        for row in range(column + 1, n):
            factor = reduced[row, column] / reduced[column, column]
            for k in range(column, n):
                reduced[row, k] -= factor * reduced[column, k]
            values[row] -= factor * values[column]
    solution = np.empty(n)
    for row in range(n - 1, -1, -1):
        total = values[row]
        for k in range(row + 1, n):
            total -= reduced[row, k] * solution[k]
        solution[row] = total / reduced[row, row]
    return solution


@kernel("void(f8[::1], f8[::1], f8[:,::1], f8[::1], f8[::1], f8[::1])")
def allocate_torque(
    acceleration: np.ndarray,
    learned: np.ndarray,
    inertia: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    out: np.ndarray,
) -> None:
    """τ = learned + M̂ a within [lower, upper], joints coupled through M̂.

    Where a joint's torque leaves its range it is held at the bound and its
    own acceleration a_S solves M̂_SS a_S = τ_S − learned_S − M̂_SF a_F, so
    the joints still inside their range keep the commanded a_F (clipping
    each torque alone would drive them for motion the saturated joints do
    not make). One joint at a time, the one furthest out of its range
    (relative to the range), then the torques are recomputed: a joint that
    is out of range only through a saturated joint's commanded
    acceleration is back inside once that joint's is the one it can make
    (saturating every joint out of range at once held such a joint at its
    bound, accelerating it the wrong way; docs/method.md §14.5)."""
    n = acceleration.shape[0]
    saturated = np.zeros(n, dtype=np.bool_)
    held = np.zeros(n)
    target = acceleration.copy()
    torque = learned + _multiply(inertia, target)
    for _ in range(n):
        worst = -1
        worst_excess = 0.0
        for j in range(n):
            if saturated[j]:
                continue
            excess = max(torque[j] - upper[j], lower[j] - torque[j])
            excess /= upper[j] - lower[j]
            if excess > worst_excess:
                worst, worst_excess = j, excess
        if worst < 0:
            break
        saturated[worst] = True
        held[worst] = min(max(torque[worst], lower[worst]), upper[worst])
        rows = np.flatnonzero(saturated)
        count = rows.shape[0]
        block = np.empty((count, count))
        right = np.empty(count)
        for a in range(count):
            i = rows[a]
            right[a] = held[i] - learned[i]
            for j in range(n):
                if not saturated[j]:
                    right[a] -= inertia[i, j] * target[j]
            for b in range(count):
                block[a, b] = inertia[i, rows[b]]
        solved = _solve(block, right)
        for a in range(count):
            target[rows[a]] = solved[a]
        torque = learned + _multiply(inertia, target)
        for j in range(n):
            if saturated[j]:
                torque[j] = held[j]
    for j in range(n):
        out[j] = min(max(torque[j], lower[j]), upper[j])


@kernel(
    "i8(f8, f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[:,::1],"
    " f8[:,::1], f8[:,::1], f8[:,::1], f8[:,::1], f8[::1], i8[::1], f8[::1])"
)
def evaluate_law(
    time: float,
    state: np.ndarray,
    nominal: np.ndarray,
    nominal_input: np.ndarray,
    feedforward_torque: np.ndarray,
    continuous_state: np.ndarray,
    f_centers: np.ndarray,
    b_centers: np.ndarray,
    joint_gains: np.ndarray,
    inertia: np.ndarray,
    inverse_inertia: np.ndarray,
    scalars: np.ndarray,
    layout: np.ndarray,
    out: np.ndarray,
) -> int:
    """Writes [τ | ẋ_c | x_e | γ | clipped | max φ_f | max φ_B] into
    ``out``; returns FINITE or the first input that is not finite (``out``
    is then untouched)."""
    if not all_finite(state):
        return ESTIMATED_STATE_NOT_FINITE
    if not all_finite(nominal):
        return NOMINAL_STATE_NOT_FINITE
    if not all_finite(nominal_input):
        return NOMINAL_INPUT_NOT_FINITE
    if not all_finite(feedforward_torque):
        return FEEDFORWARD_TORQUE_NOT_FINITE
    n = nominal_input.shape[0]
    f_weight_size = layout[F_WEIGHT_SIZE]
    weight_size = layout[WEIGHT_SIZE]
    predicts = layout[PREDICTS] != 0
    l_f = f_centers.shape[0]
    l_b = b_centers.shape[0]
    rates_start = n
    deviation_start = n + continuous_state.shape[0]

    # γ = amplitude e^{−rate t} + floor, γ̇ (27).
    decay = scalars[TUBE_AMPLITUDE] * math.exp(-scalars[TUBE_DECAY_RATE] * time)
    radius = decay + scalars[TUBE_FLOOR]
    radius_rate = -scalars[TUBE_DECAY_RATE] * decay

    # ρ = x_e / γ, clipped to 1 − tube_clip if |x_e| reached γ.
    limit = 1.0 - scalars[TUBE_CLIP]
    ratio = np.empty(2 * n)
    clipped = False
    for i in range(2 * n):
        deviation = state[i] - nominal[i]
        out[deviation_start + i] = deviation
        ratio[i] = deviation / radius
        if abs(ratio[i]) > limit:
            clipped = True
    if clipped:
        for i in range(2 * n):
            ratio[i] = min(max(ratio[i], -limit), limit)

    # Backstepping (28)–(41), per joint; the F̂ input X = [q; q̇; x_e; γ].
    z2 = np.empty(n)
    feedback = np.empty(n)
    nominal_acceleration = np.empty(n)
    error_signal = np.empty(n)
    prediction_error = np.empty(n)
    correction = np.empty(n)  # the identifier's L e_p [rad/s²]
    gain = scalars[PREDICTION_GAIN]
    if predicts and layout[CONSTRAINT_LAYER] != 0:
        # Scheduled on the nominal's speeds (docs/method.md §14.5).
        gain = scheduled_prediction_gain(
            nominal[n:],
            joint_gains[VELOCITY_BOUND],
            gain,
            scalars[LIMIT_PREDICTION_GAIN],
            scalars[PREDICTION_GAIN_BAND],
        )
    for j in range(n):
        chi1 = math.atanh(ratio[j])  # (28)
        chi2 = math.atanh(ratio[n + j])
        gain1 = 1.0 / (radius * (1.0 - ratio[j] * ratio[j]))  # a_j (32)
        gain2 = 1.0 / (radius * (1.0 - ratio[n + j] * ratio[n + j]))
        # β2 = γ tanh(χ2)/χ2 = γ ρ2/χ2, and γ where χ2 = 0 (35).
        beta2 = radius * (1.0 if chi2 == 0.0 else ratio[n + j] / chi2)
        # α1 = −K1 χ1 + (γ̇/γ) tanh χ1, and tanh χ1 = ρ1 (37).
        alpha1 = (radius_rate / radius) * ratio[j] - joint_gains[K1, j] * chi1
        z2[j] = chi2 - alpha1  # (33)
        feedback[j] = joint_gains[K2, j] * z2[j] + gain1 * beta2 * chi1
        error_signal[j] = gain2 * z2[j]  # e_a = a2 z (tube error)
        nominal_acceleration[j] = nominal_input[j]
        if layout[HAS_HOFA_TERMS] != 0:
            nominal_acceleration[j] = (
                nominal_input[j]
                - joint_gains[A1, j] * nominal[n + j]
                - joint_gains[A0, j] * nominal[j]
            )
        correction[j] = 0.0
        if predicts:
            prediction_error[j] = (
                state[n + j] - continuous_state[weight_size + j]
            )
            correction[j] = gain * prediction_error[j]
            feedback[j] = feedback[j] + correction[j]

    # Activations φ_f(X), φ_B(q) and the B̂ regressor φ_B ⊗ q̄̈.
    phi_f = np.empty(l_f)
    f_norm = 0.0
    f_max = 0.0
    for k in range(l_f):
        distance = 0.0
        for i in range(f_centers.shape[1]):
            if i < 2 * n:
                point = state[i]
            elif i < 4 * n:
                point = out[deviation_start + i - 2 * n]
            else:
                point = radius
            offset = f_centers[k, i] - point
            distance += offset * offset
        phi_f[k] = math.exp(-distance / (2.0 * scalars[F_VARIANCE]))
        f_norm += phi_f[k] * phi_f[k]
        f_max = max(f_max, phi_f[k])
    b_features = np.empty(l_b * n)
    b_norm = 0.0
    b_max = 0.0
    for k in range(l_b):
        distance = 0.0
        for i in range(n):
            offset = b_centers[k, i] - state[i]
            distance += offset * offset
        activation = math.exp(-distance / (2.0 * scalars[B_VARIANCE]))
        b_max = max(b_max, activation)
        for i in range(n):
            feature = activation * nominal_acceleration[i]
            b_features[k * n + i] = feature
            b_norm += feature * feature

    # τ = F̂ + B̂ q̄̈ − τ_fb (48), saturated.
    learned = np.zeros(n)
    for j in range(n):
        for k in range(l_f):
            learned[j] += phi_f[k] * continuous_state[k * n + j]
        for r in range(l_b * n):
            learned[j] += (
                b_features[r] * continuous_state[f_weight_size + r * n + j]
            )
    if layout[CONSTRAINT_LAYER] != 0:
        # τ = F̂ + B̂_net q̄̈ + M̂ (a − L e_p): the tube's acceleration
        # a = q̄̈ − (K2 z + â1 χ1) kept inside the barriers of the measured
        # state (§14.5); the identifier's −L e_p stays outside the clamp, so
        # it still cancels what the networks have not learned and the arm
        # realises a. Then allocated within the effort range that the
        # feed-forward downstream leaves.
        commanded = np.empty(n)
        lower = np.empty(n)
        upper = np.empty(n)
        for j in range(n):
            low, high = barrier_bounds(
                state[j],
                state[n + j],
                joint_gains[POSITION_LOWER_BOUND, j],
                joint_gains[POSITION_BOUND, j],
                joint_gains[VELOCITY_BOUND, j],
                scalars[VELOCITY_BARRIER_RATE],
                scalars[POSITION_BARRIER_RATE],
            )
            wanted = nominal_acceleration[j] - feedback[j] + correction[j]
            commanded[j] = min(max(wanted, low), high) - correction[j]
            lower[j] = -joint_gains[EFFORT_LIMIT, j] - feedforward_torque[j]
            upper[j] = joint_gains[EFFORT_LIMIT, j] - feedforward_torque[j]
        allocate_torque(commanded, learned, inertia, lower, upper, out)
    else:
        if layout[ACCELERATION_FEEDBACK] != 0:
            feedback = _multiply(inertia, feedback)
        for j in range(n):
            torque = learned[j] - feedback[j]
            if layout[INERTIA_PRIOR] != 0:
                prior = 0.0
                for i in range(n):
                    prior += inertia[j, i] * nominal_acceleration[i]
                torque += prior
            out[j] = min(
                max(torque, -joint_gains[EFFORT_LIMIT, j]),
                joint_gains[EFFORT_LIMIT, j],
            )

    # Adaptive laws (50)–(51); the identifier's v̂̇ (52).
    for i in range(continuous_state.shape[0]):
        out[rates_start + i] = 0.0
    f_scale = 1.0
    b_scale = 1.0
    if predicts:
        error_signal = _multiply(inertia, prediction_error)  # e_a = M̂ e_p
        f_scale = 1.0 + f_norm
        b_scale = 1.0 + b_norm
        residual = np.empty(n)
        for j in range(n):
            residual[j] = out[j] - learned[j]
        identifier = _multiply(inverse_inertia, residual)
        for j in range(n):
            out[rates_start + weight_size + j] = (
                identifier[j] + correction[j]
            )  # (52), with the gain of this joint (L, or scheduled)
    for j in range(n):
        f_rate = joint_gains[F_RATES, j] / f_scale
        b_rate = joint_gains[B_RATES, j] / b_scale
        for k in range(l_f):
            index = k * n + j
            out[rates_start + index] = -f_rate * (
                phi_f[k] * error_signal[j]
                + scalars[F_SIGMA] * continuous_state[index]
            )  # (50)
        for r in range(l_b * n):
            index = f_weight_size + r * n + j
            out[rates_start + index] = -b_rate * (
                b_features[r] * error_signal[j]
                + scalars[B_SIGMA] * continuous_state[index]
            )  # (51)
    tube = deviation_start + 2 * n
    out[tube] = radius
    out[tube + 1] = 1.0 if clipped else 0.0
    out[tube + 2] = f_max
    out[tube + 3] = b_max
    return FINITE


class LawConstants(NamedTuple):
    """The tables ``evaluate_law`` reads besides the signals."""

    joint_gains: np.ndarray  # JOINT_GAIN_ROWS × n
    inertia: np.ndarray  # M̂, n × n (zeros if no choice uses it)
    inverse_inertia: np.ndarray  # M̂⁻¹, n × n (zeros likewise)
    scalars: np.ndarray  # SCALARS
    layout: np.ndarray  # LAYOUT integers


def pack_constants(
    params: AuxiliaryParams,
    joint_tables: dict[int, np.ndarray],
    inertia: np.ndarray | None,
    weight_sizes: tuple[int, int],
) -> LawConstants:
    """``joint_tables`` maps each joint-gain row (K1, K2, ...) to its n
    values (the POSITION_* and VELOCITY_BOUND rows only with the
    constraint layer); ``weight_sizes`` is (size of Ŵ_f, size of Ŵ_f
    and Ŵ_B)."""
    n = len(joint_tables[K1])
    joint_gains = np.zeros((JOINT_GAIN_ROWS, n))
    for row, values in joint_tables.items():
        joint_gains[row] = values
    scalars = np.zeros(SCALARS)
    scalars[TUBE_AMPLITUDE] = params.tube_amplitude
    scalars[TUBE_DECAY_RATE] = params.tube_decay_rate
    scalars[TUBE_FLOOR] = params.tube_floor
    scalars[TUBE_CLIP] = params.tube_clip
    scalars[F_VARIANCE] = params.f_network.variance
    scalars[B_VARIANCE] = params.b_network.variance
    scalars[F_SIGMA] = params.f_network.sigma_modification
    scalars[B_SIGMA] = params.b_network.sigma_modification
    scalars[PREDICTION_GAIN] = params.prediction_gain
    layer = params.constraint_layer
    scalars[VELOCITY_BARRIER_RATE] = layer.velocity_rate
    scalars[POSITION_BARRIER_RATE] = layer.position_rate
    scalars[LIMIT_PREDICTION_GAIN] = layer.prediction_gain
    scalars[PREDICTION_GAIN_BAND] = layer.prediction_gain_band_rad_s
    layout = np.zeros(LAYOUT, dtype=np.int64)
    layout[F_WEIGHT_SIZE], layout[WEIGHT_SIZE] = weight_sizes
    layout[HAS_HOFA_TERMS] = bool(
        np.any(joint_tables[A0]) or np.any(joint_tables[A1])
    )
    layout[ACCELERATION_FEEDBACK] = params.feedback_units == "acceleration"
    layout[INERTIA_PRIOR] = params.inertia_prior
    layout[PREDICTS] = params.adaptation_error == "prediction"
    layout[CONSTRAINT_LAYER] = layer.enabled
    if inertia is None:
        inertia = inverse_inertia = np.zeros((n, n))
    else:
        inverse_inertia = np.linalg.inv(inertia)
    return LawConstants(
        joint_gains,
        np.ascontiguousarray(inertia, dtype=float),
        np.ascontiguousarray(inverse_inertia, dtype=float),
        scalars,
        layout,
    )


def load_compiled_law(constants: LawConstants, state_size: int) -> None:
    """Calls ``evaluate_law`` once with the argument types of the
    simulation: numba's JIT form compiles it (or loads it from numba's
    cache, ~0.3 s once per process) here, not at the first integrator
    stage."""
    n = constants.joint_gains.shape[1]
    evaluate_law(
        0.0,
        np.zeros(2 * n),
        np.zeros(2 * n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(state_size),
        np.zeros((1, 4 * n + 1)),
        np.zeros((1, n)),
        *constants,
        np.zeros(output_size(n, state_size)),
    )
