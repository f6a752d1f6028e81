"""The controllers the closed loop can run, by name: the built-in
``ControllerEntry``s, each declared beside its system (this module only
collects them, one line each, in ``BUILT_IN``), then the registered ones.

Your own controller is one call:

    register_controller("my-pd", build_my_pd)

where ``build_my_pd(setting: ControllerSetting) -> System``. It is then
available to ``build_closed_loop``, ``simulate``, ``compare``, ``sweep``
(the entry travels whole to the Dask workers) and the CLI (``--plugin
MODULE`` imports a module that registers controllers). See
docs/guide/controllers.md.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable

from pydrake.systems.framework import System

from drake_smpc.config.params import ControllerParams
from drake_smpc.errors import ConfigError, did_you_mean
from drake_smpc.systems.baselines.annc import ANNC_ENTRY
from drake_smpc.systems.baselines.cmpc import CMPC_ENTRIES
from drake_smpc.systems.baselines.computed_torque import COMPUTED_TORQUE_ENTRY
from drake_smpc.systems.baselines.pd import PD_ENTRY
from drake_smpc.systems.contract import ControllerEntry, ControllerSetting
from drake_smpc.systems.sm_atmpc import SM_ATMPC_ENTRY

# The built-in controllers, SM-ATMPC first (the order of every listing).
BUILT_IN: tuple[ControllerEntry, ...] = (
    SM_ATMPC_ENTRY,
    PD_ENTRY,
    ANNC_ENTRY,
    *CMPC_ENTRIES,
    COMPUTED_TORQUE_ENTRY,
)
SM_ATMPC = SM_ATMPC_ENTRY.name
PD = PD_ENTRY.name
ANNC = ANNC_ENTRY.name
COMPUTED_TORQUE = COMPUTED_TORQUE_ENTRY.name

# User-registered controllers. A plugin table, like Drake's own.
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
    sections: tuple[str, ...] = (),
) -> ControllerEntry:
    """Makes ``name`` a controller of every command (see the module doc).

    Registering the same name again replaces the entry; a built-in name is
    an error."""
    return register_entry(
        ControllerEntry(
            name,
            build,
            label=label,
            summary=summary,
            color=color,
            models_gravity=models_gravity,
            validate=validate,
            sections=tuple(sections),
        )
    )


def register_entry(entry: ControllerEntry) -> ControllerEntry:
    """``register_controller`` for an entry made already (a sweep's
    worker registers the entries it is sent this way)."""
    name = entry.name
    if not name or any(c.isspace() or c == "," for c in name):
        raise ConfigError(
            f"controller name {name!r} must be non-empty, without spaces "
            "or commas"
        )
    if any(name == built_in.name for built_in in BUILT_IN):
        raise ConfigError(f"'{name}' is a built-in controller; choose another")
    known = {field.name for field in dataclasses.fields(ControllerParams)}
    unknown = [
        section
        for section in entry.sections
        if not isinstance(section, str) or section not in known
    ]
    if isinstance(entry.sections, str) or unknown:
        raise ConfigError(
            f"controller '{name}': sections must be a tuple of the parameter "
            f"table's sections ({', '.join(known)}), got {entry.sections!r}"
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


def controller_entries() -> dict[str, ControllerEntry]:
    """Name → entry: the built-in controllers (SM-ATMPC first), then the
    registered ones."""
    return {entry.name: entry for entry in BUILT_IN} | _REGISTERED


def controller_names() -> list[str]:
    """Every controller name, SM-ATMPC first."""
    return list(controller_entries())


def find_controller(name: str) -> ControllerEntry:
    """The entry of ``name``; ConfigError naming the known ones if none."""
    entries = controller_entries()
    if name not in entries:
        raise ConfigError(
            f"unknown controller '{name}';{did_you_mean(name, entries)} "
            f"choose one of: {', '.join(entries)}"
        )
    return entries[name]


def mpc_variants() -> list[str]:
    """The tube MPCs the paper's Fig. 7 compares, SM-ATMPC first."""
    return [n for n, e in controller_entries().items() if e.tube_mpc]
