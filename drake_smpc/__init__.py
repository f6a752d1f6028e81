"""drake_smpc: sliding mode-based adaptive tube MPC as Drake systems.

The public names below are imported on first use (so ``drake-smpc --help``
does not load Drake):

- ``build_closed_loop``, ``ClosedLoop``: the diagram (``diagram.py``);
- ``simulate``, ``SimulationResult``: a run (``simulation.py``);
- ``write_run``: its files (``run_files.py``);
- ``register_controller``, ``ControllerSetting``: your own controller
  (``controllers.py``);
- ``load_scenario``, ``load_scenario_file``, ``load_controller_params``:
  the configuration (``config.py``);
- ``ConfigError``, ``DivergenceError``: the error types (``errors.py``).
"""

from importlib import import_module

_PUBLIC = {
    "build_closed_loop": "drake_smpc.diagram",
    "ClosedLoop": "drake_smpc.diagram",
    "simulate": "drake_smpc.simulation",
    "SimulationResult": "drake_smpc.simulation",
    "write_run": "drake_smpc.run_files",
    "register_controller": "drake_smpc.controllers",
    "ControllerSetting": "drake_smpc.controllers",
    "load_scenario": "drake_smpc.config",
    "load_scenario_file": "drake_smpc.config",
    "load_controller_params": "drake_smpc.config",
    "ConfigError": "drake_smpc.errors",
    "DivergenceError": "drake_smpc.errors",
}
__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'drake_smpc' has no attribute '{name}'")
