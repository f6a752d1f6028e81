"""Welded links merged into one body (Drake 1.58 does not fuse them itself,
drake#23245): the arm's locked joints cost nothing at run time.

``add_merged_copy`` copies a finalized arm (the loader's probe plant) into
the target plant with every cluster of links joined by weld joints made one
rigid body: named after the cluster's inboard link, with the exact combined
spatial inertia (``combined_inertia``), every visual and collision geometry
of the cluster at its pose, and a ``FixedOffsetFrame`` named after each
merged-away link, so frames are still found by their names. The movable
joints (limits, damping, default positions) and actuators are copied; links
listed in ``keep`` stay bodies of their own (the tool link, which carries
the payload body).

M(q), C(q, q̇)q̇ and G(q) equal the unmerged plant's to rounding error
(``tests/test_arms.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.geometry import GeometryInstance
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    BodyIndex,
    FixedOffsetFrame,
    Joint,
    ModelInstanceIndex,
    PrismaticJoint,
    RevoluteJoint,
    RigidBody,
    SpatialInertia,
    WeldJoint,
)

# The loader refuses other movable joints, so these are all a copy meets but
# the floating joints Finalize gave links left off the tree.
COPIED_JOINT_TYPES = ("weld", "revolute", "prismatic")


@dataclass(frozen=True)
class Member:
    """One link of a merged body: its name, pose in the merged body's
    frame, and spatial inertia about its own origin in its own frame."""

    name: str
    pose_in_body: RigidTransform
    spatial_inertia: SpatialInertia


def combined_inertia(members: list[Member]) -> SpatialInertia:
    """The spatial inertia of rigidly joined links about the merged body's
    origin, in its frame: each link's re-expressed and shifted there, then
    summed, in the members' order (so equal inputs give equal bits). Links
    without mass are left out (``+=`` renormalises by the total mass, so a
    zero term would still move the last bits); one member at the body's
    origin is its own inertia, unchanged."""
    massive = [m for m in members if m.spatial_inertia.get_mass() > 0.0]
    members = massive or members[:1]
    if len(members) == 1 and members[0].pose_in_body.IsExactlyIdentity():
        return members[0].spatial_inertia
    total = SpatialInertia.Zero()
    for member in members:
        pose = member.pose_in_body
        total += member.spatial_inertia.ReExpress(pose.rotation()).Shift(
            -pose.translation()
        )
    return total


def _clusters(plant: MultibodyPlant, instance, keep: frozenset[str]):
    """Body index → the index of its cluster's root: walk inboard through
    weld joints, stopping at a movable joint, the world or a kept link."""
    inboard = {
        int(plant.get_joint(index).child_body().index()): plant.get_joint(index)
        for index in plant.GetJointIndices()
    }
    world = int(plant.world_body().index())
    roots = {world: world}
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        while True:
            joint = inboard.get(int(body.index()))
            if joint is None or joint.num_velocities() > 0:
                break
            if body.name() in keep:
                break
            body = joint.parent_body()
        roots[int(index)] = int(body.index())
    return roots


def _pose_in_root(context, roots, body: RigidBody) -> RigidTransform:
    """``body``'s pose in the frame of its cluster's root (exactly the
    identity for the root itself)."""
    root_index = roots[int(body.index())]
    if root_index == int(body.index()):
        return RigidTransform()
    root = body.GetParentPlant().get_body(BodyIndex(root_index))
    return root.EvalPoseInWorld(context).inverse() @ (
        body.EvalPoseInWorld(context)
    )


def _new_body(context, roots, members: list[RigidBody], target, instance):
    """One body for the cluster ``members`` (its root first), named after
    the root, with their combined inertia."""
    copied = [
        Member(
            body.name(),
            _pose_in_root(context, roots, body),
            body.default_spatial_inertia(),
        )
        for body in members
    ]
    inertia = combined_inertia(copied)
    return target.AddRigidBody(members[0].name(), instance, inertia)


def _frame(target, body: RigidBody, pose: RigidTransform, name, instance):
    """``body``'s frame if ``pose`` is the identity; the copy's frame
    ``name`` if it has one (a merged-away link's frame, at this pose);
    else a new frame ``name`` of ``instance``."""
    if pose.IsExactlyIdentity():
        return body.body_frame()
    if target.HasFrameNamed(name, instance):  # copied by _copy_frames
        return target.GetFrameByName(name, instance)
    return target.AddFrame(
        FixedOffsetFrame(name, body.body_frame(), pose, instance)
    )


def _copy_joint(joint: Joint, parent_frame, child_frame) -> Joint:
    name = joint.name()
    if joint.type_name() == "weld":
        return WeldJoint(name, parent_frame, child_frame, joint.X_FM())
    if joint.type_name() == "revolute":
        copy = RevoluteJoint(
            name,
            parent_frame,
            child_frame,
            joint.revolute_axis(),
            joint.default_damping(),
        )
    else:
        copy = PrismaticJoint(
            name,
            parent_frame,
            child_frame,
            joint.translation_axis(),
            damping=joint.default_damping(),
        )
    copy.set_position_limits(
        joint.position_lower_limits(), joint.position_upper_limits()
    )
    copy.set_velocity_limits(
        joint.velocity_lower_limits(), joint.velocity_upper_limits()
    )
    copy.set_acceleration_limits(
        joint.acceleration_lower_limits(), joint.acceleration_upper_limits()
    )
    copy.set_default_positions(joint.default_positions())
    return copy


def _copy_geometry(source, inspector, body, new, pose, target) -> None:
    """``body``'s visual and collision geometries onto ``new``, at
    ``pose`` (``body``'s in ``new``), with their illustration, perception
    and proximity properties; named after ``body`` when it is a merged-away
    link (names are unique per body), and after its model too on the world
    body, which every model shares."""
    prefix = "" if body.name() == new.name() else f"{body.name()}_"
    if new.index() == target.world_body().index():
        model = source.GetModelInstanceName(body.model_instance())
        prefix = f"{model}_{prefix}"
    for geometry in source.GetVisualGeometriesForBody(body):
        copy = GeometryInstance(
            pose @ inspector.GetPoseInFrame(geometry),
            inspector.GetShape(geometry),
            prefix + inspector.GetName(geometry).split("::")[-1],
        )
        copy.set_illustration_properties(
            inspector.GetIllustrationProperties(geometry)
        )
        perception = inspector.GetPerceptionProperties(geometry)
        if perception is not None:
            copy.set_perception_properties(perception)
        target.RegisterVisualGeometry(new, copy)
    for geometry in source.GetCollisionGeometriesForBody(body):
        target.RegisterCollisionGeometry(
            new,
            pose @ inspector.GetPoseInFrame(geometry),
            inspector.GetShape(geometry),
            prefix + inspector.GetName(geometry).split("::")[-1],
            inspector.GetProximityProperties(geometry),
        )


def add_merged_copy(
    source: MultibodyPlant,
    instance: ModelInstanceIndex,
    target: MultibodyPlant,
    keep: frozenset[str] = frozenset(),
    inspector=None,
) -> ModelInstanceIndex:
    """Copies ``instance`` of the finalized ``source`` into ``target`` (not
    finalized) with its welded links merged (module docstring); geometry
    too if ``inspector`` (the source's SceneGraph inspector) is given and
    ``target`` is registered with a SceneGraph. Returns the new instance."""
    context = source.CreateDefaultContext()
    roots = _clusters(source, instance, keep)
    name = source.GetModelInstanceName(instance)
    new_instance = target.AddModelInstance(name)
    world = int(source.world_body().index())
    new_bodies = {world: target.world_body()}
    for root in sorted(set(roots.values()) - {world}):
        members = [source.get_body(BodyIndex(root))] + [
            source.get_body(index)
            for index in source.GetBodyIndices(instance)
            if roots[int(index)] == root and int(index) != root
        ]
        new_bodies[root] = _new_body(
            context, roots, members, target, new_instance
        )
    _copy_frames(
        source, context, instance, roots, new_bodies, target, new_instance
    )
    _copy_joints(
        source, context, instance, roots, new_bodies, target, new_instance
    )
    if inspector is not None and target.geometry_source_is_registered():
        for index in source.GetBodyIndices(instance):
            body = source.get_body(index)
            _copy_geometry(
                source, inspector, body, new_bodies[roots[int(index)]],
                _pose_in_root(context, roots, body), target,
            )  # fmt: skip
    for index in source.GetJointActuatorIndices(instance):
        _copy_actuator(source.get_joint_actuator(index), target, new_instance)
    return new_instance


def _copy_actuator(actuator, target, instance) -> None:
    """The actuator with its effort limit, rotor inertia, gear ratio and
    PD gains (a discrete plant's)."""
    copy = target.AddJointActuator(
        actuator.name(),
        target.GetJointByName(actuator.joint().name(), instance),
        actuator.effort_limit(),
    )
    copy.set_default_rotor_inertia(actuator.default_rotor_inertia())
    copy.set_default_gear_ratio(actuator.default_gear_ratio())
    if actuator.has_controller():
        copy.set_controller_gains(actuator.get_controller_gains())


def _copy_joints(
    source, context, instance, roots, new_bodies, target, new_instance
):
    """Every joint between two clusters (movable ones, and welds to a kept
    link or to the world), between frames on the merged bodies."""
    for index in source.GetJointIndices(instance):
        joint = source.get_joint(index)
        parent = int(joint.parent_body().index())
        child = int(joint.child_body().index())
        if roots[parent] == roots[child]:
            continue  # inside a merged body
        if joint.type_name() not in COPIED_JOINT_TYPES:
            continue  # Finalize's joint of a free link: it floats again
        X_RP = _pose_in_root(context, roots, joint.parent_body())
        parent_frame = _frame(
            target,
            new_bodies[roots[parent]],
            X_RP @ joint.frame_on_parent().GetFixedPoseInBodyFrame(),
            joint.frame_on_parent().name(),
            new_instance,
        )
        child_frame = _frame(
            target,
            new_bodies[child],
            joint.frame_on_child().GetFixedPoseInBodyFrame(),
            joint.frame_on_child().name(),
            new_instance,
        )
        target.AddJoint(_copy_joint(joint, parent_frame, child_frame))


def _copy_frames(
    source, context, instance, roots, new_bodies, target, new_instance
):
    """Every frame of ``instance`` but its clusters' roots' body frames, on
    the merged bodies under its own name: a merged-away link's body frame
    (links welded to the world: on the world frame), the model's own
    frames (an SDFormat ``<frame>``, a parser's joint frame). Frames the
    copy has already (its ``__model__``) are left."""
    for index in source.GetFrameIndices(instance):
        frame = source.get_frame(index)
        if target.HasFrameNamed(frame.name(), new_instance):
            continue
        body = frame.body()
        if frame.is_body_frame() and roots[int(body.index())] == int(
            body.index()
        ):
            continue  # the merged body's own frame
        pose = _pose_in_root(context, roots, body)
        if not frame.is_body_frame():
            pose = pose @ frame.GetFixedPoseInBodyFrame()
        target.AddFrame(
            FixedOffsetFrame(
                frame.name(),
                new_bodies[roots[int(body.index())]].body_frame(),
                pose,
                new_instance,
            )
        )
