"""The identifier's gains for a sampled loop (docs/method.md §15).

In the continuous design the identifier's prediction error obeys
ė_p = −λ L e_p on each eigen-direction λ of M⁻¹M̂ (docs/method.md §14.5).
Sampled every T, with the torque acting ``latency_periods`` later and the
velocity differentiated from quantised positions and low-passed, the same
loop is the discrete system that ``identifier_loop_map`` builds: its
fastest root λLT = g must stay below what the delay allows. The sampled
form lowers L and L_c until the loop at λ = ``inertia_ratio_max`` has
an equivalent damping of at least ``servo_identifier_damping``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_smpc.config.auxiliary import AuxiliaryParams, RbfNetworkParams
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import ServoConfig
from drake_smpc.errors import ConfigError
from drake_smpc.systems.contract import ControllerSetting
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


def servo_speed_gain_budget(
    params: AuxiliaryParams, servo: ServoConfig
) -> float:
    """g*/(λ_max T) [1/s]: the largest gain on the measured speed the
    sampled loop allows at λ = ``inertia_ratio_max`` (the identifier's L
    away from the limits; L_c and the barriers' together near them)."""
    loop_gain = largest_loop_gain(servo, params.servo_identifier_damping)
    return loop_gain / (params.inertia_ratio_max * servo.period_s)


def servo_prediction_gain_limits(
    params: AuxiliaryParams, servo: ServoConfig, budget: float | None = None
) -> tuple[float, float]:
    """The largest (L, L_c) [1/s] the sampled loop allows: λLT ≤ the
    largest loop gain g* at λ = ``inertia_ratio_max``; near the limits,
    where a barrier of the constraint layer binds, its gain on the
    measured speed (``barrier_speed_gain``: max(κ_v, 2κ_p)) acts beside
    L_c, so λ(L_c + max(κ_v, 2κ_p))T ≤ g*. ``budget``: the
    ``servo_speed_gain_budget`` when already known. (With L_c = L there,
    at 1 kHz with 1 ms latency 5 of the constraint study's 200 draws
    oscillated at ~110 Hz on a wrist held at its speed limit and 2
    diverged; counting κ_v = 30 alone, 2 of seed 13's 100 draws diverged
    at ~170 Hz with joints on their position barriers, 2κ_p = 40. The tube
    feedback K2 z also acts on the velocity error, but counted in the
    budget it left L = 53 1/s and slowed settling, and at 3 periods of
    latency no L at all, where the loop is stable without it:
    docs/method.md §15.)"""
    if budget is None:
        budget = servo_speed_gain_budget(params, servo)
    return budget, budget - params.constraint_layer.barrier_speed_gain


def servo_setting(setting: ControllerSetting) -> ControllerSetting:
    """``setting`` with the parameter table of its sampled form
    (``servo_controller_params``); itself without ``servo``."""
    if setting.servo is None:
        return setting
    return dataclasses.replace(
        setting, params=servo_controller_params(setting.params, setting.servo)
    )


def servo_controller_params(
    params: ControllerParams, servo: ServoConfig | None
) -> ControllerParams:
    """The parameter table for the sampled loop (``params`` itself without
    ``servo``; docs/method.md §15):

    - L and L_c at most ``servo_prediction_gain_limits`` (L_c may then be
      below L: the identifier's gain falls near the limits, where the
      barrier's adds to it);
    - each network's learning rate ω² at most what keeps the identifier
      pair's damping L√λ/(2ω) ≥ ``servo_learning_damping`` at λ =
      ``inertia_ratio_min`` (``_damped_learning``);
    - the speed margin of the nominal (δ_v) and of the constraint layer
      at least ``servo_speed_margin``: how far the arm runs past a speed
      the barrier holds, with the lowered gains.
    """
    if servo is None:
        return params
    check_servo_periods(params, servo)
    auxiliary = params.auxiliary
    if not auxiliary.inertia_estimate_kg_m2:
        # λ of M(q)⁻¹M̂ stays in the designed range only when M̂ follows
        # the configuration (a constant M̂ reached λ = 9.3 on seed 13's
        # draw 9, far from q_d(0), and the loop oscillated at ~170 Hz).
        auxiliary = dataclasses.replace(
            auxiliary, inertia_model="configuration"
        )
    budget = servo_speed_gain_budget(auxiliary, servo)
    if budget <= 0.0:
        raise ConfigError(
            f"servo: at period_s {servo.period_s:g} with latency_s "
            f"{servo.latency_s:g} no gain on the measured speed keeps the "
            "sampled loop's damping at auxiliary.servo_identifier_damping "
            f"({auxiliary.servo_identifier_damping:g}); shorten the period "
            "or the latency"
        )
    auxiliary = _shared_barriers(auxiliary, budget)
    layer = auxiliary.constraint_layer
    if auxiliary.adaptation_error == "prediction":
        limit, limit_near = servo_prediction_gain_limits(
            auxiliary, servo, budget
        )
        gain = min(auxiliary.prediction_gain, limit)
        auxiliary = dataclasses.replace(
            auxiliary,
            prediction_gain=gain,
            f_network=_damped_learning(auxiliary, auxiliary.f_network, gain),
            b_network=_damped_learning(auxiliary, auxiliary.b_network, gain),
            constraint_layer=dataclasses.replace(
                layer, prediction_gain=min(layer.prediction_gain, limit_near)
            ),
        )
    margin = servo_speed_margin(auxiliary, params.mpc.velocity_margin_rad_s)
    auxiliary = dataclasses.replace(
        auxiliary,
        constraint_layer=dataclasses.replace(
            auxiliary.constraint_layer, velocity_margin_rad_s=margin
        ),
    )
    return dataclasses.replace(
        params,
        auxiliary=auxiliary,
        mpc=dataclasses.replace(params.mpc, velocity_margin_rad_s=margin),
    )


def _shared_barriers(
    auxiliary: AuxiliaryParams, budget: float
) -> AuxiliaryParams:
    """κ_v and κ_p scaled down so that the barriers take at most
    ``servo_barrier_share`` of the speed-gain ``budget`` the sampled loop
    allows (at 1 kHz with 3 ms latency they took 40 of 54 1/s, L_c = 14
    was left, and 24 of the study's first 50 draws broke the speed limit
    by up to 3.7 rad/s; with a share of 0.4, 5 of the 6 worst of them kept
    it)."""
    layer = auxiliary.constraint_layer
    gain = layer.barrier_speed_gain
    share = auxiliary.servo_barrier_share * budget
    if gain <= share:
        return auxiliary
    scale = share / gain
    return dataclasses.replace(
        auxiliary,
        constraint_layer=dataclasses.replace(
            layer,
            velocity_rate=layer.velocity_rate * scale,
            position_rate=layer.position_rate * scale,
        ),
    )


def check_servo_periods(params: ControllerParams, servo: ServoConfig) -> None:
    """ConfigError unless every periodic part of the tube MPCs runs every
    so many servo ticks (inside the servo program)."""
    auxiliary = params.auxiliary
    for name, period in (
        ("mpc.period_s", params.mpc.period_s),
        ("auxiliary.node_growth_period_s", auxiliary.node_growth_period_s),
        (
            "auxiliary.inertia_update_period_s",
            auxiliary.inertia_update_period_s,
        ),
    ):
        ticks = period / servo.period_s
        if abs(ticks - round(ticks)) > 1e-9:
            raise ConfigError(
                f"{name} ({period:g}) must be a whole number of "
                f"servo.period_s ({servo.period_s:g}): it runs inside the "
                "servo program, every so many ticks"
            )


def servo_speed_margin(
    auxiliary: AuxiliaryParams, nominal_margin_rad_s: float
) -> float:
    """The speed margin δ [rad/s] of the sampled loop's nominal and layer:
    where a barrier binds, the arm runs ahead of its commanded motion by
    ≈ d / (λ (L_c + max(κ_v, 2κ_p))) after a coupling disturbance d
    (docs/method.md §14.5), slowest at λ = ``inertia_ratio_min``; d =
    ``servo_coupling_acceleration``. The continuous design's L_c = 1000
    1/s gives 0.037 rad/s there, inside its layer's 0.05; at 1 kHz with
    1 ms latency (L_c = 63 1/s) 0.37 rad/s. At least the nominal's δ_v and
    the layer's own margin."""
    layer = auxiliary.constraint_layer
    gain = layer.prediction_gain if layer.enabled else auxiliary.prediction_gain
    rate = layer.barrier_speed_gain
    running_ahead = auxiliary.servo_coupling_acceleration / (
        auxiliary.inertia_ratio_min * (gain + rate)
    )
    return max(nominal_margin_rad_s, layer.velocity_margin_rad_s, running_ahead)


def _damped_learning(
    params: AuxiliaryParams, network: RbfNetworkParams, gain: float
) -> RbfNetworkParams:
    """``network`` with ω² ≤ (L√λ_min / (2ζ))², ζ the
    ``servo_learning_damping`` of the identifier pair s² + λLs + λω²."""
    root = gain * math.sqrt(params.inertia_ratio_min)
    largest = (root / (2.0 * params.servo_learning_damping)) ** 2
    if network.learning_rate <= largest:
        return network
    return dataclasses.replace(network, learning_rate=largest)


__all__ = [
    "equivalent_damping",
    "identifier_loop_damping",
    "identifier_loop_map",
    "largest_loop_gain",
    "servo_speed_gain_budget",
    "check_servo_periods",
    "servo_controller_params",
    "servo_setting",
    "servo_speed_margin",
    "servo_prediction_gain_limits",
]
