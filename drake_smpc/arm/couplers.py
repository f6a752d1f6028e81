"""Coupled joints of a model file (a URDF ``<mimic>``, an SDFormat
``<axis><mimic>``): Drake's parser turns each into a coupler constraint
q_follower = multiplier · q_leader + offset.

The controllers drive independent joints (one actuator per velocity), and
a joint cannot be welded while a constraint names it. So a coupled pair is
locked together, the follower at multiplier · q_leader + offset, with the
constraint released first; a pair with a driven joint is refused with one
line naming both. Nothing is dropped silently.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

from pydrake.multibody.plant import MultibodyPlant

from drake_smpc.errors import ConfigError

# |locked position given − the one the coupling implies| accepted [rad, m].
COUPLING_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Coupling:
    """q_follower = multiplier · q_leader + offset."""

    follower: str
    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


def model_couplings(path: Path, text: str | None) -> list[Coupling]:
    """The couplings of a URDF or SDFormat model (``text``, else the file at
    ``path``); none for other formats."""
    if path.suffix.lower() not in (".urdf", ".sdf"):
        return []
    try:
        root = ElementTree.fromstring(
            text if text is not None else path.read_text()
        )
    except ElementTree.ParseError as error:
        raise ConfigError(f"{path}: not valid XML: {error}") from None
    couplings = []
    for joint in root.iter("joint"):
        for mimic in (joint.find("mimic"), joint.find("axis/mimic")):
            if mimic is not None and mimic.get("joint"):
                couplings.append(_coupling(joint.get("name", ""), mimic))
    return couplings


def _coupling(follower: str, mimic: ElementTree.Element) -> Coupling:
    """URDF gives multiplier and offset as attributes, SDFormat as
    children."""

    def value(name: str, default: float) -> float:
        child = mimic.find(name)
        text = mimic.get(name) if child is None else child.text
        return default if text is None else float(text)

    return Coupling(
        follower=follower,
        leader=mimic.get("joint"),
        multiplier=value("multiplier", 1.0),
        offset=value("offset", 0.0),
    )


def release_couplings(
    plant: MultibodyPlant, couplings: list[Coupling], path: Path
) -> None:
    """Removes the coupler constraints the parser added for ``couplings``
    (``locked_coupled_positions`` then locks each pair together); a
    ConfigError if the model holds constraints that are not its mimics."""
    constraints = plant.GetConstraintIds()
    if len(constraints) != len(couplings):
        raise ConfigError(
            f"{path}: the model has {len(constraints)} constraint(s) but "
            f"{len(couplings)} mimic joint(s); a driven arm keeps no "
            "constraints other than coupled (mimic) joints"
        )
    for constraint in constraints:
        plant.RemoveConstraint(constraint)


def locked_coupled_positions(
    couplings: list[Coupling],
    driven: set[str],
    locked_positions: dict[str, float],
    path: Path,
) -> dict[str, float]:
    """The locked positions with each coupled follower's set by its leader
    (ConfigError naming both joints for a pair with a driven joint, or a
    follower given a position its leader's contradicts)."""
    positions = dict(locked_positions)
    for coupling in couplings:
        if {coupling.follower, coupling.leader} & driven:
            raise ConfigError(
                f"{path}: joint '{coupling.follower}' mimics "
                f"'{coupling.leader}' (a coupled pair); coupled joints "
                "cannot be driven: leave both out of plant.arm.driven_joints "
                "(they are then locked together)"
            )
    given = dict(positions)
    # Leaders first: a follower may lead another (a chain of mimics).
    for coupling in _leaders_first(couplings):
        pair = f"'{coupling.follower}' mimics '{coupling.leader}'"
        implied = coupling.multiplier * float(
            positions.get(coupling.leader, 0.0)
        ) + coupling.offset
        stated = given.get(coupling.follower)
        if stated is not None and abs(float(stated) - implied) > (
            COUPLING_TOLERANCE
        ):
            raise ConfigError(
                f"plant.arm.locked_positions: joint {pair}, so it is locked "
                f"at {implied:g}, not {float(stated):g}"
            )
        positions[coupling.follower] = implied
    return positions


def _leaders_first(couplings: list[Coupling]) -> list[Coupling]:
    """The couplings ordered so that a follower's leader is set before it
    (ConfigError for a cycle)."""
    ordered, pending = [], list(couplings)
    while pending:
        followers = {coupling.follower for coupling in pending}
        ready = [c for c in pending if c.leader not in followers]
        if not ready:
            names = ", ".join(sorted(followers))
            raise ConfigError(f"mimic joints form a cycle: {names}")
        ordered += ready
        pending = [c for c in pending if c not in ready]
    return ordered
