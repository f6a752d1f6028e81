"""Loading an arm description into a MultibodyPlant, the way real
descriptions come: a world joint or none, massless frames and links,
``package://`` meshes, no transmissions.

``add_arm_model`` parses the model (through ``model_file.py``), welds its
base to the world unless the model already fixes it, welds every joint
that is not driven at its locked position (so it costs nothing), adds one
actuator per driven joint (with the model's effort limit, or the
description's) and sets the description's limit overrides. The plant is
not finalized; ``actuation.py`` checks it once it is. Every problem
is a ConfigError of one line naming the link, joint or field.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

from pydrake.common.eigen_geometry import AngleAxis
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    BodyIndex,
    Joint,
    ModelInstanceIndex,
    RigidBody,
)

from drake_smpc.arm.actuation import actuate, override_limits
from drake_smpc.arm.couplers import (
    locked_coupled_positions,
    model_couplings,
    release_couplings,
)
from drake_smpc.arm.merging import add_merged_copy
from drake_smpc.arm.model_file import (
    make_package_map,
    model_path,
    usable_model_text,
)
from drake_smpc.arm.model_text import parser_warnings_named
from drake_smpc.config.arm import ArmDescription
from drake_smpc.errors import ConfigError

DRIVABLE_JOINT_TYPES = ("revolute", "prismatic")
FLANGE_LINK_NAME = "flange"
PAYLOAD_BODY_NAME = "payload"


@dataclass(frozen=True)
class LoadedArm:
    """What ``add_arm_model`` put into the plant."""

    instance: ModelInstanceIndex
    path: Path
    driven_joints: tuple[str, ...]
    tool_body: RigidBody


def parse_model(
    plant: MultibodyPlant,
    path: Path,
    text: str | None,
    packages: PackageMap,
) -> ModelInstanceIndex:
    """The one model instance of ``path`` (or of its rewritten ``text``)."""
    parser = Parser(plant)
    try:
        parser.package_map().AddMap(packages)  # may clash with Drake's own
        with parser_warnings_named(path):
            if text is None:
                instances = parser.AddModels(str(path))
            else:
                file_type = path.suffix.lower().removeprefix(".")
                instances = parser.AddModelsFromString(text, file_type)
    except (RuntimeError, ElementTree.ParseError) as error:
        first_line = str(error).strip().splitlines()[0]
        raise ConfigError(
            f"{path}: cannot parse the model: {first_line}"
        ) from None
    if len(instances) != 1:
        raise ConfigError(
            f"{path}: holds {len(instances)} models; an arm description "
            "needs exactly one"
        )
    return instances[0]


def _joints(plant: MultibodyPlant, instance=None) -> list[Joint]:
    """The joints of ``instance`` (None: of the whole plant)."""
    indices = (
        plant.GetJointIndices()
        if instance is None
        else plant.GetJointIndices(instance)
    )
    return [plant.get_joint(i) for i in indices]


def _bodies(plant: MultibodyPlant, instance=None) -> list[RigidBody]:
    """The bodies of ``instance`` (None: all but the world)."""
    indices = (
        range(1, plant.num_bodies())
        if instance is None
        else plant.GetBodyIndices(instance)
    )
    return [plant.get_body(BodyIndex(int(i))) for i in indices]


def _inboard_joints(plant, instance=None) -> dict[int, Joint]:
    """Child body index → the joint that carries it."""
    return {int(j.child_body().index()): j for j in _joints(plant, instance)}


def _depth(body: RigidBody, inboard: dict[int, Joint]) -> int:
    depth = 0
    while int(body.index()) in inboard:
        body = inboard[int(body.index())].parent_body()
        depth += 1
    return depth


def _base_body(plant, instance, arm: ArmDescription, path: Path) -> RigidBody:
    """The link welded to the world: ``arm.base_frame`` or the root."""
    inboard = _inboard_joints(plant, instance)
    world = int(plant.world_body().index())
    if arm.base_frame:
        if not plant.HasBodyNamed(arm.base_frame, instance):
            raise ConfigError(
                f"plant.arm.base_frame: {path} has no link '{arm.base_frame}'"
            )
        return plant.GetBodyByName(arm.base_frame, instance)
    roots = [
        body
        for body in _bodies(plant, instance)
        if int(body.index()) not in inboard
        or int(inboard[int(body.index())].parent_body().index()) == world
    ]
    if len(roots) != 1:
        names = ", ".join(body.name() for body in roots)
        raise ConfigError(
            f"{path}: {len(roots)} root links ({names}); the model must be "
            "one tree on one base link"
        )
    return roots[0]


def _fix_base(plant, instance, base: RigidBody, path: Path) -> None:
    """Welds ``base`` to the world unless the model's own joint does."""
    joint = _inboard_joints(plant, instance).get(int(base.index()))
    if joint is None:
        plant.WeldFrames(plant.world_frame(), base.body_frame())
    elif joint.parent_body().index() != plant.world_body().index():
        raise ConfigError(
            f"{path}: base link '{base.name()}' hangs on joint "
            f"'{joint.name()}' from '{joint.parent_body().name()}'; the base "
            "must be a root link"
        )
    elif joint.num_velocities() > 0:
        raise ConfigError(
            f"{path}: joint '{joint.name()}' ({joint.type_name()}) lets the "
            f"base '{base.name()}' move; the base must be fixed to the world"
        )


def movable_joints(plant, instance) -> list[Joint]:
    """The joints with a velocity, base to tip (by their depth)."""
    inboard = _inboard_joints(plant, instance)
    joints = [j for j in _joints(plant, instance) if j.num_velocities() > 0]
    return sorted(joints, key=lambda j: _depth(j.child_body(), inboard))


def _driven(
    joints: list[Joint], arm: ArmDescription, path: Path
) -> list[Joint]:
    names = [j.name() for j in joints]
    for joint in joints:  # each is driven or locked
        if joint.type_name() not in DRIVABLE_JOINT_TYPES:
            raise ConfigError(
                f"{path}: joint '{joint.name()}' is {joint.type_name()}; only "
                f"{' and '.join(DRIVABLE_JOINT_TYPES)} joints can be driven "
                "or locked"
            )
    for name in [*arm.driven_joints, *arm.locked_positions]:
        if name not in names:
            raise ConfigError(
                f"plant.arm: {path} has no movable joint '{name}'; its movable "
                f"joints are: {', '.join(names)}"
            )
    if not arm.driven_joints:
        return joints
    return [j for j in joints if j.name() in arm.driven_joints]


def _locked_pose(joint: Joint, position: float) -> RigidTransform:
    """X_FM of ``joint`` at ``position``."""
    if joint.type_name() == "revolute":
        return RigidTransform(
            RotationMatrix(AngleAxis(position, joint.revolute_axis()))
        )
    return RigidTransform(position * joint.translation_axis())


def _lock(
    plant, joints: list[Joint], positions: dict[str, float], path: Path
) -> None:
    """Welds every joint of ``joints`` (revolute or prismatic, checked by
    ``_driven``) at its locked position (``positions``, else 0)."""
    for joint in joints:
        position = float(positions.get(joint.name(), 0.0))
        lower = joint.position_lower_limits()[0]
        upper = joint.position_upper_limits()[0]
        if not lower <= position <= upper:
            raise ConfigError(
                f"plant.arm.locked_positions.{joint.name()} = {position:g} is "
                f"outside the joint's limits [{lower:g}, {upper:g}]"
            )
        for index in plant.GetJointActuatorIndices():
            if plant.get_joint_actuator(index).joint().index() == joint.index():
                plant.RemoveJointActuator(plant.get_joint_actuator(index))
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        pose = _locked_pose(joint, position)
        plant.RemoveJoint(joint)
        plant.WeldFrames(parent, child, pose)


def tool_body(
    plant: MultibodyPlant,
    tool_frame: str = "",
    instance=None,
    where: str = "tool frame",
) -> RigidBody:
    """The link that carries a payload: ``tool_frame``, else ``flange``,
    else the deepest link (the payload body itself left out); ``where``
    names the setting in the error for a missing ``tool_frame``."""
    name = tool_frame or FLANGE_LINK_NAME
    bodies = [
        body
        for body in _bodies(plant, instance)
        if body.name() != PAYLOAD_BODY_NAME
    ]
    for body in bodies:
        if body.name() == name:
            return body
    if tool_frame:
        raise ConfigError(f"{where}: the arm has no link '{tool_frame}'")
    inboard = _inboard_joints(plant)
    return max(bodies, key=lambda body: _depth(body, inboard))


def _prepare(plant, arm: ArmDescription, path, text, packages):
    """Parses, fixes the base and welds the joints not driven; returns
    (instance, driven joints)."""
    instance = parse_model(plant, path, text, packages)
    couplings = model_couplings(path, text)
    release_couplings(plant, couplings, path)
    _fix_base(plant, instance, _base_body(plant, instance, arm, path), path)
    joints = movable_joints(plant, instance)
    driven = _driven(joints, arm, path)
    driven_names = {j.name() for j in driven}
    positions = locked_coupled_positions(
        couplings, driven_names, arm.locked_positions, path
    )
    _lock(
        plant,
        [j for j in joints if j.name() not in driven_names],
        positions,
        path,
    )
    if not driven:
        raise ConfigError(f"{path}: no joint to drive")
    return instance, driven


def _probe(arm: ArmDescription, path, text, packages, geometry: bool):
    """The model parsed, based and locked in a finalized plant of its own
    (with a SceneGraph if ``geometry``): (plant, SceneGraph or None,
    instance, driven joints)."""
    probe = MultibodyPlant(time_step=0.0)
    scene_graph = None
    if geometry:
        scene_graph = SceneGraph()
        probe.RegisterAsSourceForSceneGraph(scene_graph)
    instance, driven = _prepare(probe, arm, path, text, packages)
    probe.Finalize()
    return probe, scene_graph, instance, driven


def _velocity_order(probe, instance, driven) -> list[str]:
    """The driven joints in the order of the finalized plant's velocities
    (Drake's topological order, which on a branched tree is not the
    joints' depth), so that the actuators are added in that order and
    B = I."""
    return sorted(
        (joint.name() for joint in driven),
        key=lambda name: probe.GetJointByName(name, instance).velocity_start(),
    )


def _load(plant, arm: ArmDescription, path, text, packages) -> tuple:
    """Parses into ``plant`` (through a probe plant): (instance, driven
    joint names in velocity order, the tool link's name, chosen on the
    probe since merging changes the links' depths). With
    ``arm.merge_welded_links`` the probe is copied with its welded links
    merged, keeping the tool link; else the model is parsed into ``plant``
    once more."""
    probe, scene_graph, probe_instance, driven = _probe(
        arm, path, text, packages, plant.geometry_source_is_registered()
    )
    order = _velocity_order(probe, probe_instance, driven)
    if arm.driven_joints and list(arm.driven_joints) != order:
        raise ConfigError(
            "plant.arm.driven_joints: list them in the model's order (its "
            f"velocities'): {', '.join(order)}"
        )
    if not arm.merge_welded_links:
        instance, _ = _prepare(plant, arm, path, text, packages)
        return instance, order, arm.tool_frame
    tool = tool_body(
        probe, arm.tool_frame, probe_instance, f"plant.arm.tool_frame: {path}"
    )
    inspector = scene_graph.model_inspector() if scene_graph else None
    instance = add_merged_copy(
        probe, probe_instance, plant, frozenset({tool.name()}), inspector
    )
    return instance, order, tool.name()


def add_arm_model(
    plant: MultibodyPlant, arm: ArmDescription, text: str | None = None
) -> LoadedArm:
    """Parses ``arm`` into ``plant`` (not finalized): base fixed, the
    joints not driven welded (and their links merged, unless
    ``arm.merge_welded_links`` is false), one actuator per driven joint in
    the order of the plant's velocities, the limit overrides set.
    ``text``: the model's text to parse in place of the file (e.g. with
    scaled masses)."""
    arm.validate()
    packages = make_package_map(arm)
    path = model_path(arm, packages)
    if text is None:
        text = usable_model_text(path, packages)
    instance, order, tool = _load(plant, arm, path, text, packages)
    driven = [plant.GetJointByName(name, instance) for name in order]
    actuate(plant, instance, driven, arm, path)
    override_limits(driven, arm)
    return LoadedArm(
        instance=instance,
        path=path,
        driven_joints=tuple(order),
        tool_body=tool_body(
            plant, tool, instance, f"plant.arm.tool_frame: {path}"
        ),
    )
