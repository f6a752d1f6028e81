"""Which controller a scenario runs (``controller: !SmAtmpc {...}``):
a tagged union, like manipulation/station.py's model drivers. Each choice
states only what differs from the parameter table the scenario names.
"""

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

from drake_smpc.config.auxiliary import AuxiliaryParams
from drake_smpc.config.mpc import HofaParams, SlidingModeMpcParams
from drake_smpc.config.params import (
    CMPC_VARIANTS,
    AnncParams,
    ComputedTorqueParams,
    ConstrainedMpcParams,
    ControllerParams,
    PdParams,
)
from drake_smpc.config.requirements import require


@dataclass
class SmAtmpc:
    """``controller: !SmAtmpc {hofa: ..., mpc: ..., auxiliary: ...}``: the
    scenario runs SM-ATMPC. Each section states only what differs from the
    parameter table the scenario names (``controller_params``)."""

    hofa: HofaParams = field(default_factory=HofaParams)
    mpc: SlidingModeMpcParams = field(default_factory=SlidingModeMpcParams)
    auxiliary: AuxiliaryParams = field(default_factory=AuxiliaryParams)

    @property
    def controller_name(self) -> str:
        return "sm-atmpc"

    @classmethod
    def from_table(cls, table: "ControllerParams", block: dict) -> "SmAtmpc":
        """This choice as the table has it (``block``: the YAML mapping)."""
        return cls(
            hofa=copy.deepcopy(table.hofa),
            mpc=copy.deepcopy(table.mpc),
            auxiliary=copy.deepcopy(table.auxiliary),
        )

    def apply_to(self, table: "ControllerParams") -> "ControllerParams":
        return dataclasses.replace(
            table, hofa=self.hofa, mpc=self.mpc, auxiliary=self.auxiliary
        )


@dataclass
class Cmpc(SmAtmpc):
    """``controller: !Cmpc {variant: cmpc-2, cost: {...}, ...}``: a CMPC
    baseline (its ``cost`` overrides the variant's; the tube sections as
    for ``!SmAtmpc``)."""

    variant: str = "cmpc"
    cost: ConstrainedMpcParams = field(default_factory=ConstrainedMpcParams)

    @property
    def controller_name(self) -> str:
        return self.variant

    @classmethod
    def from_table(cls, table: "ControllerParams", block: dict) -> "Cmpc":
        tube = SmAtmpc.from_table(table, block)
        variant = block.get("variant", "cmpc")
        cost = table.cmpc.get(variant, ConstrainedMpcParams())
        return cls(
            tube.hofa, tube.mpc, tube.auxiliary, variant, copy.deepcopy(cost)
        )

    def apply_to(self, table: "ControllerParams") -> "ControllerParams":
        require(
            self.variant in CMPC_VARIANTS,
            f"controller: !Cmpc variant '{self.variant}' is not one of: "
            f"{', '.join(CMPC_VARIANTS)}",
        )
        cmpc = dict(table.cmpc)
        cmpc[self.variant] = self.cost
        return dataclasses.replace(super().apply_to(table), cmpc=cmpc)


class _SectionChoice:
    """A choice whose YAML mapping is one section of the table: the
    section's own fields (the class also derives from its params type)."""

    section: ClassVar[str]
    params_type: ClassVar[type]
    name: ClassVar[str]

    @property
    def controller_name(self) -> str:
        return self.name

    @classmethod
    def from_table(cls, table: "ControllerParams", block: dict):
        return cls(**dataclasses.asdict(getattr(table, cls.section)))

    def apply_to(self, table: "ControllerParams") -> "ControllerParams":
        values = self.params_type(**dataclasses.asdict(self))
        return dataclasses.replace(table, **{self.section: values})


@dataclass
class Pd(_SectionChoice, PdParams):
    """``controller: !Pd {kp: ..., ...}``: PD baseline."""

    section: ClassVar[str] = "pd"
    params_type: ClassVar[type] = PdParams
    name: ClassVar[str] = "pd"


@dataclass
class Annc(_SectionChoice, AnncParams):
    """``controller: !Annc {...}``: ANNC baseline."""

    section: ClassVar[str] = "annc"
    params_type: ClassVar[type] = AnncParams
    name: ClassVar[str] = "annc"


@dataclass
class ComputedTorque(_SectionChoice, ComputedTorqueParams):
    """``controller: !ComputedTorque {kp: ..., ...}``: Drake's
    InverseDynamicsController baseline."""

    section: ClassVar[str] = "computed_torque"
    params_type: ClassVar[type] = ComputedTorqueParams
    name: ClassVar[str] = "computed-torque"


@dataclass
class Registered:
    """``controller: !Registered {name: joint-pd}``: a controller registered
    with ``controllers.register_controller`` (e.g. by a ``--plugin``)."""

    name: str = ""

    @property
    def controller_name(self) -> str:
        return self.name

    @classmethod
    def from_table(cls, table: "ControllerParams", block: dict) -> "Registered":
        return cls()

    def apply_to(self, table: "ControllerParams") -> "ControllerParams":
        return table


# Which controller a scenario runs, and how: a tagged union, like
# manipulation/station.py's model drivers. None: SM-ATMPC with the table.
ControllerChoice = SmAtmpc | Cmpc | Pd | Annc | ComputedTorque | Registered
