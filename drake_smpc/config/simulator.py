"""How a run integrates when its scenario states no ``simulator_config``:
the default, and the fixed step derived from its sample-and-hold signals,
its servo form and its controller's fastest mode.
"""

import math
from typing import Any, Protocol

from pydrake.systems.analysis import SimulatorConfig


class Scenario(Protocol):
    """What of a ``config.scenario.Scenario`` the derivation reads (a
    Protocol, so that this module does not import the one that calls
    it)."""

    disturbance: Any
    observation_noise: Any
    servo: Any
    simulator_config: SimulatorConfig | None


def default_simulator_config() -> SimulatorConfig:
    """Error-controlled RK3 at 1e-4 accuracy, steps ≤ 10 ms (the MPC
    period); docs/performance.md measures the alternatives."""
    return SimulatorConfig(
        integration_scheme="runge_kutta3",
        max_step_size=0.01,
        accuracy=1e-4,
        use_error_control=True,
    )


# A scenario with a sample-and-hold signal (a disturbance or noise redrawn
# every period_s) and no simulator_config integrates with this scheme at a
# fixed step: error control would restart at every redraw (docs/performance.md,
# "Performance": 0.5–0.7x real time at 1 ms against 2.5x fixed-step). RK2's
# real-axis stability bound is |hλ| ≤ 2 at the loop's fastest mode; the step
# is kept a factor 2 inside it, h ≤ 1/λ: ≤ 2 ms for the loops whose fastest
# mode stays below 500 1/s (the baselines), and 1/(λ_max (L_c + 2κ_p)) for a
# controller whose identifier can switch into a faster one near the limits
# (``AuxiliaryParams.fastest_identifier_rate_per_s``: 3120 1/s, 0.32 ms,
# for the default table; at 2 ms a user's file with waypoints at 87 % of
# the speed limit diverged, docs/experiments/integrator_agreement.py).
HELD_SIGNAL_SCHEME = "runge_kutta2"
MAX_HELD_SIGNAL_STEP_S = 0.002


def held_signal_periods(scenario: Scenario) -> dict[str, float]:
    """The sample-and-hold signals ``scenario`` has, by name, with their
    redraw periods [s]: the disturbance if its amplitude is > 0, the
    observation noise if its level is > 0."""
    periods = {}
    if scenario.disturbance.amplitude_nm > 0:
        periods["disturbance"] = scenario.disturbance.period_s
    if scenario.observation_noise.relative > 0:
        periods["observation_noise"] = scenario.observation_noise.period_s
    return periods


def held_signal_step_s(fastest_rate_per_s: float = 0.0) -> float:
    """The longest fixed RK2 step for a loop whose fastest mode is
    ``fastest_rate_per_s`` [1/s] (0: below 500 1/s)."""
    if fastest_rate_per_s <= 0.0:
        return MAX_HELD_SIGNAL_STEP_S
    return min(MAX_HELD_SIGNAL_STEP_S, 1.0 / fastest_rate_per_s)


def derived_simulator_config(
    scenario: Scenario, fastest_rate_per_s: float = 0.0
) -> SimulatorConfig:
    """The SimulatorConfig of a scenario that states none:
    ``default_simulator_config()`` for the sampled form (``servo:``; the
    controller's modes are discrete, the steps end at its ticks, and error
    control resolves the arm between them) and for a scenario without
    sample-and-hold signals; else fixed-step ``HELD_SIGNAL_SCHEME`` at the
    shortest hold period cut into equal steps ≤ ``held_signal_step_s``
    for the loop's fastest mode."""
    periods = held_signal_periods(scenario)
    if scenario.servo is not None or not periods:
        return default_simulator_config()
    period = min(periods.values())
    longest = held_signal_step_s(fastest_rate_per_s)
    steps = max(1, math.ceil(period / longest - 1e-9))
    return SimulatorConfig(
        integration_scheme=HELD_SIGNAL_SCHEME,
        max_step_size=period / steps,
        accuracy=default_simulator_config().accuracy,
        use_error_control=False,
    )


def simulator_config_choice(
    scenario: Scenario, fastest_rate_per_s: float = 0.0
) -> str:
    """Why the run integrates as it does, in one line (metrics.json)."""
    if scenario.simulator_config is not None:
        return "the scenario's simulator_config"
    periods = held_signal_periods(scenario)
    if scenario.servo is not None:
        return (
            "the default: error-controlled runge_kutta3, steps ending at "
            "the servo's ticks"
        )
    if not periods:
        return "the default: error-controlled runge_kutta3"
    name = min(periods, key=periods.get)
    step = derived_simulator_config(scenario, fastest_rate_per_s).max_step_size
    reason = f"for the {name} held every {periods[name] * 1e3:g} ms"
    if held_signal_step_s(fastest_rate_per_s) < MAX_HELD_SIGNAL_STEP_S:
        reason += (
            f" and the controller's fastest mode, {fastest_rate_per_s:.0f} 1/s"
        )
    return (
        f"derived: fixed-step {HELD_SIGNAL_SCHEME} at {step * 1e3:.3g} ms, "
        + reason
    )


