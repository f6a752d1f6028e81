"""The controllers the closed loop can run, by name: one
``ControllerEntry`` each (builder, validator, summary).

The shipped controllers are built by ``_built_in``; your own is one call:

    register_controller("my-pd", build_my_pd)

where ``build_my_pd(setting: ControllerSetting) -> System``. It is then
available to ``build_closed_loop``, ``simulate``, ``compare``, ``sweep``
(the entry travels to the Dask workers) and the CLI (``--plugin MODULE``
imports a module that registers controllers). See the README, "Add your
own controller".
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from pydrake.systems.framework import (
    System,
)

from drake_smpc.config.choices import (
    Annc,
    Cmpc,
    ComputedTorque,
    Pd,
    SmAtmpc,
)
from drake_smpc.config.loading import validate_controller
from drake_smpc.config.params import ControllerParams
from drake_smpc.errors import ConfigError
from drake_smpc.systems.baselines.annc import AdaptiveNnController
from drake_smpc.systems.baselines.cmpc import cmpc_builder
from drake_smpc.systems.baselines.computed_torque import (
    ComputedTorqueController,
)
from drake_smpc.systems.baselines.pd import PdController
from drake_smpc.systems.contract import ControllerSetting
from drake_smpc.systems.sm_atmpc import build_sm_atmpc

SM_ATMPC = "sm-atmpc"
PD = "pd"
ANNC = "annc"
COMPUTED_TORQUE = "computed-torque"


@dataclass(frozen=True)
class ControllerEntry:
    """A controller the closed loop can run.

    Args:
        name: the name users select it by (``--controller NAME``).
        build: ``build(setting) -> System`` following the port contract.
        models_gravity: the controller compensates gravity itself, so the
            firmware's gravity feed-forward is off in its loop.
        validate: ``validate(params, num_joints)`` raises
            ``drake_smpc.errors.ConfigError`` for parameters it cannot use
            (called before anything is built; the CLI prints it as one
            line, exit 2).
        summary: one line for ``--help`` and the README table.
        label: how figures name it (default: ``name``).
        color: its colour in every figure (default: one of
            ``reporting.styles.OTHER_COLORS``).
        choice: the scenario's ``controller: !Tag {...}`` type that selects
            it (``config/choices.py``; None: ``!Registered {name: ...}``).
        mpc_variant: one of the MPC formulations the paper compares in
            Fig. 7 (SM-ATMPC and the CMPC variants).
    """

    name: str
    build: Callable[[ControllerSetting], System]
    models_gravity: bool = False
    validate: Callable[[ControllerParams, int], None] | None = None
    summary: str = ""
    label: str = ""
    color: str = ""
    choice: type | None = None
    mpc_variant: bool = False

    @property
    def figure_label(self) -> str:
        return self.label or self.name


# User-registered controllers (the built-in ones are made per parameter
# table by ``controller_entries``). A plugin table, like Drake's own.
_REGISTERED: dict[str, ControllerEntry] = {}


def register_controller(
    name: str,
    build: Callable[[ControllerSetting], System],
    *,
    models_gravity: bool = False,
    validate: Callable[[ControllerParams, int], None] | None = None,
    summary: str = "",
    label: str = "",
    color: str = "",
) -> ControllerEntry:
    """Makes ``name`` a controller of every command (see the module doc).

    Registering the same name again replaces the entry; a built-in name is
    an error."""
    if not name or any(c.isspace() or c == "," for c in name):
        raise ConfigError(
            f"controller name {name!r} must be non-empty, without spaces "
            "or commas"
        )
    if name in _built_in_names(ControllerParams()):
        raise ConfigError(f"'{name}' is a built-in controller; choose another")
    entry = ControllerEntry(
        name,
        build,
        models_gravity,
        validate,
        summary,
        label=label,
        color=color,
    )
    _REGISTERED[name] = entry
    return entry


def unregister_controller(name: str) -> None:
    """Removes a registered controller (no error if it is unknown)."""
    _REGISTERED.pop(name, None)


def registered_controllers() -> dict[str, ControllerEntry]:
    """The user-registered entries (a copy)."""
    return dict(_REGISTERED)


def load_plugin(module: str) -> None:
    """Imports ``module``, which registers its controllers on import."""
    try:
        importlib.import_module(module)
    except ImportError as error:
        raise ConfigError(
            f"cannot import controller plugin '{module}': {error}"
        ) from None


def controller_entries(params: ControllerParams) -> dict[str, ControllerEntry]:
    """Name → entry: the built-in controllers (SM-ATMPC first, the CMPC
    variants of ``params.cmpc``), then the registered ones."""
    entries = _built_in(params)
    entries.update(_REGISTERED)
    return entries


def controller_names(params: ControllerParams) -> list[str]:
    """Every controller name, SM-ATMPC first."""
    return list(controller_entries(params))


def find_controller(name: str, params: ControllerParams) -> ControllerEntry:
    """The entry of ``name``; ConfigError naming the known ones if none."""
    entries = controller_entries(params)
    if name not in entries:
        raise ConfigError(
            f"unknown controller '{name}'; choose one of: "
            f"{', '.join(entries)}"
        )
    return entries[name]


def build_pd(setting: ControllerSetting) -> PdController:
    """PD baseline (docs/method.md §7.1)."""
    return PdController(setting.params.pd, setting.limits.effort_nm)


def build_annc(setting: ControllerSetting) -> AdaptiveNnController:
    """Adaptive NN control baseline (docs/method.md §7.2)."""
    return AdaptiveNnController(setting.params.annc, setting.limits.effort_nm)


def _validator(name: str) -> Callable[[ControllerParams, int], None]:
    def validate(params: ControllerParams, num_joints: int) -> None:
        validate_controller(params, num_joints, name)

    return validate


def _built_in_names(params: ControllerParams) -> list[str]:
    return [SM_ATMPC, PD, ANNC, *params.cmpc, COMPUTED_TORQUE]


MPC = {"mpc_variant": True}  # one of Fig. 7's MPC formulations


def _entry(
    name: str, build, label: str, summary: str, choice: type, **more
) -> ControllerEntry:
    """A built-in entry: its validator and the given identity (its figure
    colour is ``reporting.styles``')."""
    return ControllerEntry(
        name,
        build,
        validate=_validator(name),
        summary=summary,
        label=label,
        choice=choice,
        **more,
    )


def _built_in(params: ControllerParams) -> dict[str, ControllerEntry]:
    tube = "the paper's sliding-mode adaptive tube MPC"
    entries = [
        _entry(SM_ATMPC, build_sm_atmpc, "SM-ATMPC", tube, SmAtmpc, **MPC),
        _entry(PD, build_pd, "PD", "PD baseline", Pd),
        _entry(ANNC, build_annc, "ANNC", "adaptive NN control baseline", Annc),
    ]
    entries += [
        _entry(
            variant,
            cmpc_builder(variant),
            variant.upper(),
            "constrained-MPC baseline (standard cost)",
            Cmpc,
            **MPC,
        )
        for variant in params.cmpc
    ]
    entries.append(
        _entry(
            COMPUTED_TORQUE,
            ComputedTorqueController,
            "computed torque",
            "Drake's InverseDynamicsController, wrong-mass model",
            ComputedTorque,
            models_gravity=True,
        )
    )
    return {entry.name: entry for entry in entries}


def mpc_variants(params: ControllerParams) -> list[str]:
    """The MPC formulations of the paper's Fig. 7, SM-ATMPC first."""
    return [n for n, e in controller_entries(params).items() if e.mpc_variant]
