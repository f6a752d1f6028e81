"""The simulated arm's uncertainty, set per Context (one diagram serves
every draw of a sweep): link masses and inertias scaled, a payload at the
tool, joint damping scaled.
"""

from __future__ import annotations

import functools

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, RigidBody, SpatialInertia

from drake_smpc.arm.model_file import make_package_map, model_path
from drake_smpc.arm.plant import (
    PAYLOAD_BODY_NAME,
    description_of,
    make_arm_plant,
    payload_inertia,
)
from drake_smpc.config.arm import ArmDescription
from drake_smpc.config.scenario import PlantOptions
from drake_smpc.errors import ConfigError


def apply_plant_options(
    plant: MultibodyPlant, context, options: PlantOptions
) -> None:
    """Sets ``options``' uncertainty in the plant's ``context``, from the
    model's values: every link's mass and inertia × mass_scale (the centre
    of mass stays), the payload's mass (a solid sphere at the tool frame)
    and every joint's damping × damping_scale
    (``RigidBody.SetSpatialInertiaInBodyFrame``,
    ``Joint.SetDampingVector``).

    The scaled inertias are those of the arm built from its URDF with the
    masses scaled (``make_arm_plant``, the computed-torque model's way): one
    implementation of the scaling, so a draw is bit for bit the arm a
    rewritten URDF gives. A model that is not a URDF has its bodies' own
    inertias scaled."""
    if options.payload_kg > 0.0 and not plant.HasBodyNamed(PAYLOAD_BODY_NAME):
        raise ConfigError("the arm has no payload body to carry the payload")
    scaled = _scaled_inertias(description_of(options), options.mass_scale)
    for index in range(1, plant.num_bodies()):  # 0 is the world
        body = plant.get_body(BodyIndex(index))
        if body.name() == PAYLOAD_BODY_NAME:
            body.SetSpatialInertiaInBodyFrame(
                context, payload_inertia(options.payload_kg)
            )
        elif body.default_mass() > 0.0:
            body.SetSpatialInertiaInBodyFrame(context, scaled(body))
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() > 0:
            joint.SetDampingVector(
                context, joint.default_damping_vector() * options.damping_scale
            )


def _scaled_inertias(arm: ArmDescription, mass_scale: float):
    """body → its spatial inertia with the masses × ``mass_scale``."""
    if mass_scale == 1.0:
        return RigidBody.default_spatial_inertia
    if model_path(arm, make_package_map(arm)).suffix.lower() != ".urdf":
        return functools.partial(_scaled_default, mass_scale=mass_scale)
    rebuilt = make_arm_plant(arm, mass_scale=mass_scale)

    def scaled(body: RigidBody) -> SpatialInertia:
        if not rebuilt.HasBodyNamed(body.name()):
            raise ConfigError(
                f"the plant's body '{body.name()}' is not a link of the arm "
                "its plant options describe"
            )
        return rebuilt.GetBodyByName(body.name()).default_spatial_inertia()

    return scaled


def _scaled_default(body: RigidBody, mass_scale: float) -> SpatialInertia:
    default = body.default_spatial_inertia()
    return SpatialInertia(
        default.get_mass() * mass_scale,
        default.get_com(),
        default.get_unit_inertia(),
    )
