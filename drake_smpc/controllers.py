"""Every controller of the closed loop: one Drake subsystem each, by name.

The port contract (like Drake's ``InverseDynamicsController``), for an arm
of n actuated joints. A controller declares the inputs it reads; the closed
loop connects each one it finds:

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
        (n), solver_statistics (6), deviation (2n), tube_radius (1),
        node_counts (1 or 2), tube_clipped (1).

A controller may also define ``set_initial_state(context, x0)`` (``context``
its own, ``x0`` = [q(0); q̇(0)]); the closed loop calls it on every fresh
context (SM-ATMPC starts its nominal model at x̄(0) = x(0)).

The shipped controllers are built by ``BUILT_IN``; your own is one call:

    register_controller("my-pd", build_my_pd)

where ``build_my_pd(setting: ControllerSetting) -> System``. It is then
available to ``build_closed_loop``, ``simulate``, ``compare``, ``sweep``
(the entry travels to the Dask workers) and the CLI (``--plugin MODULE``
imports a module that registers controllers). See the README, "Add your
own controller".
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import (
    Context,
    Diagram,
    DiagramBuilder,
    PortDataType,
    System,
)
from pydrake.systems.primitives import SharedPointerSystem
from pydrake.trajectories import Trajectory

from drake_smpc.auxiliary import (
    NodeAdaptiveAuxiliaryController,
    needs_inertia_model,
)
from drake_smpc.baselines import AdaptiveNnController, PdController
from drake_smpc.config import ControllerParams, Scenario, validate_controller
from drake_smpc.errors import ConfigError
from drake_smpc.hofa_model import HofaNominalModel
from drake_smpc.mpc import (
    ConstrainedMpcQp,
    NominalMpc,
    NominalMpcQp,
    SlidingModeQp,
)
from drake_smpc.plant import (
    JointLimits,
    make_arm_plant,
    nominal_mass_matrix,
)

SM_ATMPC = "sm-atmpc"
PD = "pd"
ANNC = "annc"
COMPUTED_TORQUE = "computed-torque"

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
    """What every controller is built from: the scenario, the parameter
    table, the reference (for what a controller needs at build time, e.g.
    q_d(0); the running reference comes through the ports), the arm's
    limits from its URDF and its number of actuated joints."""

    scenario: Scenario
    params: ControllerParams
    reference: Trajectory
    limits: JointLimits
    num_joints: int


@dataclass(frozen=True)
class ControllerEntry:
    """A controller the closed loop can run.

    Args:
        name: the name users select it by (``--controller NAME``).
        build: ``build(setting) -> System`` following the port contract.
        models_gravity: the controller compensates gravity itself, so the
            firmware's gravity feed-forward is off in its loop.
        validate: ``validate(params, num_joints)`` raises
            ``drake_smpc.errors.ConfigError`` for parameters it cannot use
            (called before anything is built; the CLI prints it as one
            line, exit 2).
        summary: one line for ``--help`` and the README table.
    """

    name: str
    build: Callable[[ControllerSetting], System]
    models_gravity: bool = False
    validate: Callable[[ControllerParams, int], None] | None = None
    summary: str = ""


# User-registered controllers (the built-in ones are made per parameter
# table by ``controller_entries``). A plugin table, like Drake's own.
_REGISTERED: dict[str, ControllerEntry] = {}


def register_controller(
    name: str,
    build: Callable[[ControllerSetting], System],
    *,
    models_gravity: bool = False,
    validate: Callable[[ControllerParams, int], None] | None = None,
    summary: str = "",
) -> ControllerEntry:
    """Makes ``name`` a controller of every command (see the module doc).

    Registering the same name again replaces the entry; a built-in name is
    an error."""
    if not name or any(c.isspace() or c == "," for c in name):
        raise ConfigError(
            f"controller name {name!r} must be non-empty, without spaces "
            "or commas"
        )
    if name in _built_in_names(ControllerParams()):
        raise ConfigError(f"'{name}' is a built-in controller; choose another")
    entry = ControllerEntry(name, build, models_gravity, validate, summary)
    _REGISTERED[name] = entry
    return entry


def unregister_controller(name: str) -> None:
    """Removes a registered controller (no error if it is unknown)."""
    _REGISTERED.pop(name, None)


def registered_controllers() -> dict[str, ControllerEntry]:
    """The user-registered entries (a copy)."""
    return dict(_REGISTERED)


def load_plugin(module: str) -> None:
    """Imports ``module``, which registers its controllers on import."""
    try:
        importlib.import_module(module)
    except ImportError as error:
        raise ConfigError(
            f"cannot import controller plugin '{module}': {error}"
        ) from None


def controller_entries(params: ControllerParams) -> dict[str, ControllerEntry]:
    """Name → entry: the built-in controllers (SM-ATMPC first, the CMPC
    variants of ``params.cmpc``), then the registered ones."""
    entries = _built_in(params)
    entries.update(_REGISTERED)
    return entries


def controller_names(params: ControllerParams) -> list[str]:
    """Every controller name, SM-ATMPC first."""
    return list(controller_entries(params))


def find_controller(name: str, params: ControllerParams) -> ControllerEntry:
    """The entry of ``name``; ConfigError naming the known ones if none."""
    entries = controller_entries(params)
    if name not in entries:
        raise ConfigError(
            f"unknown controller '{name}'; choose one of: "
            f"{', '.join(entries)}"
        )
    return entries[name]


def check_port_contract(system: System, name: str, num_joints: int) -> None:
    """ConfigError unless ``system`` has the contract's ports and sizes."""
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


# ------------------------------------------------------------- SM-ATMPC
class TubeMpcController(Diagram):
    """SM-ATMPC (and the CMPC baselines): nominal MPC + HOFA nominal model
    + node-adaptive auxiliary controller, the paper's Fig. 2 in one block.

    Inputs:
        estimated_state: measured [q; q̇], size 2n [rad, rad/s].
        reference_trajectory: q_d(t) (abstract ``Trajectory``), previewed
            over the horizon at every MPC update.
        feedforward_torque: torque added downstream (firmware gravity),
            size n [N·m]; optional (unconnected: zero).
    Outputs:
        actuation: τ, size n [N·m].
        nominal_state: x̄ = [q̄; q̄̇] of the HOFA model, size 2n.
        nominal_input: τ̄ from the MPC, size n [rad/s²].
        solver_statistics: see ``NominalMpc``, size 6.
        deviation, tube_radius, node_counts, tube_clipped: see
            ``NodeAdaptiveAuxiliaryController``.
    Subsystems: ``hofa_nominal_model`` ⇄ ``sliding_mode_mpc`` (or
    ``constrained_mpc``), ``auxiliary_controller``.
    """

    def __init__(
        self,
        mpc: NominalMpc,
        hofa_model: HofaNominalModel,
        auxiliary: NodeAdaptiveAuxiliaryController,
        mpc_name: str,
    ) -> None:
        super().__init__()
        builder = DiagramBuilder()
        self.hofa_model = builder.AddNamedSystem(
            "hofa_nominal_model", hofa_model
        )
        self.mpc = builder.AddNamedSystem(mpc_name, mpc)
        self.auxiliary = builder.AddNamedSystem(
            "auxiliary_controller", auxiliary
        )
        nominal_state = hofa_model.get_output_port()
        nominal_input = mpc.GetOutputPort("nominal_input")
        builder.Connect(nominal_state, mpc.GetInputPort("nominal_state"))
        builder.Connect(nominal_input, hofa_model.get_input_port())
        builder.Connect(nominal_input, auxiliary.GetInputPort("nominal_input"))
        builder.Connect(nominal_state, auxiliary.GetInputPort("nominal_state"))
        builder.ExportInput(
            auxiliary.GetInputPort("estimated_state"), "estimated_state"
        )
        builder.ExportInput(
            mpc.GetInputPort("reference_trajectory"), "reference_trajectory"
        )
        builder.ExportInput(
            auxiliary.GetInputPort("feedforward_torque"), "feedforward_torque"
        )
        builder.ExportOutput(auxiliary.GetOutputPort("actuation"), "actuation")
        builder.ExportOutput(nominal_state, "nominal_state")
        builder.ExportOutput(nominal_input, "nominal_input")
        builder.ExportOutput(
            mpc.GetOutputPort("solver_statistics"), "solver_statistics"
        )
        for name in ("deviation", "tube_radius", "node_counts", "tube_clipped"):
            builder.ExportOutput(auxiliary.GetOutputPort(name), name)
        builder.BuildInto(self)

    def set_initial_state(self, context: Context, state: np.ndarray) -> None:
        """x̄(0) = x(0) and the identifier's v̂(0) = q̇(0)."""
        n = self.auxiliary.num_joints
        self.hofa_model.set_initial_state(
            self.GetMutableSubsystemContext(self.hofa_model, context), state
        )
        self.auxiliary.set_initial_velocity(
            self.GetMutableSubsystemContext(self.auxiliary, context),
            state[n:],
        )


def _diagonal(values: list[float], size: int) -> np.ndarray:
    return np.asarray(values, dtype=float) if values else np.zeros(size)


def _hofa_matrices(setting: ControllerSetting):
    """(a0, a1, Ā, B̄) of the HOFA nominal model (eqs 6–7)."""
    n = setting.num_joints
    a0 = _diagonal(setting.params.hofa.a0, n)
    a1 = _diagonal(setting.params.hofa.a1, n)
    return (a0, a1, *HofaNominalModel(a0, a1).state_space())


def _constraints(setting: ControllerSetting) -> tuple[np.ndarray, np.ndarray]:
    constraints = setting.scenario.constraints
    return (
        np.asarray(constraints.position_rad, dtype=float),
        np.asarray(constraints.velocity_rad_s, dtype=float),
    )


def _tube_mpc(
    setting: ControllerSetting,
    qp: NominalMpcQp,
    mpc_name: str,
    a0: np.ndarray,
    a1: np.ndarray,
) -> TubeMpcController:
    inertia = None
    if needs_inertia_model(setting.params.auxiliary):
        inertia = nominal_mass_matrix(
            setting.scenario.plant.model,
            setting.reference.value(0.0)[:, 0],
            setting.params.auxiliary.inertia_model_payload_kg,
        )
    position_limit, velocity_limit = _constraints(setting)
    auxiliary = NodeAdaptiveAuxiliaryController(
        setting.params.auxiliary,
        a0,
        a1,
        setting.limits.effort_nm,
        inertia_estimate=inertia,
        position_limit_rad=position_limit,
        velocity_limit_rad_s=velocity_limit,
    )
    return TubeMpcController(
        NominalMpc(qp, a0, a1), HofaNominalModel(a0, a1), auxiliary, mpc_name
    )


def build_sm_atmpc(setting: ControllerSetting) -> TubeMpcController:
    """The paper's SM-ATMPC: sliding-mode MPC + tube controller."""
    params, n = setting.params, setting.num_joints
    a0, a1, a_bar, b_bar = _hofa_matrices(setting)
    sliding_gain = (
        np.asarray(params.mpc.sliding_gain, dtype=float)
        if params.mpc.sliding_gain
        else np.full(n, params.mpc.default_sliding_gain)
    )
    qp = SlidingModeQp(
        a_bar, b_bar, params.mpc, sliding_gain, *_constraints(setting)
    )
    return _tube_mpc(setting, qp, "sliding_mode_mpc", a0, a1)


def _cmpc_builder(variant: str) -> Callable[[ControllerSetting], System]:
    def build_cmpc(setting: ControllerSetting) -> TubeMpcController:
        """CMPC: the same loop with the standard MPC cost (docs/method.md
        §3.6)."""
        params = setting.params
        a0, a1, a_bar, b_bar = _hofa_matrices(setting)
        qp = ConstrainedMpcQp(
            a_bar,
            b_bar,
            params.mpc,
            params.cmpc[variant],
            *_constraints(setting),
        )
        return _tube_mpc(setting, qp, "constrained_mpc", a0, a1)

    return build_cmpc


# ------------------------------------------------------------ baselines
def build_pd(setting: ControllerSetting) -> PdController:
    """PD baseline (docs/method.md §7.1)."""
    return PdController(setting.params.pd, setting.limits.effort_nm)


def build_annc(setting: ControllerSetting) -> AdaptiveNnController:
    """Adaptive NN control baseline (docs/method.md §7.2)."""
    return AdaptiveNnController(setting.params.annc, setting.limits.effort_nm)


class ComputedTorqueController(Diagram):
    """Drake's ``InverseDynamicsController`` on a wrong-mass controller
    plant (link masses × (1 + model_mass_error)), which this block owns.

    Inputs:
        estimated_state: measured [q; q̇], size 2n [rad, rad/s].
        desired_state: [q_d; q̇_d], size 2n.
        desired_acceleration: q̈_d, size n [rad/s²].
    Outputs:
        actuation: τ = M̂(q̈_d + kp e + kd ė + ki ∫e) + Ĉq̇ + Ĝ, size n [N·m].
    """

    def __init__(self, setting: ControllerSetting) -> None:
        super().__init__()
        gains = setting.params.computed_torque
        n = setting.num_joints
        controller_plant: MultibodyPlant = make_arm_plant(
            setting.scenario.plant.model,
            mass_scale=1.0 + gains.model_mass_error,
        )
        builder = DiagramBuilder()
        SharedPointerSystem.AddToBuilder(builder, controller_plant)
        controller = builder.AddNamedSystem(
            "inverse_dynamics_controller",
            InverseDynamicsController(
                controller_plant,
                kp=np.full(n, gains.kp),
                ki=np.full(n, gains.ki),
                kd=np.full(n, gains.kd),
                has_reference_acceleration=True,
            ),
        )
        for name in (
            "estimated_state",
            "desired_state",
            "desired_acceleration",
        ):
            builder.ExportInput(controller.GetInputPort(name), name)
        builder.ExportOutput(controller.GetOutputPort("actuation"), "actuation")
        builder.BuildInto(self)


def _validator(name: str) -> Callable[[ControllerParams, int], None]:
    def validate(params: ControllerParams, num_joints: int) -> None:
        validate_controller(params, num_joints, name)

    return validate


def _built_in_names(params: ControllerParams) -> list[str]:
    return [SM_ATMPC, PD, ANNC, *params.cmpc, COMPUTED_TORQUE]


def _built_in(params: ControllerParams) -> dict[str, ControllerEntry]:
    entries = [
        ControllerEntry(
            SM_ATMPC,
            build_sm_atmpc,
            validate=_validator(SM_ATMPC),
            summary="the paper's sliding-mode adaptive tube MPC",
        ),
        ControllerEntry(
            PD, build_pd, validate=_validator(PD), summary="PD baseline"
        ),
        ControllerEntry(
            ANNC,
            build_annc,
            validate=_validator(ANNC),
            summary="adaptive NN control baseline",
        ),
    ]
    entries += [
        ControllerEntry(
            variant,
            _cmpc_builder(variant),
            validate=_validator(variant),
            summary="constrained-MPC baseline (standard cost)",
        )
        for variant in params.cmpc
    ]
    entries.append(
        ControllerEntry(
            COMPUTED_TORQUE,
            ComputedTorqueController,
            models_gravity=True,
            validate=_validator(COMPUTED_TORQUE),
            summary="Drake's InverseDynamicsController, wrong-mass model",
        )
    )
    return {entry.name: entry for entry in entries}
