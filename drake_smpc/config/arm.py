"""An arm description: a robot's own model file, and how the loop drives it.

The shipped arms are descriptions too (``arm.plant.description_of``); a
user's arm is given in a scenario as ``plant: {arm: {model_file: ...}}``.
"""

from dataclasses import dataclass, field

from drake_smpc.config.joint_ranges import PositionEntry, PositionRanges
from drake_smpc.config.requirements import require, require_positive

MODEL_FILE_SUFFIXES = (".urdf", ".sdf", ".xml")


@dataclass
class ArmDescription:
    """A robot arm as third-party descriptions come (docs/guide/arms.md, "Bring
    your own arm").

    Args:
        model_file: a URDF (``.urdf``), SDFormat (``.sdf``) or MJCF
            (``.xml``) file, or a ``package://`` URL; a relative path is
            taken from the scenario file's folder.
        package_xml: ``package.xml`` files whose packages resolve the
            model's ``package://`` URIs (relative: from the scenario's
            folder).
        package_paths: package name → folder, for packages without a
            ``package.xml``.
        driven_joints: the joints the controller drives, by name, in the
            model's order; empty: every movable joint.
        locked_positions: joint name → position [rad, or m for a prismatic
            joint] of a joint that is not driven; the joints neither driven
            nor listed are locked at 0. A locked joint is welded at load.
        base_frame: the link welded to the world; empty: the model's root
            link. A model that already fixes it to the world (a URDF
            ``world`` joint) is left as it is.
        tool_frame: the link that carries a payload; empty: ``flange`` if
            the model has one, else the deepest link.
        effort_limit_nm, velocity_limit_rad_s, position_limit_rad: one per
            driven joint, in place of the model's limits (empty: the
            model's; a joint with no effort limit in its model needs one).
            A position entry is a symmetric limit or a pair [lower, upper]
            (config/joint_ranges.py).
        merge_welded_links: links joined by weld joints (the locked
            joints' too) become one body with their combined inertia,
            geometry and frames (``arm/merging.py``), so the plant walks
            fewer bodies; false keeps every link a body of its own.
    """

    model_file: str = ""
    package_xml: list[str] = field(default_factory=list)
    package_paths: dict[str, str] = field(default_factory=dict)
    driven_joints: list[str] = field(default_factory=list)
    locked_positions: dict[str, float] = field(default_factory=dict)
    base_frame: str = ""
    tool_frame: str = ""
    effort_limit_nm: list[float] = field(default_factory=list)
    velocity_limit_rad_s: list[float] = field(default_factory=list)
    position_limit_rad: list[PositionEntry] = field(default_factory=list)
    merge_welded_links: bool = True

    def validate(self) -> None:
        require(bool(self.model_file), "plant.arm.model_file is required")
        require(
            self.model_file.startswith("package://")
            or self.model_file.lower().endswith(MODEL_FILE_SUFFIXES),
            f"plant.arm.model_file '{self.model_file}' must be a "
            f"{', '.join(MODEL_FILE_SUFFIXES)} file or a package:// URL",
        )
        both = set(self.driven_joints) & set(self.locked_positions)
        require(
            not both,
            f"plant.arm: joint(s) {', '.join(sorted(both))} are both in "
            "driven_joints and in locked_positions",
        )
        require(
            len(set(self.driven_joints)) == len(self.driven_joints),
            "plant.arm.driven_joints names a joint twice",
        )
        for name in ("effort_limit_nm", "velocity_limit_rad_s"):
            values = getattr(self, name)
            if values:
                require_positive(values, f"plant.arm.{name}")
        if self.position_limit_rad:
            PositionRanges.from_entries(
                self.position_limit_rad, "plant.arm.position_limit_rad"
            )
