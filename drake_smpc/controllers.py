"""Every controller the closed loop can run, added to a builder by name.

Each ``add_*`` function adds one controller's systems (named after the
paper's blocks) and returns a ``ControllerPorts``: the ports the diagram
builder must feed (measured state, desired state/acceleration) and the
ports it may log. Adding a controller is writing one such function and
listing it in ``controller_names``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import (
    DiagramBuilder,
    InputPort,
    OutputPort,
    System,
)
from pydrake.systems.primitives import SharedPointerSystem
from pydrake.trajectories import Trajectory

from drake_smpc.auxiliary import (
    NodeAdaptiveAuxiliaryController,
    needs_inertia_model,
)
from drake_smpc.baselines import AdaptiveNnController, PdController
from drake_smpc.config import ControllerParams, Scenario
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


@dataclass
class ControllerSetting:
    """What every controller is built from."""

    scenario: Scenario
    params: ControllerParams
    reference: Trajectory
    limits: JointLimits
    num_joints: int


@dataclass
class ControllerPorts:
    """A controller's ports, as the diagram builder needs them.

    ``estimated_state``: inputs that take the measured [q; q̇];
    ``desired_state`` / ``desired_acceleration``: inputs for the reference
    (empty if the controller previews the trajectory itself).
    """

    actuation: OutputPort
    estimated_state: list[InputPort]
    desired_state: list[InputPort] = field(default_factory=list)
    desired_acceleration: list[InputPort] = field(default_factory=list)
    nominal_state: OutputPort | None = None
    nominal_input: OutputPort | None = None
    solver_statistics: OutputPort | None = None
    tube_diagnostics: OutputPort | None = None
    fixed_network_nodes: int | None = None
    models_gravity: bool = False
    systems: dict[str, System] = field(default_factory=dict)


def _diagonal(values: list[float], size: int) -> np.ndarray:
    return np.asarray(values, dtype=float) if values else np.zeros(size)


def _hofa_matrices(setting: ControllerSetting):
    """(a0, a1, Ā, B̄) of the HOFA nominal model (eqs 6–7)."""
    n = setting.num_joints
    a0 = _diagonal(setting.params.hofa.a0, n)
    a1 = _diagonal(setting.params.hofa.a1, n)
    return (a0, a1, *HofaNominalModel(a0, a1).state_space())


def _add_tube_mpc(
    builder: DiagramBuilder,
    setting: ControllerSetting,
    qp: NominalMpcQp,
    mpc_name: str,
    a0: np.ndarray,
    a1: np.ndarray,
) -> ControllerPorts:
    """Nominal MPC + HOFA model + node-adaptive auxiliary controller."""
    hofa_model = builder.AddNamedSystem(
        "hofa_nominal_model", HofaNominalModel(a0, a1)
    )
    mpc = builder.AddNamedSystem(
        mpc_name, NominalMpc(qp, setting.reference, a0, a1)
    )
    inertia = None
    if needs_inertia_model(setting.params.auxiliary):
        inertia = nominal_mass_matrix(
            setting.scenario.plant.model, setting.reference.value(0.0)[:, 0]
        )
    auxiliary = builder.AddNamedSystem(
        "auxiliary_controller",
        NodeAdaptiveAuxiliaryController(
            setting.params.auxiliary,
            a0,
            a1,
            setting.limits.effort_nm,
            inertia_estimate=inertia,
        ),
    )
    nominal_state = hofa_model.GetOutputPort("nominal_state")
    nominal_input = mpc.GetOutputPort("nominal_input")
    builder.Connect(nominal_state, mpc.GetInputPort("nominal_state"))
    builder.Connect(nominal_input, hofa_model.GetInputPort("nominal_input"))
    builder.Connect(nominal_input, auxiliary.GetInputPort("nominal_input"))
    builder.Connect(nominal_state, auxiliary.GetInputPort("nominal_state"))
    return ControllerPorts(
        actuation=auxiliary.GetOutputPort("actuation"),
        estimated_state=[auxiliary.GetInputPort("estimated_state")],
        nominal_state=nominal_state,
        nominal_input=nominal_input,
        solver_statistics=mpc.GetOutputPort("solver_statistics"),
        tube_diagnostics=auxiliary.GetOutputPort("diagnostics"),
        systems={"hofa_model": hofa_model, "mpc": mpc, "auxiliary": auxiliary},
    )


def _constraints(setting: ControllerSetting) -> tuple[np.ndarray, np.ndarray]:
    constraints = setting.scenario.constraints
    return (
        np.asarray(constraints.position_rad, dtype=float),
        np.asarray(constraints.velocity_rad_s, dtype=float),
    )


def add_sm_atmpc(
    builder: DiagramBuilder, setting: ControllerSetting
) -> ControllerPorts:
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
    return _add_tube_mpc(builder, setting, qp, "sliding_mode_mpc", a0, a1)


def _cmpc_adder(variant: str) -> Callable[..., ControllerPorts]:
    def add_cmpc(
        builder: DiagramBuilder, setting: ControllerSetting
    ) -> ControllerPorts:
        """CMPC: the same loop with the standard MPC cost (method.md §3.6)."""
        params = setting.params
        a0, a1, a_bar, b_bar = _hofa_matrices(setting)
        qp = ConstrainedMpcQp(
            a_bar,
            b_bar,
            params.mpc,
            params.cmpc[variant],
            *_constraints(setting),
        )
        return _add_tube_mpc(builder, setting, qp, "constrained_mpc", a0, a1)

    return add_cmpc


def add_pd(builder: DiagramBuilder, setting: ControllerSetting):
    """PD baseline (method.md §7.1)."""
    pd = builder.AddNamedSystem(
        "pd_controller",
        PdController(setting.params.pd, setting.limits.effort_nm),
    )
    return ControllerPorts(
        actuation=pd.GetOutputPort("actuation"),
        estimated_state=[pd.GetInputPort("estimated_state")],
        desired_state=[pd.GetInputPort("desired_state")],
        systems={"pd": pd},
    )


def add_annc(builder: DiagramBuilder, setting: ControllerSetting):
    """Adaptive NN control baseline (method.md §7.2)."""
    annc = builder.AddNamedSystem(
        "annc_controller",
        AdaptiveNnController(setting.params.annc, setting.limits.effort_nm),
    )
    return ControllerPorts(
        actuation=annc.GetOutputPort("actuation"),
        estimated_state=[annc.GetInputPort("estimated_state")],
        desired_state=[annc.GetInputPort("desired_state")],
        desired_acceleration=[annc.GetInputPort("desired_acceleration")],
        fixed_network_nodes=annc.num_nodes,
        systems={"annc": annc},
    )


def add_computed_torque(builder: DiagramBuilder, setting: ControllerSetting):
    """Drake's InverseDynamicsController on a wrong-mass controller plant.

    The controller plant is kept alive by a ``SharedPointerSystem``.
    """
    gains = setting.params.computed_torque
    n = setting.num_joints
    controller_plant: MultibodyPlant = make_arm_plant(
        setting.scenario.plant.model,
        mass_scale=1.0 + gains.model_mass_error,
    )
    SharedPointerSystem.AddToBuilder(builder, controller_plant)
    controller = builder.AddNamedSystem(
        "computed_torque_controller",
        InverseDynamicsController(
            controller_plant,
            kp=np.full(n, gains.kp),
            ki=np.full(n, gains.ki),
            kd=np.full(n, gains.kd),
            has_reference_acceleration=True,
        ),
    )
    return ControllerPorts(
        actuation=controller.GetOutputPort("actuation"),
        estimated_state=[controller.GetInputPort("estimated_state")],
        desired_state=[controller.GetInputPort("desired_state")],
        desired_acceleration=[controller.GetInputPort("desired_acceleration")],
        models_gravity=True,
        systems={"computed_torque": controller},
    )


def controller_adders(
    params: ControllerParams,
) -> dict[str, Callable[[DiagramBuilder, ControllerSetting], ControllerPorts]]:
    """Name → function that adds that controller."""
    adders = {SM_ATMPC: add_sm_atmpc, PD: add_pd, ANNC: add_annc}
    for variant in params.cmpc:
        adders[variant] = _cmpc_adder(variant)
    adders[COMPUTED_TORQUE] = add_computed_torque
    return adders


def controller_names(params: ControllerParams) -> list[str]:
    """Every controller name, SM-ATMPC first."""
    return list(controller_adders(params))
