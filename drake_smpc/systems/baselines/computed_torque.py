"""Drake's InverseDynamicsController as a baseline, on a wrong-mass model of
the arm.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
)
from pydrake.systems.primitives import SharedPointerSystem

from drake_smpc.arm.plant import (
    description_of,
    make_arm_plant,
)
from drake_smpc.config.params import ControllerParams
from drake_smpc.systems.contract import ControllerEntry, ControllerSetting


class ComputedTorqueController(Diagram):
    """Drake's ``InverseDynamicsController`` on a wrong-mass controller
    plant (link masses × (1 + model_mass_error)), which this block owns;
    given the controller's own model of the arm (``setting.robot``), on
    that model as it is.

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
        controller_plant: MultibodyPlant = setting.robot or make_arm_plant(
            description_of(setting.scenario.plant),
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


def _validate_computed_torque(
    params: ControllerParams, num_joints: int
) -> None:
    params.computed_torque.validate()


COMPUTED_TORQUE_ENTRY = ControllerEntry(
    "computed-torque",
    ComputedTorqueController,
    label="computed torque",
    summary="Drake's InverseDynamicsController, wrong-mass model",
    models_gravity=True,
    validate=_validate_computed_torque,
    sections=("computed_torque",),
)
