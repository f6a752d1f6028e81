"""One function that wires a closed loop (the paper's Fig. 1/2).

At the top level (``GetGraphvizString(max_depth=1)``):

    desired_trajectory ─► sm_atmpc ─► actuation_sum ─► plant ─┐
            ▲ (reference_trajectory,     ▲ firmware gravity    │
            │  desired_state, ...)       │                     │
            └─ [position_sensor] ◄───────┴──── plant.state ◄───┘

The controller is one subsystem with the port contract of
``controllers.py`` (baselines and registered controllers swap in by name);
inside SM-ATMPC (``max_depth=2``): ``sliding_mode_mpc`` ⇄
``hofa_nominal_model``, ``auxiliary_controller``. Every system is named
after the paper's blocks, so the drawing reads like the block diagram.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import (
    Context,
    Diagram,
    DiagramBuilder,
    OutputPort,
    System,
)
from pydrake.systems.primitives import (
    VectorLogSink,
)
from pydrake.trajectories import Trajectory

from drake_smpc.arm.plant import (
    JointLimits,
    add_arm,
    driven_joint_labels,
    joint_limits,
)
from drake_smpc.closed_loop.conditions import RunConditions
from drake_smpc.closed_loop.logs import add_loggers
from drake_smpc.closed_loop.meshcat import add_meshcat_visualizers
from drake_smpc.closed_loop.metrics import reference_outside_limits_s
from drake_smpc.closed_loop.registry import ControllerEntry, find_controller
from drake_smpc.closed_loop.wiring import (
    add_actuation,
    add_desired_trajectory,
    add_disturbance,
    add_position_sensor,
    output_or_none,
)
from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.config.loading import (
    selected_controller,
)
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import JointConstraints, Scenario
from drake_smpc.errors import IllPosedProblemError, warn
from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)
from drake_smpc.systems.contract import (
    DIAGNOSTIC_PORTS,
    ControllerSetting,
    check_port_contract,
)
from drake_smpc.systems.hofa_model import HofaNominalModel
from drake_smpc.systems.mpc.system import NominalMpc
from drake_smpc.systems.reference import make_reference
from drake_smpc.systems.servo import sampled_form
from drake_smpc.systems.servo_design import servo_setting


@dataclass
class ClosedLoop:
    """The built diagram, the handles a user needs, and the conditions a
    run of it starts from."""

    diagram: Diagram
    plant: MultibodyPlant
    controller: str
    controller_system: System
    entry: ControllerEntry
    reference: Trajectory
    limits: JointLimits
    constraints: JointConstraints  # the scenario's, completed by the model's
    conditions: RunConditions
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)

    @property
    def initial_state(self) -> np.ndarray:
        """x(0) of a run (``conditions``)."""
        return self.conditions.initial_state

    @property
    def fastest_rate_per_s(self) -> float:
        """The fastest mode the controller can switch into [1/s] (0: below
        500 1/s), for the integrator's step (``chosen_simulator_config``):
        the tube MPCs' identifier in the continuous form."""
        auxiliary = self.auxiliary
        return 0.0 if auxiliary is None else auxiliary.fastest_rate_per_s

    @property
    def hofa_model(self) -> HofaNominalModel | None:
        """SM-ATMPC's and CMPC's nominal model (None for the others)."""
        return getattr(self.controller_system, "hofa_model", None)

    @property
    def mpc(self) -> NominalMpc | None:
        return getattr(self.controller_system, "mpc", None)

    @property
    def auxiliary(self) -> NodeAdaptiveAuxiliaryController | None:
        return getattr(self.controller_system, "auxiliary", None)

    @property
    def joint_labels(self) -> list[str]:
        """The driven joints' labels (``arm.plant.driven_joint_labels``)."""
        return driven_joint_labels(self.plant)

    def check_initial_state(self) -> None:
        """ConfigError unless q(0) is inside the constraints and, for an
        MPC controller, inside its tightened limits (the QP would be
        infeasible at t = 0 and the run would silently start on the
        fallback)."""
        n = self.plant.num_positions()
        positions = self.initial_state[:n]
        ranges = self.constraints.position_ranges()
        what = "constraints.position_rad"
        if self.mpc is not None:
            ranges = self.mpc.qp.tightened_position_ranges
            what = "the MPC's tightened limits (constraints.position_rad "
            what += "less mpc.position_margin_rad)"
        outside = np.flatnonzero(ranges.excess(positions) > 0.0)
        if outside.size:
            names = self.joint_labels
            start = self.reference.value(0.0)[:, 0]
            offset = positions - start
            where = ", ".join(
                f"{names[j]} {positions[j]:.4g} outside {ranges.describe(j)}"
                for j in outside
            )
            # Say which of the two put it there: the reference's start, the
            # offset from it, or both.
            cause = (
                "the reference starts"
                if not np.any(offset[outside])
                else "initial_offset puts q(0)"
                if not np.any(ranges.excess(start)[outside] > 0.0)
                else "the reference starts, and initial_offset puts q(0),"
            )
            raise IllPosedProblemError(
                f"{cause} outside {what}: {where} (q(0) = q_d(0) + "
                f"initial_offset)",
                "scenario",
            )

    def create_context(self) -> Context:
        """A fresh root context with the scenario's initial conditions."""
        context = self.diagram.CreateDefaultContext()
        self.set_initial_conditions(context)
        return context

    def set_initial_conditions(self, context: Context) -> None:
        """Seeds the random sources, sets the true arm's masses, payload
        and damping (``plant_options``) and x(0), and runs the diagram's
        initialization events, by which the controller starts from the
        measured state (SM-ATMPC: x̄(0) = x(0), v̂(0) = q̇(0), M̂(q(0))), as a
        plain ``Simulator`` does at ``Initialize()``."""
        self.conditions.apply(self.diagram, self.plant, context)
        self.diagram.ExecuteInitializationEvents(context)


def _numbers(values) -> str:
    """[1.5, 2.0] for a message (not [np.float64(1.5), ...])."""
    return str([round(float(v), 4) for v in np.ravel(values)])


def _warn_if_reference_outside_limits(
    closed_loop: ClosedLoop, scenario: Scenario, duration_s: float
) -> None:
    """One warning line when q_d or q̇_d leaves the constraints, or (for an
    MPC) stays inside them but leaves the MPC's tightened limits: a normal
    use of the MPCs, which keep the limits and follow the feasible part
    (docs/method.md §14.5); metrics.json's ``reference_outside_limits_s``
    says for how long it leaves the constraints."""
    constraints = scenario.constraints
    limits = [
        (
            "the constraints",
            constraints.position_ranges(),
            constraints.velocity_limits(),
        )
    ]
    mpc = closed_loop.mpc
    if mpc is not None:
        margins = mpc.qp.params
        limits.append(
            (
                "the MPC's tightened limits (the constraints less "
                f"mpc.position_margin_rad {margins.position_margin_rad:g}, "
                f"mpc.velocity_margin_rad_s {margins.velocity_margin_rad_s:g})",
                mpc.qp.tightened_position_ranges,
                mpc.qp.tightened_state_range[1][mpc.qp.num_joints :],
            )
        )
    for what, ranges, speeds in limits:
        outside, span, velocities = reference_outside_limits_s(
            closed_loop.reference, ranges, speeds, duration_s
        )
        if outside == 0.0:
            continue
        positions = (
            f"peak |q_d| {_numbers(np.abs(span).max(axis=0))}"
            if ranges.is_symmetric
            else f"q_d in {PositionRanges(*span).describe()}"
        )
        inside = "" if what == "the constraints" else "stays inside the "
        inside += "constraints but " if inside else ""
        warn(
            f"scenario '{scenario.name}': the reference {inside}leaves "
            f"{what} for {outside:.2f} s of {duration_s:g} s ({positions} "
            f"against {ranges.describe()}, peak |q̇_d| {_numbers(velocities)} "
            f"against {_numbers(speeds)}); the limits are kept and the "
            "feasible part followed"
        )
        return


def build_closed_loop(
    scenario: Scenario,
    params: ControllerParams,
    controller: str | None = None,
    meshcat: Meshcat | None = None,
    loggers: bool = True,
    duration_s: float | None = None,
    warn_infeasible_reference: bool = True,
) -> ClosedLoop:
    """Builds the closed loop of ``controller`` (default: the scenario's
    ``controller:`` choice, else SM-ATMPC; any name of
    ``controllers.controller_names``, registered ones included).

    With ``meshcat``, the arm (and the nominal arm as a ghost) is drawn
    there; see ``visualization.py``. ``loggers=False`` leaves out the
    loggers (for drawings). ``duration_s`` (default: the scenario's) is
    how long the loop will run: a reference that leaves the constraints
    within it gets one warning line on stderr (it is accepted: the MPCs
    keep the limits and follow its feasible part), unless
    ``warn_infeasible_reference=False`` (sweeps, whose draws do it on
    purpose).

    Raises ConfigError, before anything is simulated, for an unknown
    controller or inconsistent configurations (sizes, signs, limits beyond
    the URDF's, an initial state
    outside the (MPC's tightened) limits, a controller that breaks the port
    contract).
    """
    controller = controller or selected_controller(scenario)
    entry = find_controller(controller)
    scenario.plant.validate()
    builder = DiagramBuilder()
    plant = add_arm(builder, scenario.plant)
    n = plant.num_actuators()
    limits = joint_limits(plant)
    scenario = _checked_scenario(
        scenario, params, controller, entry, plant, limits
    )
    reference = make_reference(scenario.reference)
    setting = ControllerSetting(
        scenario, params, reference, limits, n, servo=scenario.servo
    )
    controller_system = _controller_system(entry, setting, controller)
    builder.AddNamedSystem(controller.replace("-", "_"), controller_system)
    signals = _connect_controller(
        builder, plant, scenario, entry, controller_system, reference
    )
    if meshcat is not None:
        add_meshcat_visualizers(
            builder,
            meshcat,
            scenario.plant,
            output_or_none(controller_system, "nominal_state"),
        )
    sinks = (
        add_loggers(builder, signals, scenario.log_period_s) if loggers else {}
    )
    conditions = RunConditions.of(scenario, reference)
    start = conditions.initial_state
    plant.SetDefaultPositions(start[: plant.num_positions()])
    diagram = builder.Build()
    diagram.set_name("closed_loop")
    closed_loop = ClosedLoop(
        diagram=diagram,
        plant=plant,
        controller=controller,
        controller_system=controller_system,
        entry=entry,
        reference=reference,
        limits=limits,
        constraints=scenario.constraints,
        conditions=conditions,
        loggers=sinks,
    )
    closed_loop.check_initial_state()  # an error before any warning
    if warn_infeasible_reference:
        horizon = scenario.duration_s if duration_s is None else duration_s
        _warn_if_reference_outside_limits(closed_loop, scenario, horizon)
    return closed_loop


def _controller_system(
    entry: ControllerEntry, setting: ControllerSetting, controller: str
) -> System:
    """The controller ``entry`` builds, in its sampled form when the
    scenario has a ``servo:`` section, checked against the contract."""
    n = setting.num_joints
    setting = servo_setting(setting)
    system = sampled_form(entry.build(setting), controller, setting.servo, n)
    check_port_contract(system, controller, n)
    return system


def _checked_scenario(
    scenario: Scenario,
    params: ControllerParams,
    controller: str,
    entry: ControllerEntry,
    plant: MultibodyPlant,
    limits: JointLimits,
) -> Scenario:
    """The scenario for this arm (ConfigError if it does not fit), with
    complete constraints: what they leave empty is the model's
    (``JointLimits.resolve``, which checks that they lie inside the
    model's ranges); the non-interference warnings of the tube MPCs."""
    n = plant.num_actuators()
    scenario.validate(n)
    names = driven_joint_labels(plant)
    constraints = limits.resolve(scenario.constraints, names)
    for message in entry.check(params, n, constraints, names):
        warn(message)
    return dataclasses.replace(scenario, constraints=constraints)


def _connect_controller(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    scenario: Scenario,
    entry: ControllerEntry,
    controller_system: System,
    reference: Trajectory,
) -> dict[str, OutputPort]:
    """Wires the reference, the sensor, the actuation and the disturbance
    to ``controller_system``; returns the signals the loggers record."""
    desired = add_desired_trajectory(builder, reference, controller_system)
    measured_state = add_position_sensor(builder, plant, scenario)
    builder.Connect(
        measured_state, controller_system.GetInputPort("estimated_state")
    )
    actuation = controller_system.GetOutputPort("actuation")
    feedforward = add_actuation(
        builder, plant, scenario, actuation, entry.models_gravity
    )
    if feedforward is not None and controller_system.HasInputPort(
        "feedforward_torque"
    ):
        builder.Connect(
            feedforward, controller_system.GetInputPort("feedforward_torque")
        )
    add_disturbance(builder, plant, scenario)
    return {
        "state": plant.get_state_output_port(),
        "desired_state": desired.GetOutputPort("desired_state"),
        "actuation": actuation,
    } | {
        name: controller_system.GetOutputPort(name)
        for name in DIAGNOSTIC_PORTS
        if controller_system.HasOutputPort(name)
    }
