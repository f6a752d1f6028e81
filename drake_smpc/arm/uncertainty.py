"""The simulated arm's uncertainty, set per Context (one diagram serves
every draw of a sweep): link masses and inertias scaled, a payload at the
tool, joint damping scaled.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    BodyIndex,
    RigidBody,
    RotationalInertia,
    SpatialInertia,
)

from drake_smpc.arm.merging import Member, combined_inertia, merged_members
from drake_smpc.arm.model_file import make_package_map, model_path
from drake_smpc.arm.plant import (
    PAYLOAD_BODY_NAME,
    description_of,
    payload_inertia,
)
from drake_smpc.config.scenario import PlantOptions
from drake_smpc.errors import ConfigError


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
def urdf_inertials(urdf_file: str) -> dict[str, UrdfInertial]:
    """Link name → its URDF ``<inertial>`` (links without one, and
    massless ones, are left out)."""
    root = ElementTree.parse(urdf_file).getroot()
    inertials = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        attributes = {} if origin is None else origin.attrib
        mass = inertial.find("mass")
        if mass is None or float(mass.get("value", 0.0)) <= 0.0:
            continue
        tensor = inertial.find("inertia")
        inertia = {} if tensor is None else tensor.attrib  # none: a point
        inertials[link.get("name")] = UrdfInertial(
            mass_kg=float(mass.get("value")),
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
    model's values: every link's mass and inertia × mass_scale (the centre
    of mass stays), the payload's mass (a solid sphere at the tool frame)
    and every joint's damping × damping_scale
    (``RigidBody.SetSpatialInertiaInBodyFrame``,
    ``Joint.SetDampingVector``)."""
    if options.payload_kg > 0.0 and not plant.HasBodyNamed(PAYLOAD_BODY_NAME):
        raise ConfigError("the arm has no payload body to carry the payload")
    scaled = _scaled_inertia_function(options)
    for index in range(1, plant.num_bodies()):  # 0 is the world
        body = plant.get_body(BodyIndex(index))
        if body.name() == PAYLOAD_BODY_NAME:
            body.SetSpatialInertiaInBodyFrame(
                context, payload_inertia(options.payload_kg)
            )
        elif body.default_mass() > 0.0:
            body.SetSpatialInertiaInBodyFrame(
                context, scaled(body, options.mass_scale)
            )
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() > 0:
            joint.SetDampingVector(
                context, joint.default_damping_vector() * options.damping_scale
            )


def _scaled_inertia_function(options: PlantOptions):
    """body, scale → its scaled spatial inertia: from a URDF's own numbers
    (bit-identical to Drake's parser at scale 1), else from the body's
    default spatial inertia."""
    arm = description_of(options)
    model_file = model_path(arm, make_package_map(arm))
    inertials = (
        urdf_inertials(str(model_file))
        if model_file.suffix.lower() == ".urdf"
        else {}
    )
    links = set(inertials)

    def scaled(body: RigidBody, mass_scale: float) -> SpatialInertia:
        members = [
            Member(name, pose, inertials[name].scaled(mass_scale))
            for name, pose in merged_members(body.GetParentPlant(), body, links)
            if name in inertials
        ]
        if members:  # a merged body sums its links the way the merge did
            return combined_inertia(members)
        default = body.default_spatial_inertia()
        return SpatialInertia(
            default.get_mass() * mass_scale,
            default.get_com(),
            default.get_unit_inertia(),
        )

    return scaled
