"""The simulated arm: a MultibodyPlant (continuous, or discrete at
``plant.time_step_s``) loaded from a shipped model in ``models/`` or from
a user's arm description (``model_loading.py``).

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

import re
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
from drake_smpc.arm.model_file import (
    make_package_map,
    model_path,
    usable_model_text,
)
from drake_smpc.arm.model_loading import (
    PAYLOAD_BODY_NAME,
    LoadedArm,
    add_arm_model,
)
from drake_smpc.arm.model_text import decoded, edited, elements, start_tag
from drake_smpc.arm.paper_arm import MODELS_DIRECTORY
from drake_smpc.config.arm import ArmDescription
from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.config.scenario import (
    ARM_MODELS,
    JointConstraints,
    PlantOptions,
    Scenario,
)
from drake_smpc.errors import ConfigError

# The payload is a small solid sphere centred on the tool frame.
PAYLOAD_RADIUS_M = 0.03


@dataclass(frozen=True)
class JointLimits:
    """Per-actuated-joint limits read from the model: position ranges
    [lower, upper] (rad; ±inf for a continuous joint), speed and effort
    limits (rad/s, N·m)."""

    position: PositionRanges
    velocity_rad_s: np.ndarray
    effort_nm: np.ndarray

    def resolve(
        self, constraints: JointConstraints, joint_names: list[str]
    ) -> JointConstraints:
        """``constraints`` with what they leave empty taken from the model
        (its ranges; a continuous joint has none), checked to lie inside
        the model's ranges: a ConfigError naming the joints otherwise."""
        position = constraints.position_rad or self.position.entries()
        velocity = constraints.velocity_rad_s or self.velocity_rad_s.tolist()
        unlimited = [
            name
            for name, limit in zip(joint_names, velocity, strict=False)
            if not np.isfinite(limit)
        ]
        if unlimited:
            raise ConfigError(
                f"joint(s) {', '.join(unlimited)} have no velocity limit in "
                "the model; give constraints.velocity_rad_s"
            )
        resolved = JointConstraints(
            position_rad=position, velocity_rad_s=velocity
        )
        resolved.validate(len(joint_names))
        ranges = resolved.position_ranges()
        inside = self.position.contains(ranges)
        outside = [
            f"{name} {ranges.describe(j)} (model {self.position.describe(j)})"
            for j, name in enumerate(joint_names)
            if not inside[j]
        ]
        if outside:
            raise ConfigError(
                "constraints.position_rad leave the model's joint ranges: "
                + "; ".join(outside)
            )
        return resolved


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
    ``mass_scale`` and every joint's damping by ``damping_scale``; every
    line stays where it was (``model_text.edited``), so Drake's warnings
    name the user's lines."""
    data = text.encode()
    edits = []
    for element in elements(data, Path("<the model's text>")):
        scale, keys = {
            "mass": (mass_scale, ("value",)),
            "inertia": (mass_scale, tuple(element.attributes)),
            "dynamics": (damping_scale, ("damping",)),
        }.get(element.tag, (1.0, ()))
        attributes = dict(element.attributes)
        for key in keys:
            if key in attributes:
                attributes[key] = repr(float(attributes[key]) * scale)
        if attributes != element.attributes:
            tag = start_tag(element, data, attributes)
            edits.append((element.start, element.start_tag_end, tag))
    return decoded(edited(data, edits), Path("<the model's text>"))


def description_of(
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
    arm = description_of(model)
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
    masses, payload and damping built in (from a rewritten URDF): the
    arguments', never a ``PlantOptions``' own (``model`` names the arm
    only). A ``PlantOptions`` with a payload, masses or damping of its own
    that the arguments do not repeat is refused, so they are not dropped
    unseen."""
    if isinstance(model, PlantOptions):
        own = {  # the options' value, the bare arm's, the argument
            "payload_kg": (model.payload_kg, 0.0, payload_kg),
            "mass_scale": (model.mass_scale, 1.0, mass_scale),
            "damping_scale": (model.damping_scale, 1.0, damping_scale),
        }
        kept = [
            f"{name} = {value:g}"
            for name, (value, bare, given) in own.items()
            if value not in (bare, given)
        ]
        if kept:
            raise ConfigError(
                "make_arm_plant takes the arm of a PlantOptions, not its "
                f"{', '.join(kept)}: pass them as make_arm_plant's arguments "
                "(payload_kg=, mass_scale=, damping_scale=), or the options' "
                "arm alone (description_of(options))"
            )
    plant = MultibodyPlant(time_step=0.0)
    populate_arm(plant, model, payload_kg, mass_scale, damping_scale)
    return plant


def plant_constraints(
    plant: MultibodyPlant, constraints: JointConstraints
) -> JointConstraints:
    """``constraints`` completed by ``plant``'s own ranges and limits
    where they leave a list empty, checked inside them
    (``JointLimits.resolve``)."""
    return joint_limits(plant).resolve(constraints, driven_joint_labels(plant))


def scenario_constraints(scenario: Scenario) -> JointConstraints:
    """The scenario's constraints, completed by its arm's own ranges and
    limits where they leave a list empty (the arm is loaded only then)."""
    if scenario.constraints.complete:
        return scenario.constraints
    plant = make_arm_plant(description_of(scenario.plant))
    return plant_constraints(plant, scenario.constraints)


def nominal_mass_matrix(
    model: str | PlantOptions | ArmDescription,
    positions: np.ndarray,
    payload_kg: float = 0.0,
) -> np.ndarray:
    """M(q) of the nominal arm (nominal masses, a ``payload_kg`` solid
    sphere at the tool frame, default none) [kg·m²]: the controllers' model
    of the arm, never the simulated one."""
    plant = make_arm_plant(description_of(model), payload_kg=payload_kg)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, positions)
    return plant.CalcMassMatrix(context)


def add_arm(builder: DiagramBuilder, options: PlantOptions) -> MultibodyPlant:
    """Adds the true arm (continuous, or discrete at ``options.time_step_s``,
    with a SceneGraph) named ``plant``:
    the model's nominal arm plus a massless payload body at the tool frame.
    ``apply_plant_options`` makes it ``options``' arm in a Context."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(
        builder, time_step=options.time_step_s
    )
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    populate_arm(plant, options, 0.0, 1.0, payload_body=True)
    return plant


def driven_joint_labels(plant: MultibodyPlant) -> list[str]:
    """'joint 2', 'joint 4', … for the actuated joints of the arm (joints
    named 'jointN'), else the joints' own names ('elbow_joint',
    'joint_a1')."""
    names = [
        plant.get_joint_actuator(index).joint().name()
        for index in plant.GetJointActuatorIndices()
    ]
    return [
        "joint " + name.removeprefix("joint")
        if re.fullmatch(r"joint\d+", name)
        else name
        for name in names
    ]


def joint_limits(plant: MultibodyPlant) -> JointLimits:
    """Position, velocity and effort limits of the actuated joints."""
    effort = np.array(
        [
            plant.get_joint_actuator(index).effort_limit()
            for index in plant.GetJointActuatorIndices()
        ]
    )
    return JointLimits(
        position=PositionRanges(
            lower=plant.GetPositionLowerLimits(),
            upper=plant.GetPositionUpperLimits(),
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
    firmware_plant = make_arm_plant(description_of(model))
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
