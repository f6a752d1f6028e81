"""The actuators and limits of a loaded arm: one actuator per driven joint
with its effort limit (the model's or the description's), the limit
overrides, and the checks on the finalized plant (B = I, no free body,
every driven joint moves some mass).
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Joint

from drake_smpc.config.arm import ArmDescription
from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.errors import ConfigError


def _file_effort_limits(path: Path) -> dict[str, float]:
    """Joint name → effort limit as a URDF (``<limit effort>``) or
    SDFormat (``<axis><limit><effort>``) file states it."""
    if path.suffix.lower() not in (".urdf", ".sdf"):
        return {}
    limits = {}
    for joint in ElementTree.parse(path).getroot().iter("joint"):
        urdf = joint.find("limit")
        sdf = joint.find("axis/limit/effort")
        text = urdf.get("effort") if urdf is not None else None
        text = sdf.text if sdf is not None else text
        if text is not None and joint.get("name"):
            limits[joint.get("name")] = float(text)
    return limits


def _effort_limits(
    plant, driven, arm: ArmDescription, path: Path
) -> list[float]:
    if arm.effort_limit_nm:
        _require_one_each(arm.effort_limit_nm, driven, "effort_limit_nm")
        return [float(v) for v in arm.effort_limit_nm]
    from_actuators = {
        plant.get_joint_actuator(i).joint().name(): (
            plant.get_joint_actuator(i).effort_limit()
        )
        for i in plant.GetJointActuatorIndices()
    }
    from_file = _file_effort_limits(path)
    limits = []
    for joint in driven:
        limit = from_actuators.get(joint.name(), from_file.get(joint.name()))
        if limit is None or not (0.0 < limit < np.inf):
            raise ConfigError(
                f"{path}: joint '{joint.name()}' has no effort limit; give "
                "plant.arm.effort_limit_nm (one per driven joint)"
            )
        limits.append(float(limit))
    return limits


def actuate(plant, instance, driven, arm: ArmDescription, path: Path) -> None:
    """One actuator per driven joint, in their order (the actuation vector
    is then ordered like the velocities)."""
    efforts = _effort_limits(plant, driven, arm, path)
    existing = [
        plant.get_joint_actuator(i)
        for i in plant.GetJointActuatorIndices()
        if plant.get_joint_actuator(i).model_instance() == instance
    ]
    if not arm.effort_limit_nm and [a.joint().name() for a in existing] == [
        j.name() for j in driven
    ]:
        return
    # A new actuator keeps what the file gave the one it replaces: rotor
    # inertia, gear ratio (drake:rotor_inertia, drake:gear_ratio) and PD
    # controller gains (drake:controller_gains).
    replaced = {
        actuator.joint().name(): _properties(actuator) for actuator in existing
    }
    for actuator in existing:
        plant.RemoveJointActuator(actuator)
    for joint, effort in zip(driven, efforts, strict=True):
        actuator = plant.AddJointActuator(
            f"{joint.name()}_actuator", joint, effort
        )
        if joint.name() in replaced:
            rotor_inertia, gear_ratio, gains = replaced[joint.name()]
            actuator.set_default_rotor_inertia(rotor_inertia)
            actuator.set_default_gear_ratio(gear_ratio)
            if gains is not None:
                actuator.set_controller_gains(gains)


def _properties(actuator) -> tuple:
    """(rotor inertia, gear ratio, PD gains or None) of ``actuator``."""
    gains = (
        actuator.get_controller_gains() if actuator.has_controller() else None
    )
    return (
        actuator.default_rotor_inertia(),
        actuator.default_gear_ratio(),
        gains,
    )


def _require_one_each(values, driven, name: str) -> None:
    if len(values) != len(driven):
        raise ConfigError(
            f"plant.arm.{name} has {len(values)} entries for "
            f"{len(driven)} driven joints"
        )


def override_limits(driven: list[Joint], arm: ArmDescription) -> None:
    if arm.velocity_limit_rad_s:
        _require_one_each(
            arm.velocity_limit_rad_s, driven, "velocity_limit_rad_s"
        )
        for joint, limit in zip(driven, arm.velocity_limit_rad_s, strict=True):
            joint.set_velocity_limits([-limit], [limit])
    if arm.position_limit_rad:
        _require_one_each(arm.position_limit_rad, driven, "position_limit_rad")
        ranges = PositionRanges.from_entries(
            arm.position_limit_rad, "plant.arm.position_limit_rad"
        )
        for j, joint in enumerate(driven):
            joint.set_position_limits([ranges.lower[j]], [ranges.upper[j]])


def check_one_actuator_per_velocity(plant: MultibodyPlant, where) -> None:
    """ConfigError unless the actuation matrix is the identity: one
    actuator per velocity, in the velocities' order (the controllers' τ is
    in joint order)."""
    n = plant.num_velocities()
    if plant.num_actuators() != n or not np.array_equal(
        plant.MakeActuationMatrix(), np.eye(n)
    ):
        raise ConfigError(
            f"{where}: {plant.num_actuators()} actuators for {n} velocities, "
            "not one per joint in the velocities' order"
        )


def check_actuated(plant: MultibodyPlant, path: Path) -> None:
    """ConfigError unless every velocity has its own actuator (B = I): a
    free body (a second root link) or a joint left without one."""
    free = [
        plant.get_body(index).name() for index in plant.GetFloatingBaseBodies()
    ]
    if free:
        raise ConfigError(
            f"{path}: link(s) {', '.join(free)} would float free (not "
            "connected to the base); the model must be one tree on its base"
        )
    check_one_actuator_per_velocity(plant, path)


def check_moving_mass(
    plant: MultibodyPlant, path: Path, driven_joints: tuple[str, ...]
) -> None:
    """ConfigError naming a driven joint that moves no mass (every link
    beyond it massless): M(q) would be singular."""
    context = plant.CreateDefaultContext()
    diagonal = np.diag(plant.CalcMassMatrix(context))
    for name, value in zip(driven_joints, diagonal, strict=True):
        if not value > 1e-9:
            raise ConfigError(
                f"{path}: joint '{name}' moves no mass (every link "
                "beyond it is massless); give those links an <inertial>"
            )
