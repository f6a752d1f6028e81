"""The controller port contract (like Drake's ``InverseDynamicsController``),
for an arm of n actuated joints. A controller declares the inputs it reads;
the closed loop connects each one it finds:

    Inputs:
        estimated_state: [q; q̇] as the controller measures them, size 2n
            [rad, rad/s] (required).
        desired_state: [q_d; q̇_d], size 2n.
        desired_acceleration: q̈_d, size n [rad/s²].
        feedforward_torque: torque the loop adds to ``actuation`` before
            the plant (the firmware's gravity feed-forward), size n [N·m];
            the plant's effort limits hold for the sum.
        reference_trajectory: q_d(t) itself, a Drake ``Trajectory``
            (abstract), for controllers that preview it (the MPCs).
    Outputs:
        actuation: τ, size n [N·m] (required).
        and, where the controller has them, the diagnostics the loggers
        record (``DIAGNOSTIC_PORTS``): nominal_state (2n), nominal_input
        (n), solver_statistics (4), deviation (2n), tube_radius (1),
        node_counts (1 or 2), tube_clipped (1).

A controller starts from the measured state by Drake's initialization
events (``DeclareInitializationUnrestrictedUpdateEvent`` reading
``estimated_state``: SM-ATMPC sets x̄(0) = x(0) and v̂(0) = q̇(0)), so a
plain ``Simulator(diagram)`` starts it correctly.

``ControllerSetting`` is what every controller builder receives;
``ControllerEntry`` declares a controller to the closed loop (the built-in
ones beside their systems, a user's by ``register_controller``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RigidBody
from pydrake.systems.framework import (
    PortDataType,
    System,
)
from pydrake.trajectories import Trajectory

from drake_smpc.arm.model_loading import tool_body
from drake_smpc.arm.plant import (
    JointLimits,
    populate_arm,
)
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import JointConstraints, Scenario, ServoConfig
from drake_smpc.errors import ConfigError

# Input port name → size in joints (None: abstract).
INPUT_PORTS = {
    "estimated_state": 2,
    "desired_state": 2,
    "desired_acceleration": 1,
    "feedforward_torque": 1,
    "reference_trajectory": None,
}
DIAGNOSTIC_PORTS = (
    "nominal_state",
    "nominal_input",
    "solver_statistics",
    "deviation",
    "tube_radius",
    "node_counts",
    "tube_clipped",
)


@dataclass
class ControllerSetting:
    """What every controller is built from: the scenario (its constraints;
    its arm unless ``robot`` is given), the parameter table, the reference
    (for what a controller needs at build time, e.g. q_d(0); the running
    reference comes through the ports), the arm's limits from its model
    and its number of actuated joints.

    ``robot``: the controller's own model of the arm, a finalized
    MultibodyPlant whose actuated joints are the driven ones (given by
    ``make_controller``); None when the loop is built from a scenario (the
    command line, ``build_closed_loop``, ``simulate``): a model-based
    controller then builds the scenario's arm with nominal masses itself,
    ``make_arm_plant(description_of(setting.scenario.plant))``, as the
    built-in ones do. ``tool_body``: ``robot``'s link that carries the
    model payload (None: ``flange``, else the last link). ``servo``: the
    servo settings of a sampled form (docs/method.md §15); a controller
    that has one builds it (discrete state at ``servo.period_s``), the
    others ignore it, and ``SampledController`` samples around either."""

    scenario: Scenario
    params: ControllerParams
    reference: Trajectory
    limits: JointLimits
    num_joints: int
    robot: MultibodyPlant | None = None
    tool_body: RigidBody | None = None
    servo: ServoConfig | None = None


@dataclass(frozen=True)
class ControllerEntry:
    """A controller the closed loop can run, declared once: a built-in one
    beside its system (``systems/sm_atmpc.py``'s ``SM_ATMPC_ENTRY``, ...),
    which ``closed_loop/registry.py`` only collects; a user's by
    ``register_controller``. It travels whole to a sweep's Dask workers.

    Args:
        name: the name users select it by (``--controller NAME``,
            ``controller: {name: NAME}``).
        build: ``build(setting) -> System`` following the port contract.
        label: how figures name it (default: ``name``).
        summary: one line for ``drake-smpc controllers`` and the guide.
        color: its colour in every figure (default: ``reporting.styles``'
            palette).
        models_gravity: the controller compensates gravity itself, so the
            firmware's gravity feed-forward is off in its loop.
        validate: ``validate(params, num_joints)`` raises
            ``drake_smpc.errors.ConfigError`` for parameters it cannot use
            (called before anything is built; the CLI prints it as one
            line, exit 2).
        tube_mpc: a tube MPC (SM-ATMPC, the CMPC variants): its margins
            must leave room inside the constraints, and the paper's Fig. 7
            compares them.
        sections: the sections of the parameter table (``ControllerParams``
            fields, typed there) that it reads, for ``drake-smpc
            controllers`` (a registered entry's are checked to be fields).
    """

    name: str
    build: Callable[[ControllerSetting], System]
    _: KW_ONLY
    label: str = ""
    summary: str = ""
    color: str = ""
    models_gravity: bool = False
    validate: Callable[[ControllerParams, int], None] | None = None
    tube_mpc: bool = False
    sections: tuple[str, ...] = ()

    @property
    def figure_label(self) -> str:
        return self.label or self.name

    def check(
        self,
        params: ControllerParams,
        num_joints: int,
        constraints: JointConstraints,
        joint_names: list[str],
    ) -> list[str]:
        """ConfigError for ``params`` this controller cannot use on
        ``num_joints`` joints within (complete) ``constraints``; returns
        the tube MPCs' non-interference warnings (docs/method.md §14.5)."""
        if self.validate is not None:
            self.validate(params, num_joints)
        if not self.tube_mpc:
            return []
        params.check_room_inside(
            constraints.position_ranges(),
            constraints.velocity_limits(),
            joint_names,
        )
        return params.non_interference_warnings()


def controller_arm_model(
    setting: ControllerSetting,
) -> tuple[MultibodyPlant, RigidBody]:
    """(plant, tool link) of the controller's model of the arm: ``robot``,
    else the scenario's arm with nominal masses and no payload."""
    if setting.robot is not None:
        return setting.robot, setting.tool_body or tool_body(setting.robot)
    plant = MultibodyPlant(time_step=0.0)
    loaded = populate_arm(plant, setting.scenario.plant)
    return plant, loaded.tool_body


def check_port_contract(system: System, name: str, num_joints: int) -> None:
    """ConfigError unless ``system`` has the contract's ports and sizes
    (and no ``set_initial_state``, which is no longer called)."""
    if callable(getattr(system, "set_initial_state", None)):
        raise ConfigError(
            f"controller '{name}' defines set_initial_state, which is no "
            "longer called: declare an initialization event that reads "
            "estimated_state instead (CHANGELOG.md)"
        )
    for port_name in ("estimated_state",):
        if not system.HasInputPort(port_name):
            raise ConfigError(
                f"controller '{name}' has no input port '{port_name}'"
            )
    if not system.HasOutputPort("actuation"):
        raise ConfigError(f"controller '{name}' has no output port 'actuation'")
    actuation = system.GetOutputPort("actuation")
    if actuation.size() != num_joints:
        raise ConfigError(
            f"controller '{name}': 'actuation' has size {actuation.size()}; "
            f"the arm has {num_joints} actuated joints"
        )
    for index in range(system.num_input_ports()):
        port = system.get_input_port(index)
        if port.get_name() not in INPUT_PORTS:
            raise ConfigError(
                f"controller '{name}' has input port '{port.get_name()}', "
                f"which the closed loop does not feed; the contract's inputs "
                f"are: {', '.join(INPUT_PORTS)}"
            )
        per_joint = INPUT_PORTS[port.get_name()]
        abstract = port.get_data_type() == PortDataType.kAbstractValued
        if per_joint is None and not abstract:
            raise ConfigError(
                f"controller '{name}': '{port.get_name()}' must be an "
                "abstract (Trajectory-valued) input"
            )
        if per_joint is not None and (
            abstract or port.size() != per_joint * num_joints
        ):
            raise ConfigError(
                f"controller '{name}': input '{port.get_name()}' must be a "
                f"vector of size {per_joint * num_joints}"
            )
