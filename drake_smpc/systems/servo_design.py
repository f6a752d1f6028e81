"""The identifier's gains for a sampled loop (docs/method.md §15).

In the continuous design the identifier's prediction error obeys
ė_p = −λ L e_p on each eigen-direction λ of M⁻¹M̂ (docs/method.md §14.5).
Sampled every T, with the torque acting ``latency_periods`` later and the
velocity differentiated from quantised positions and low-passed, the same
loop is the discrete system that ``identifier_loop_map`` builds: its
fastest root λLT = g must stay below what the delay allows. The sampled
form lowers L and L_c until the loop at λ = ``servo_inertia_ratio`` has
an equivalent damping of at least ``servo_identifier_damping``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_smpc.config.auxiliary import AuxiliaryParams
from drake_smpc.config.scenario import ServoConfig
from drake_smpc.systems.servo import velocity_filter_pole


def identifier_loop_map(loop_gain: float, servo: ServoConfig) -> np.ndarray:
    """One servo period of the scalar identifier loop, λLT = ``loop_gain``,
    as a matrix on [v, q, q_(k−1), v_filtered, u_(k−1) … u_(k−d)]: the arm
    (v̇ = λ u, u held over the period), the sensor (``ServoSensor``'s
    differencing and low-pass, or the sampled v), the correction
    u_k = −L (y_k − v̂) with v̂ fixed, and the latency buffer."""
    period = servo.period_s
    delay = servo.latency_periods
    differentiates = servo.velocity == "differentiated"
    pole = velocity_filter_pole(servo)
    size = 4 + delay
    gain = loop_gain / period  # λL [1/s]

    def step(x: np.ndarray) -> np.ndarray:
        velocity, position, last_position, filtered = x[:4]
        buffer = list(x[4:])
        if differentiates:
            raw = (position - last_position) / period
            measured = pole * filtered + (1.0 - pole) * raw
        else:
            measured = velocity
        command = -gain * measured  # λ(−L e), e = y − v̂, v̂ = 0
        applied = buffer[-1] if delay else command
        new = [
            velocity + period * applied,
            position + period * velocity + 0.5 * period**2 * applied,
            position,
            measured if differentiates else 0.0,
        ]
        return np.array(new + ([command] + buffer[:-1] if delay else []))

    columns = [step(np.eye(size)[i]) for i in range(size)]
    return np.column_stack(columns)


# Roots that shrink by more than this factor in one period decay within a
# few periods whatever their angle; the damping criterion ignores them.
FAST_ROOT_MAGNITUDE = 0.5


def equivalent_damping(eigenvalues: np.ndarray, period_s: float) -> float:
    """The least ζ = −Re s / |s| of s = ln(z) / T over the eigenvalues z
    with |z| ≥ ``FAST_ROOT_MAGNITUDE`` that are not at 1 (a root at
    −1 < z < 0 has s = ln|z|/T + jπ/T)."""
    dampings = []
    for z in np.asarray(eigenvalues, dtype=complex):
        if abs(z) < FAST_ROOT_MAGNITUDE or abs(z - 1.0) < 1e-6:
            continue
        s = np.log(z) / period_s
        dampings.append(-s.real / abs(s))
    return min(dampings, default=1.0)


def identifier_loop_damping(loop_gain: float, servo: ServoConfig) -> float:
    """The sampled identifier loop's least equivalent damping at λLT =
    ``loop_gain`` (negative when it is unstable)."""
    eigenvalues = np.linalg.eigvals(identifier_loop_map(loop_gain, servo))
    if np.abs(eigenvalues).max() >= 1.0 + 1e-12 and not np.allclose(
        eigenvalues[np.abs(eigenvalues) >= 1.0], 1.0
    ):
        return -1.0
    return equivalent_damping(eigenvalues, servo.period_s)


def largest_loop_gain(servo: ServoConfig, damping: float) -> float:
    """The largest λLT whose sampled identifier loop keeps ``damping``
    (bisection on (0, 2]; the damping falls as the gain rises)."""
    low, high = 0.0, 2.0
    if identifier_loop_damping(1e-4, servo) < damping:
        return 0.0
    for _ in range(50):
        middle = 0.5 * (low + high)
        if identifier_loop_damping(middle, servo) >= damping:
            low = middle
        else:
            high = middle
    return low


def servo_prediction_gain_limit(
    params: AuxiliaryParams, servo: ServoConfig
) -> float:
    """The largest L [1/s] the sampled loop allows: λLT ≤ the largest loop
    gain at λ = ``servo_inertia_ratio``. (The tube feedback K2 z also acts
    on the velocity error, at up to K2/γ; counting it, as max K2/γ_floor =
    50 1/s, left L = 53 1/s at 1 kHz with 1 ms latency and joint 6 of
    ``nominal`` settled at 0.63 s instead of 0.31 s, and at 3 ms no L at
    all, where the loop without it is stable: docs/method.md §15.)"""
    loop_gain = largest_loop_gain(servo, params.servo_identifier_damping)
    return loop_gain / (params.servo_inertia_ratio * servo.period_s)


def servo_auxiliary_params(
    params: AuxiliaryParams,
    servo: ServoConfig | None,
    nominal_velocity_margin_rad_s: float = 0.0,
) -> AuxiliaryParams:
    """``params`` for the sampled loop (unchanged without ``servo``):

    - L and L_c at most ``servo_prediction_gain_limit``;
    - the constraint layer's speed limit moved in to the nominal's (its
      margin at least ``nominal_velocity_margin_rad_s``, the MPC's δ_v):
      the barrier sees the speed a delay late, and the whole gap to the
      physical limit is left for that (with the layer's 0.05 rad/s,
      ``fast-reference`` at 1 kHz with 1 ms latency ran 0.010 rad/s over
      its limit, with 0.10 rad/s 0.011 rad/s, with 0.15 none).

    The networks' learning rates stay: scaling them with L (to keep the
    identifier pair's damping L√λ/(2ω)) slowed the learning, and
    ``payload``'s steady RMSE on joint 6 rose from 8.4e-4 to 1.5e-3 rad
    (ω² ∝ L) or 2.8e-3 rad (ω ∝ L; docs/method.md §15)."""
    if servo is None:
        return params
    layer = params.constraint_layer
    layer = dataclasses.replace(
        layer,
        velocity_margin_rad_s=max(
            layer.velocity_margin_rad_s, nominal_velocity_margin_rad_s
        ),
    )
    if params.adaptation_error != "prediction":
        return dataclasses.replace(params, constraint_layer=layer)
    limit = servo_prediction_gain_limit(params, servo)
    return dataclasses.replace(
        params,
        prediction_gain=min(params.prediction_gain, limit),
        constraint_layer=dataclasses.replace(
            layer, prediction_gain=min(layer.prediction_gain, limit)
        ),
    )

__all__ = [
    "equivalent_damping",
    "identifier_loop_damping",
    "identifier_loop_map",
    "largest_loop_gain",
    "servo_auxiliary_params",
    "servo_prediction_gain_limit",
]
