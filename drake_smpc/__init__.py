"""drake_smpc: sliding mode-based adaptive tube MPC as Drake systems.

The public names below are imported on first use (so ``drake-smpc --help``
does not load Drake):

- ``build_closed_loop``, ``ClosedLoop``: the diagram
  (``closed_loop/diagram.py``);
- ``simulate``, ``SimulationResult``: a run (``closed_loop/simulation.py``);
- ``write_run``: its files (``reporting/run_files.py``);
- ``register_controller``, ``ControllerSetting``: your own controller
  (``closed_loop/registry.py``, ``systems/contract.py``);
- ``ArmDescription``, ``populate_arm``, ``make_arm_plant``,
  ``make_controller``: your own arm, and any controller for your own
  diagram (``config/arm.py``, ``arm/plant.py``,
  ``closed_loop/constructors.py``);
- ``load_scenario``, ``load_scenario_file``, ``load_controller_params``:
  the configuration (``config/``);
- ``ConfigError``, ``DivergenceError``: the error types (``errors.py``).

The README's "Code map" says which folder holds which block of the paper.
Modules of the flat layout before 0.2 (``drake_smpc.diagram``,
``drake_smpc.mpc``, ...) still import, with a DeprecationWarning naming
their new places (``_MOVED``): their names are the real objects.
"""

import importlib.abc
import importlib.util
import sys
import warnings
from importlib import import_module

_PUBLIC = {
    "build_closed_loop": "drake_smpc.closed_loop.diagram",
    "ClosedLoop": "drake_smpc.closed_loop.diagram",
    "simulate": "drake_smpc.closed_loop.simulation",
    "SimulationResult": "drake_smpc.closed_loop.simulation",
    "write_run": "drake_smpc.reporting.run_files",
    "register_controller": "drake_smpc.closed_loop.registry",
    "ControllerSetting": "drake_smpc.systems.contract",
    "make_controller": "drake_smpc.closed_loop.constructors",
    "ArmDescription": "drake_smpc.config.arm",
    "make_arm_plant": "drake_smpc.arm.plant",
    "populate_arm": "drake_smpc.arm.plant",
    "load_scenario": "drake_smpc.config",
    "load_scenario_file": "drake_smpc.config",
    "load_controller_params": "drake_smpc.config",
    "ConfigError": "drake_smpc.errors",
    "DivergenceError": "drake_smpc.errors",
}
__all__ = sorted(_PUBLIC)

# The flat modules of the layout before 0.2 → the modules their names
# live in now, searched in this order.
_MOVED = {
    "annc_law": ("systems.baselines.annc_law",),
    "arm_description": ("arm.description",),
    "auxiliary": ("systems.auxiliary.model", "systems.auxiliary.controller"),
    "auxiliary_law": ("systems.auxiliary.law",),
    "baselines": ("systems.baselines.pd", "systems.baselines.annc"),
    "bench": ("studies.bench.measure", "studies.bench.report"),
    "checks": ("systems.checks",),
    "comparison": ("studies.compare", "reporting.figures", "reporting.tables"),
    "controllers": (
        "closed_loop.registry",
        "systems.contract",
        "systems.sm_atmpc",
        "systems.baselines.cmpc",
        "systems.baselines.computed_torque",
    ),
    "diagram": ("closed_loop.diagram", "systems.sources", "closed_loop.wiring"),
    "draw_model": ("studies.sweep.draws",),
    "drawing": ("reporting.drawing",),
    "hofa_model": ("systems.hofa_model",),
    "leaf_systems": ("systems.leaf_systems",),
    "metrics": ("closed_loop.metrics",),
    "mpc": (
        "systems.mpc.system",
        "systems.mpc.qp",
        "systems.mpc.formulations",
        "systems.mpc.preview",
        "systems.mpc.rows",
        "systems.mpc.program",
    ),
    "plant": ("arm.plant", "arm.uncertainty"),
    "plotting": ("reporting.plots",),
    "progress": ("reporting.progress",),
    "rbf": ("systems.auxiliary.rbf",),
    "reference": ("systems.reference",),
    "run_files": ("reporting.run_files", "io.files"),
    "sensors": ("systems.sensors",),
    "simulation": (
        "closed_loop.simulation",
        "closed_loop.divergence",
        "closed_loop.diagram",
    ),
    "stiffness": ("studies.stiffness",),
    "sweep": (
        "studies.sweep.run",
        "studies.sweep.specs",
        "studies.sweep.summary",
    ),
    "visualization": ("closed_loop.meshcat", "reporting.replay"),
}


def __getattr__(name: str):
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'drake_smpc' has no attribute '{name}'")


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """``import drake_smpc.diagram`` gives a forwarding module whose names
    are the ones of the modules ``_MOVED`` lists (the real objects, looked
    up on first use), with a DeprecationWarning naming them."""

    def find_spec(self, fullname, path=None, target=None):
        package, _, name = fullname.rpartition(".")
        if package != __name__ or name not in _MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        return None  # the default module object

    def exec_module(self, module) -> None:
        old = module.__name__.rpartition(".")[2]
        places = [f"{__name__}.{place}" for place in _MOVED[old]]
        warnings.warn(
            f"{module.__name__} is gone; its names are in "
            f"{', '.join(places)}",
            DeprecationWarning,
            stacklevel=2,
        )

        def forward(name: str):
            for place in places:
                found = import_module(place)
                if hasattr(found, name):
                    return getattr(found, name)
            raise AttributeError(
                f"{module.__name__} (moved to {', '.join(places)}) has no "
                f"'{name}'; the README's Code map says where things are"
            )

        module.__getattr__ = forward


if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
    sys.meta_path.append(_MovedModuleFinder())
