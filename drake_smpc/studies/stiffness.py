"""Why a closed loop needs small integrator steps: its fastest modes.

An explicit integrator (Drake's default error-controlled RK3) is stable
only while h·λ lies inside its stability region for every eigenvalue λ of
the closed loop's Jacobian ∂ẋ/∂x; past that, error control shrinks the
step whatever the accuracy asked for. This module linearises a running
closed loop by central differences of the diagram's time derivatives (time,
inputs and discrete state held), names the states its fastest modes live
in, and gives the largest stable RK3 step for each, next to the steps the
integrator really took. ``drake-smpc bench`` reports it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, Diagram, EventStatus

from drake_smpc.closed_loop.diagram import (
    ClosedLoop,
    build_closed_loop,
)
from drake_smpc.closed_loop.registry import SM_ATMPC
from drake_smpc.closed_loop.simulation import make_simulator
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import Scenario
from drake_smpc.errors import ConfigError
from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)
from drake_smpc.systems.hofa_model import HofaNominalModel

# How far along a ray of the complex plane the RK3 stability region is
# searched (it ends before |z| = 2.6 in every direction) and how finely.
_RAY_LENGTH = 3.0
_RAY_SAMPLES = 30001


def rk3_stability_bound(eigenvalue: complex) -> float:
    """The largest step h for which RK3 is stable on the mode λ.

    Every three-stage, third-order Runge–Kutta method has the stability
    function R(z) = 1 + z + z²/2 + z³/6; the bound is the first h at which
    |R(hλ)| exceeds 1 (2.5127/|λ| on the negative real axis, √3/|λ| on the
    imaginary one). Modes with Re λ ≥ 0 grow in the true dynamics too; no
    step bound applies (inf).
    """
    value = complex(eigenvalue)
    if value.real >= 0.0:
        return float("inf")
    direction = value / abs(value)
    distance = np.linspace(0.0, _RAY_LENGTH, _RAY_SAMPLES)
    z = distance * direction
    growth = np.abs(1.0 + z + z**2 / 2.0 + z**3 / 6.0)
    outside = np.nonzero(growth > 1.0 + 1e-12)[0]
    # Skip the first sample (z = 0, |R| = 1 up to rounding).
    outside = outside[outside > 0]
    first = distance[outside[0]] if len(outside) else _RAY_LENGTH
    return float(first / abs(value))


def leaf_systems(diagram: Diagram) -> list:
    """The leaf systems of ``diagram`` in its state order (subdiagrams,
    such as the SM-ATMPC controller, are opened)."""
    leaves = []
    for system in diagram.GetSystems():
        if isinstance(system, Diagram):
            leaves += leaf_systems(system)
        else:
            leaves.append(system)
    return leaves


def continuous_state_names(closed_loop: ClosedLoop) -> list[str]:
    """One readable name per entry of the diagram's continuous state."""
    names: list[str] = []
    joints = closed_loop.joint_labels
    for system in leaf_systems(closed_loop.diagram):
        count = system.num_continuous_states()
        if count == 0:
            continue
        label = system.get_name()
        if isinstance(system, MultibodyPlant):
            local = list(system.GetStateNames(False))
        elif isinstance(system, NodeAdaptiveAuxiliaryController):
            local = [
                system.weight_name(index, joints) for index in range(count)
            ]
        elif isinstance(system, HofaNominalModel):
            local = [f"q̄ of {joint}" for joint in joints]
            local += [f"q̄̇ of {joint}" for joint in joints]
        else:
            local = [f"x[{index}]" for index in range(count)]
        names += [f"{label}: {name}" for name in local]
    return names


def require_continuous_plant(scenario: Scenario) -> None:
    """ConfigError for a discrete plant (``plant.time_step_s`` > 0): the
    modes linearise the arm's continuous state."""
    if scenario.plant.time_step_s > 0.0:
        raise ConfigError(
            "modes need the continuous plant (plant.time_step_s: 0); a "
            "discrete plant has no continuous state to linearise"
        )


def jacobian(
    diagram: Diagram, context: Context, relative_step: float = 1e-6
) -> np.ndarray:
    """∂ẋ/∂x of the continuous state by central differences.

    ``context`` is not changed (a clone is perturbed).
    """
    state = context.get_continuous_state_vector().CopyToVector()
    probe = context.Clone()
    columns = []
    for index in range(len(state)):
        step = relative_step * max(1.0, abs(state[index]))
        rates = []
        for sign in (1.0, -1.0):
            perturbed = state.copy()
            perturbed[index] += sign * step
            probe.SetContinuousState(perturbed)
            rates.append(diagram.EvalTimeDerivatives(probe).CopyToVector())
        columns.append((rates[0] - rates[1]) / (2.0 * step))
    return np.column_stack(columns)


# Issue acceptance: oscillatory modes slower than this must be well damped
# (the faster ones are the integrator's concern, not the user's).
ACCEPTANCE_BAND_RAD_S = 100.0


# Eigenvalues this small are the frozen weights of inactive network nodes
# (and other states with no dynamics of their own): no mode to report.
STATIC_MODE_MAGNITUDE = 1e-6


# |Im λ| / |λ| below this counts as a real (non-oscillatory) mode.
_OSCILLATORY_RATIO = 1e-9


@dataclass
class Mode:
    """One eigenvalue of the linearised closed loop (one of a pair)."""

    eigenvalue: complex
    rk3_step_bound_s: float
    states: list[str]

    @property
    def magnitude(self) -> float:
        """|λ|, the natural frequency ω_n [rad/s]."""
        return abs(self.eigenvalue)

    @property
    def oscillatory(self) -> bool:
        return abs(self.eigenvalue.imag) > _OSCILLATORY_RATIO * self.magnitude

    @property
    def damping_ratio(self) -> float:
        """ζ = −Re λ / |λ| (1 for a stable real mode, < 0 if unstable)."""
        return -self.eigenvalue.real / self.magnitude

    @property
    def frequency_hz(self) -> float:
        """The damped frequency |Im λ| / 2π [Hz]."""
        return abs(self.eigenvalue.imag) / (2.0 * np.pi)

    def as_dict(self) -> dict:
        return {
            "eigenvalue_real": self.eigenvalue.real,
            "eigenvalue_imag": abs(self.eigenvalue.imag),
            "magnitude": self.magnitude,
            "damping_ratio": self.damping_ratio,
            "frequency_hz": self.frequency_hz,
            "oscillatory": self.oscillatory,
            "rk3_step_bound_s": self.rk3_step_bound_s,
            "states": self.states,
        }


def modes_of(
    diagram: Diagram,
    context: Context,
    state_names: list[str],
    states_per_mode: int = 3,
) -> list[Mode]:
    """Every mode of ``diagram`` linearised at ``context`` (conjugates once,
    static modes |λ| < STATIC_MODE_MAGNITUDE left out), each with the
    states carrying most of its eigenvector, fastest first."""
    if len(state_names) != context.num_continuous_states():
        raise ValueError(
            f"{len(state_names)} state names for "
            f"{context.num_continuous_states()} continuous states"
        )
    eigenvalues, vectors = np.linalg.eig(jacobian(diagram, context))
    modes = []
    for index, value in enumerate(eigenvalues):
        if value.imag < 0.0 or abs(value) < STATIC_MODE_MAGNITUDE:
            continue
        weights = np.abs(vectors[:, index])
        strongest = np.argsort(-weights)[:states_per_mode]
        modes.append(
            Mode(
                eigenvalue=complex(value),
                rk3_step_bound_s=rk3_stability_bound(value),
                states=[state_names[i] for i in strongest],
            )
        )
    modes.sort(key=lambda mode: -mode.magnitude)
    return modes


def closed_loop_modes(
    closed_loop: ClosedLoop, context: Context, states_per_mode: int = 3
) -> list[Mode]:
    """Every mode of the running closed loop (``modes_of``), states named."""
    return modes_of(
        closed_loop.diagram,
        context,
        continuous_state_names(closed_loop),
        states_per_mode,
    )


def limiting_modes(
    closed_loop: ClosedLoop,
    context: Context,
    count: int = 2,
    states_per_mode: int = 3,
) -> list[Mode]:
    """The ``count`` modes with the smallest RK3 step bound, each with the
    states carrying most of its eigenvector; conjugates are listed once."""
    modes = closed_loop_modes(closed_loop, context, states_per_mode)
    modes.sort(key=lambda mode: mode.rk3_step_bound_s)
    return modes[:count]


def modes_along_run(
    scenario: Scenario,
    params: ControllerParams,
    times_s: list[float],
    controller: str = SM_ATMPC,
) -> list[dict]:
    """At each time of one run, every mode of the linearised closed loop
    (``Mode.as_dict``), fastest first."""
    require_continuous_plant(scenario)
    closed_loop = build_closed_loop(scenario, params, controller)
    simulator = make_simulator(
        closed_loop,
        scenario.chosen_simulator_config(closed_loop.fastest_rate_per_s),
    )
    report = []
    for time in sorted(times_s):
        simulator.AdvanceTo(time)
        modes = closed_loop_modes(closed_loop, simulator.get_context())
        report.append(
            {"time_s": time, "modes": [mode.as_dict() for mode in modes]}
        )
    return report


def stiffness_along_run(
    scenario: Scenario,
    params: ControllerParams,
    times_s: list[float],
    controller: str = SM_ATMPC,
    window_s: float = 0.25,
) -> list[dict]:
    """At each time of one run: the limiting mode, its RK3 step bound, and
    the mean step the integrator took over the ``window_s`` before it."""
    require_continuous_plant(scenario)
    closed_loop = build_closed_loop(scenario, params, controller)
    simulator = make_simulator(
        closed_loop,
        scenario.chosen_simulator_config(closed_loop.fastest_rate_per_s),
    )
    step_times: list[float] = []

    def record(context: Context) -> EventStatus:
        step_times.append(context.get_time())
        return EventStatus.Succeeded()

    simulator.set_monitor(record)
    report = []
    for time in sorted(times_s):
        simulator.AdvanceTo(time)
        context = simulator.get_context()
        (mode,) = limiting_modes(closed_loop, context, count=1)
        recent = np.asarray(step_times)
        steps = int(np.count_nonzero(recent > time - window_s))
        report.append(
            {
                "time_s": time,
                "limiting_mode": mode.as_dict(),
                "mean_step_s": window_s / steps if steps else None,
                "window_s": window_s,
            }
        )
    return report
