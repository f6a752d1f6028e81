"""The modes of a sampled (servo) closed loop (docs/method.md §15).

A loop whose controller runs every T (a scenario's ``servo:``) has no
Jacobian ∂ẋ/∂x: its state is the arm's continuous state and the
controller's discrete state (the sensor's samples, the nominal model, the
law's weights and identifier, the latency buffer). Its modes are the
eigenvalues z of the one-period map x(t + T) = Φ(x(t)), linearised here by
central differences of whole periods simulated from a perturbed copy of
the running Context (initialization events suppressed, the plant
integrated to 1e-10), over a period in which the MPC does not update (its
τ̄ is then a held input). Each z is reported as the continuous mode
s = ln(z)/T with the same magnitude, damping ratio and frequency as the
continuous loop's (``stiffness.Mode``); |z| < 1 is stability, and the delay
states are in the map. The encoder quantisation is switched off for the
linearisation (a rounding has no derivative).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import InitializeParams, Simulator
from pydrake.systems.framework import Context, Diagram

from drake_smpc.closed_loop.diagram import (
    ClosedLoop,
    build_closed_loop,
)
from drake_smpc.closed_loop.simulation import make_simulator
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import Scenario
from drake_smpc.studies.stiffness import (
    Mode,
    leaf_systems,
    require_continuous_plant,
)
from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)
from drake_smpc.systems.hofa_model import SampledHofaModel
from drake_smpc.systems.mpc.system import NominalMpc
from drake_smpc.systems.servo import ServoSensor, require_periodic_program

# |z − 1| below this: a state with no dynamics of its own over a period
# (an inactive node's weight, a held value): no mode to report.
STATIC_ROOT_DISTANCE = 1e-9

# |z| below this: a held input or a latency step (a root at 0 that the
# differences put at ~1e-5); a mode faster than ln(1/1e-3)/T ≈ 7/T.
PURE_DELAY_ROOT = 1e-3


@dataclasses.dataclass
class _Slot:
    """One perturbed entry: a leaf's discrete group entry or the plant's
    continuous state entry, and its name."""

    system: object
    group: int | None  # None: the plant's continuous state
    entry: int
    name: str


def _slots(closed_loop: ClosedLoop) -> list[_Slot]:
    """The entries the map is taken over: the plant's continuous state and
    every leaf's discrete state but the MPC's (it does not update in the
    period) and, of the auxiliary controller, only its law state (its RBF
    centres and node counts are integers and growth events)."""
    joints = closed_loop.joint_labels
    slots = []
    for system in leaf_systems(closed_loop.diagram):
        label = system.get_name()
        if isinstance(system, MultibodyPlant):
            names = list(system.GetStateNames(False))
            slots += [
                _Slot(system, None, i, f"{label}: {name}")
                for i, name in enumerate(names)
            ]
            continue
        if isinstance(system, NominalMpc):
            continue
        groups = range(system.num_discrete_state_groups())
        if isinstance(system, NodeAdaptiveAuxiliaryController):
            groups = [int(system.law_state_index)]
        context = system.CreateDefaultContext()
        for group in groups:
            size = context.get_discrete_state(group).size()
            slots += [
                _Slot(system, group, i, _name(system, group, i, joints))
                for i in range(size)
            ]
    return slots


def _name(system, group: int, entry: int, joints: list[str]) -> str:
    label = system.get_name()
    n = len(joints)
    if isinstance(system, NodeAdaptiveAuxiliaryController):
        return f"{label}: {system.weight_name(entry, joints)}"
    if isinstance(system, (SampledHofaModel, ServoSensor)) and group == 0:
        symbol = "q̄" if isinstance(system, SampledHofaModel) else "q"
        kind = symbol if entry < n else f"{symbol}̇"
        return f"{label}: {kind} of {joints[entry % n]}"
    return f"{label}: x{group}[{entry}]"


def _read(root: Context, slot: _Slot) -> float:
    context = slot.system.GetMyContextFromRoot(root)
    if slot.group is None:
        return context.get_continuous_state_vector().GetAtIndex(slot.entry)
    return context.get_discrete_state(slot.group).GetAtIndex(slot.entry)


def _write(root: Context, slot: _Slot, value: float) -> None:
    context = slot.system.GetMyMutableContextFromRoot(root)
    if slot.group is None:
        context.get_mutable_continuous_state_vector().SetAtIndex(
            slot.entry, value
        )
        return
    context.get_mutable_discrete_state(slot.group).SetAtIndex(slot.entry, value)


def one_period_map(
    diagram: Diagram,
    context: Context,
    slots: list[_Slot],
    period_s: float,
    relative_step: float = 1e-6,
) -> np.ndarray:
    """∂x(t + T)/∂x(t) over ``slots`` by central differences (``context``
    is not changed)."""

    def advance(root: Context) -> np.ndarray:
        simulator = Simulator(diagram, root)
        integrator = simulator.get_mutable_integrator()
        integrator.set_target_accuracy(1e-10)
        simulator.Initialize(
            InitializeParams(suppress_initialization_events=True)
        )
        simulator.AdvanceTo(root.get_time() + period_s)
        return np.array([_read(root, slot) for slot in slots])

    columns = []
    for slot in slots:
        value = _read(context, slot)
        step = relative_step * max(1.0, abs(value))
        ends = []
        for sign in (1.0, -1.0):
            probe = context.Clone()
            _write(probe, slot, value + sign * step)
            ends.append(advance(probe))
        columns.append((ends[0] - ends[1]) / (2.0 * step))
    return np.column_stack(columns)


def sampled_modes_of(
    closed_loop: ClosedLoop,
    context: Context,
    period_s: float,
    states_per_mode: int = 3,
) -> list[Mode]:
    """Every mode of the one-period map at ``context`` (conjugates once,
    static roots left out), as s = ln(z)/T, fastest first."""
    slots = _slots(closed_loop)
    matrix = one_period_map(closed_loop.diagram, context, slots, period_s)
    eigenvalues, vectors = np.linalg.eig(matrix)
    scales = np.array([max(1.0, abs(_read(context, slot))) for slot in slots])
    modes = []
    for index, root in enumerate(eigenvalues):
        if root.imag < 0.0 or abs(root - 1.0) < STATIC_ROOT_DISTANCE:
            continue
        if abs(root) < PURE_DELAY_ROOT:
            continue  # a held input or a delay: gone within a period
        # Rank the states in units of their own size (a torque in N·m
        # would outweigh an angle in rad).
        weights = np.abs(vectors[:, index]) / scales
        strongest = np.argsort(-weights)[:states_per_mode]
        modes.append(
            Mode(
                eigenvalue=complex(np.log(complex(root)) / period_s),
                rk3_step_bound_s=math.inf,
                states=[slots[i].name for i in strongest],
            )
        )
    modes.sort(key=lambda mode: -mode.magnitude)
    return modes


def _quiet_period_start(time_s: float, period_s: float, mpc_s: float) -> float:
    """A time in the middle of a servo period at or after ``time_s`` whose
    next tick is not an MPC update."""
    tick = math.floor(time_s / period_s + 1e-9)
    while True:
        ticks_to_next = (tick + 1) * period_s / mpc_s
        if abs(ticks_to_next - round(ticks_to_next)) > 1e-6:
            return (tick + 0.5) * period_s
        tick += 1


def sampled_modes_along_run(
    scenario: Scenario,
    params: ControllerParams,
    times_s: list[float],
    controller: str,
) -> list[dict]:
    """At each time of one run of ``scenario`` (which has ``servo:``),
    every mode of its one-period map (``Mode.as_dict`` with
    ``root_magnitude`` |z|), fastest first."""
    require_continuous_plant(scenario)
    servo = dataclasses.replace(scenario.servo, position_resolution_rad=0.0)
    scenario = dataclasses.replace(scenario, servo=servo)
    closed_loop = build_closed_loop(scenario, params, controller)
    require_periodic_program(
        closed_loop.controller_system,
        controller,
        "sampled modes (a one-period map of discrete states)",
    )
    simulator = make_simulator(
        closed_loop,
        scenario.chosen_simulator_config(closed_loop.fastest_rate_per_s),
    )
    mpc_period = params.mpc.period_s
    report = []
    for time in sorted(times_s):
        start = _quiet_period_start(time, servo.period_s, mpc_period)
        simulator.AdvanceTo(start)
        modes = sampled_modes_of(
            closed_loop, simulator.get_context(), servo.period_s
        )
        entries = []
        for mode in modes:
            entry = mode.as_dict()
            entry["root_magnitude"] = math.exp(
                mode.eigenvalue.real * servo.period_s
            )
            entries.append(entry)
        report.append({"time_s": start, "modes": entries})
    return report
