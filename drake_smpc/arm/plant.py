"""The simulated arm: a continuous MultibodyPlant loaded from ``models/``.

``add_arm`` puts the "true" arm into a builder, built once from the URDF;
its uncertainty (scaled link masses and inertias, an unmodelled payload,
scaled joint damping) is set per Context by ``apply_plant_options``, so one
diagram serves every draw of a sweep. ``make_arm_plant`` builds a
stand-alone finalized plant (used by the firmware gravity compensation, the
computed-torque controller's model and tests);
``add_firmware_gravity_compensation`` adds the robot's own gravity
feed-forward, computed on a separate copy of the nominal arm
(docs/method.md §8).

The controllers never read the true plant's M, C or G: only its state.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    MultibodyPlant,
)
from pydrake.multibody.tree import (
    BodyIndex,
    RotationalInertia,
    SpatialInertia,
)
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Gain, SharedPointerSystem

from drake_smpc.arm.description import (
    BASE_LINK_NAME,
    FLANGE_LINK_NAME,
    MODELS_DIRECTORY,
)
from drake_smpc.config.scenario import ARM_MODELS, PlantOptions
from drake_smpc.errors import ConfigError

PAYLOAD_BODY_NAME = "payload"


# The payload is a small solid sphere centred on the flange.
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
        mass.set("value", repr(float(mass.get("value")) * mass_scale))
        inertia = inertial.find("inertia")
        for key, value in inertia.attrib.items():
            inertia.set(key, repr(float(value) * mass_scale))
    for dynamics in root.iter("dynamics"):
        damping = dynamics.get("damping")
        if damping is not None:
            dynamics.set("damping", repr(float(damping) * damping_scale))
    return ElementTree.tostring(root, encoding="unicode")


def _populate(
    plant: MultibodyPlant,
    model: str,
    payload_kg: float,
    mass_scale: float,
    damping_scale: float = 1.0,
    payload_body: bool = False,
) -> None:
    """Parses the URDF, welds the base, adds the payload and finalizes.

    ``payload_body``: add the payload body (massless until a Context gives
    it a mass) whenever the model has a flange."""
    path = urdf_path(model)
    try:
        if mass_scale == 1.0 and damping_scale == 1.0:
            (instance,) = Parser(plant).AddModels(str(path))
        else:
            (instance,) = Parser(plant).AddModelsFromString(
                scaled_urdf(path.read_text(), mass_scale, damping_scale),
                "urdf",
            )
    except (RuntimeError, ElementTree.ParseError) as error:
        first_line = str(error).strip().splitlines()[0]
        raise ConfigError(
            f"{path}: cannot parse the URDF: {first_line}"
        ) from None
    if not plant.HasFrameNamed(BASE_LINK_NAME, instance):
        raise ConfigError(
            f"{path}: no link '{BASE_LINK_NAME}' to weld to the world"
        )
    plant.WeldFrames(
        plant.world_frame(), plant.GetFrameByName(BASE_LINK_NAME, instance)
    )
    has_flange = plant.HasFrameNamed(FLANGE_LINK_NAME, instance)
    if payload_kg > 0.0 and not has_flange:
        raise ConfigError(
            f"{path}: no link '{FLANGE_LINK_NAME}' to carry the payload"
        )
    if payload_kg > 0.0 or (payload_body and has_flange):
        payload = plant.AddRigidBody(
            PAYLOAD_BODY_NAME, instance, _payload_inertia(payload_kg)
        )
        plant.WeldFrames(
            plant.GetFrameByName(FLANGE_LINK_NAME, instance),
            payload.body_frame(),
        )
    plant.Finalize()
    if plant.num_actuators() == 0 or (
        plant.num_actuators() != plant.num_velocities()
    ):
        raise ConfigError(
            f"{path}: {plant.num_actuators()} actuators for "
            f"{plant.num_velocities()} joints (every moving joint needs a "
            "<transmission>)"
        )


def _payload_inertia(payload_kg: float) -> SpatialInertia:
    if payload_kg == 0.0:
        return SpatialInertia.Zero()
    return SpatialInertia.SolidSphereWithMass(payload_kg, PAYLOAD_RADIUS_M)


def make_arm_plant(
    model: str,
    payload_kg: float = 0.0,
    mass_scale: float = 1.0,
    damping_scale: float = 1.0,
) -> MultibodyPlant:
    """A finalized continuous plant, not part of any diagram, with its
    masses, payload and damping built in (from a rewritten URDF)."""
    plant = MultibodyPlant(time_step=0.0)
    _populate(plant, model, payload_kg, mass_scale, damping_scale)
    return plant


def nominal_mass_matrix(
    model: str, positions: np.ndarray, payload_kg: float = 0.0
) -> np.ndarray:
    """M(q) of the nominal arm (nominal masses, a ``payload_kg`` point mass
    at the flange, default none) [kg·m²]: the controllers' model of the
    arm, never the simulated one."""
    plant = make_arm_plant(model, payload_kg=payload_kg)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, positions)
    return plant.CalcMassMatrix(context)


def add_arm(builder: DiagramBuilder, options: PlantOptions) -> MultibodyPlant:
    """Adds the true arm (continuous, with a SceneGraph) named ``plant``:
    the URDF's nominal arm plus a massless payload body at the flange (if
    it has one). ``apply_plant_options`` makes it ``options``' arm in a
    Context."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    _populate(plant, options.model, 0.0, 1.0, payload_body=True)
    if options.payload_kg > 0.0 and not plant.HasBodyNamed(PAYLOAD_BODY_NAME):
        raise ConfigError(
            f"plant.model {options.model}: no link '{FLANGE_LINK_NAME}' to "
            "carry the payload"
        )
    return plant


@dataclass(frozen=True)
class UrdfInertial:
    """A link's ``<inertial>`` as the URDF states it (mass [kg], centre of
    mass [m] and its frame's roll-pitch-yaw [rad], central inertia
    [kg·m²])."""

    mass_kg: float
    center_of_mass_m: tuple[float, float, float]
    rpy_rad: tuple[float, float, float]
    inertia: dict[str, float]

    def scaled(self, mass_scale: float) -> SpatialInertia:
        """The spatial inertia with mass and inertia × ``mass_scale``,
        computed the way Drake's URDF parser computes it (so a scale of 1,
        or a scaled URDF, gives bit-identical numbers)."""
        inertia = {k: v * mass_scale for k, v in self.inertia.items()}
        central = RotationalInertia(
            inertia["ixx"],
            inertia["iyy"],
            inertia["izz"],
            inertia["ixy"],
            inertia["ixz"],
            inertia["iyz"],
        ).ReExpress(RotationMatrix(RollPitchYaw(self.rpy_rad)))
        return SpatialInertia.MakeFromCentralInertia(
            self.mass_kg * mass_scale, np.array(self.center_of_mass_m), central
        )


@functools.lru_cache(maxsize=8)
def urdf_inertials(model: str) -> dict[str, UrdfInertial]:
    """Link name → its URDF ``<inertial>`` (links without one are left
    out)."""
    root = ElementTree.parse(urdf_path(model)).getroot()
    inertials = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        attributes = {} if origin is None else origin.attrib
        inertia = inertial.find("inertia").attrib
        inertials[link.get("name")] = UrdfInertial(
            mass_kg=float(inertial.find("mass").get("value")),
            center_of_mass_m=_triple(attributes.get("xyz")),
            rpy_rad=_triple(attributes.get("rpy")),
            inertia={
                key: float(inertia.get(key, 0.0))
                for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
            },
        )
    return inertials


def _triple(text: str | None) -> tuple[float, float, float]:
    values = [float(v) for v in (text or "0 0 0").split()]
    return (values[0], values[1], values[2])


def apply_plant_options(
    plant: MultibodyPlant, context, options: PlantOptions
) -> None:
    """Sets ``options``' uncertainty in the plant's ``context``, from the
    URDF's values: every link's mass and inertia × mass_scale (the centre
    of mass stays), the payload's mass
    (a solid sphere at the flange) and every joint's damping ×
    damping_scale (``RigidBody.SetSpatialInertiaInBodyFrame``,
    ``Joint.SetDampingVector``)."""
    has_payload = plant.HasBodyNamed(PAYLOAD_BODY_NAME)
    if options.payload_kg > 0.0 and not has_payload:
        raise ConfigError(
            f"the arm has no link '{FLANGE_LINK_NAME}' to carry the payload"
        )
    inertials = urdf_inertials(options.model)
    for index in range(1, plant.num_bodies()):  # 0 is the world
        body = plant.get_body(BodyIndex(index))
        if body.name() == PAYLOAD_BODY_NAME:
            body.SetSpatialInertiaInBodyFrame(
                context, _payload_inertia(options.payload_kg)
            )
        elif body.name() in inertials:
            body.SetSpatialInertiaInBodyFrame(
                context, inertials[body.name()].scaled(options.mass_scale)
            )
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() > 0:
            joint.SetDampingVector(
                context, joint.default_damping_vector() * options.damping_scale
            )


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
    model: str,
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
