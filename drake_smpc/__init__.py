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

docs/guide/architecture.md's "Code map" says which folder holds which block
of the paper.
"""

from drake_smpc.lazy_names import first_use_names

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
__getattr__, __dir__ = first_use_names(__name__, _PUBLIC)
