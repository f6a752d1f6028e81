"""The simulated arm: a continuous MultibodyPlant loaded from a shipped
model in ``models/`` or from a user's arm description (``loading.py``).

``add_arm`` puts the "true" arm into a builder, built once from the model;
its uncertainty (scaled link masses and inertias, an unmodelled payload,
scaled joint damping) is set per Context by ``apply_plant_options``
(``uncertainty.py``), so one diagram serves every draw of a sweep.
``make_arm_plant`` builds a stand-alone finalized plant (used by the
firmware gravity compensation, the computed-torque controller's model and
tests);
``add_firmware_gravity_compensation`` adds the robot's own gravity
feed-forward, computed on a separate copy of the nominal arm
(docs/method.md §8).

The controllers never read the true plant's M, C or G: only its state.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    MultibodyPlant,
)
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Gain, SharedPointerSystem

from drake_smpc.arm.actuation import check_actuated, check_moving_mass
from drake_smpc.arm.description import MODELS_DIRECTORY
from drake_smpc.arm.loading import (
    PAYLOAD_BODY_NAME,
    LoadedArm,
    add_arm_model,
)
from drake_smpc.arm.model_file import (
    make_package_map,
    model_path,
    usable_model_text,
)
from drake_smpc.config.arm import ArmDescription
from drake_smpc.config.scenario import ARM_MODELS, PlantOptions
from drake_smpc.errors import ConfigError

# The payload is a small solid sphere centred on the tool frame.
PAYLOAD_RADIUS_M = 0.03


@dataclass(frozen=True)
class JointLimits:
    """Per-actuated-joint limits read from the URDF (rad, rad/s, N·m)."""

    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    effort_nm: np.ndarray


def urdf_path(model: str) -> Path:
    """Path of a shipped model (by name) or of a user's ``.urdf`` file."""
    if model.endswith(".urdf"):
        path = Path(model)
    elif model in ARM_MODELS:
        path = MODELS_DIRECTORY / f"{model}.urdf"
    else:
        choices = ", ".join(ARM_MODELS)
        raise ConfigError(
            f"unknown arm model '{model}'; choose one of: {choices}, or a "
            "path to a .urdf file"
        )
    if not path.is_file():
        raise ConfigError(f"plant.model: URDF not found: {path}")
    return path


def scaled_urdf(text: str, mass_scale: float, damping_scale: float) -> str:
    """The URDF with every link's mass and inertia multiplied by
    ``mass_scale`` and every joint's damping by ``damping_scale``."""
    root = ElementTree.fromstring(text)
    for inertial in root.iter("inertial"):
        mass = inertial.find("mass")
        if mass is not None:
            mass.set("value", repr(float(mass.get("value")) * mass_scale))
        inertia = inertial.find("inertia")
        for key, value in ({} if inertia is None else inertia.attrib).items():
            inertia.set(key, repr(float(value) * mass_scale))
    for dynamics in root.iter("dynamics"):
        damping = dynamics.get("damping")
        if damping is not None:
            dynamics.set("damping", repr(float(damping) * damping_scale))
    return ElementTree.tostring(root, encoding="unicode")


def arm_description(
    model: str | PlantOptions | ArmDescription,
) -> ArmDescription:
    """The arm description of a shipped model's name, a ``.urdf`` path,
    a ``PlantOptions`` (its ``arm``, else its ``model``) or a description
    itself."""
    if isinstance(model, ArmDescription):
        return model
    if isinstance(model, PlantOptions):
        if model.arm is not None:
            return model.arm
        model = model.model
    return ArmDescription(model_file=str(urdf_path(model)))


def populate_arm(
    plant: MultibodyPlant,
    model: str | PlantOptions | ArmDescription,
    payload_kg: float = 0.0,
    mass_scale: float = 1.0,
    damping_scale: float = 1.0,
    payload_body: bool = False,
) -> LoadedArm:
    """Loads the arm (``add_arm_model``), adds the payload and finalizes.

    ``payload_body``: add the payload body (massless until a Context gives
    it a mass) at the tool frame."""
    arm = arm_description(model)
    text = None
    if mass_scale != 1.0 or damping_scale != 1.0:
        text = _scaled_text(arm, mass_scale, damping_scale)
    loaded = add_arm_model(plant, arm, text)
    if payload_kg > 0.0 or payload_body:
        payload = plant.AddRigidBody(
            PAYLOAD_BODY_NAME, loaded.instance, payload_inertia(payload_kg)
        )
        plant.WeldFrames(loaded.tool_body.body_frame(), payload.body_frame())
    plant.Finalize()
    check_actuated(plant, loaded.path)
    check_moving_mass(plant, loaded.path, loaded.driven_joints)
    return loaded


def _scaled_text(
    arm: ArmDescription, mass_scale: float, damping_scale: float
) -> str:
    """The model's URDF text with masses and damping scaled."""
    packages = make_package_map(arm)
    path = model_path(arm, packages)
    if path.suffix.lower() != ".urdf":
        raise ConfigError(
            f"{path}: a model with scaled masses or damping (the "
            "computed-torque model, plant.mass_scale in a stand-alone plant) "
            "needs a URDF"
        )
    text = usable_model_text(path, packages, always=True)
    return scaled_urdf(text, mass_scale, damping_scale)


def payload_inertia(payload_kg: float) -> SpatialInertia:
    if payload_kg == 0.0:
        return SpatialInertia.Zero()
    return SpatialInertia.SolidSphereWithMass(payload_kg, PAYLOAD_RADIUS_M)


def make_arm_plant(
    model: str | PlantOptions | ArmDescription,
    payload_kg: float = 0.0,
    mass_scale: float = 1.0,
    damping_scale: float = 1.0,
) -> MultibodyPlant:
    """A finalized continuous plant, not part of any diagram, with its
    masses, payload and damping built in (from a rewritten URDF)."""
    plant = MultibodyPlant(time_step=0.0)
    populate_arm(plant, model, payload_kg, mass_scale, damping_scale)
    return plant


def nominal_mass_matrix(
    model: str | PlantOptions | ArmDescription,
    positions: np.ndarray,
    payload_kg: float = 0.0,
) -> np.ndarray:
    """M(q) of the nominal arm (nominal masses, a ``payload_kg`` solid
    sphere at the tool frame, default none) [kg·m²]: the controllers' model
    of the arm, never the simulated one."""
    plant = make_arm_plant(model, payload_kg=payload_kg)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, positions)
    return plant.CalcMassMatrix(context)


def add_arm(builder: DiagramBuilder, options: PlantOptions) -> MultibodyPlant:
    """Adds the true arm (continuous, with a SceneGraph) named ``plant``:
    the model's nominal arm plus a massless payload body at the tool frame.
    ``apply_plant_options`` makes it ``options``' arm in a Context."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    populate_arm(plant, options, 0.0, 1.0, payload_body=True)
    return plant


def joint_limits(plant: MultibodyPlant) -> JointLimits:
    """Position, velocity and effort limits of the actuated joints."""
    effort = np.array(
        [
            plant.get_joint_actuator(index).effort_limit()
            for index in plant.GetJointActuatorIndices()
        ]
    )
    return JointLimits(
        position_rad=np.minimum(
            -plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        ),
        velocity_rad_s=np.minimum(
            -plant.GetVelocityLowerLimits(), plant.GetVelocityUpperLimits()
        ),
        effort_nm=effort,
    )


def add_firmware_gravity_compensation(
    builder: DiagramBuilder,
    model: str | PlantOptions | ArmDescription,
    fraction: float,
    arm_state: OutputPort,
) -> OutputPort:
    """The robot's own gravity feed-forward: fraction · G(q) [N·m].

    Computed by Drake's InverseDynamics (gravity-compensation mode) on a
    separate copy of the nominal arm (no payload, nominal masses): the
    firmware knows the arm, not what it carries. That plant is kept alive
    by a ``SharedPointerSystem`` (InverseDynamics does not own it).
    """
    firmware_plant = make_arm_plant(model)
    SharedPointerSystem.AddToBuilder(builder, firmware_plant)
    gravity = builder.AddNamedSystem(
        "firmware_gravity_model",
        InverseDynamics(
            firmware_plant,
            InverseDynamics.InverseDynamicsMode.kGravityCompensation,
        ),
    )
    builder.Connect(arm_state, gravity.get_input_port_estimated_state())
    scale = builder.AddNamedSystem(
        "firmware_gravity_compensation",
        Gain(fraction, firmware_plant.num_actuators()),
    )
    builder.Connect(
        gravity.get_output_port_generalized_force(), scale.get_input_port()
    )
    return scale.get_output_port()
