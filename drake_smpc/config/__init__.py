"""Typed configuration: scenarios, controller parameters, simulator options.

Everything is a dataclass loaded with ``pydrake.common.yaml.yaml_load_typed``
(the way ``manipulation/station.py`` loads scenarios); a file Drake's loader
refuses is checked field by field against the same dataclasses
(``schema.py``) so the error names the field; sizes and signs are checked
by each dataclass's ``validate``.

The paper's parameter table (docs/method.md §10) lives in
``drake_smpc/params/controllers.yaml``; the named scenarios in
``drake_smpc/scenarios/*.yaml``. The names below are the ones users import
(``from drake_smpc.config import load_scenario``). They are imported on
first use, so that importing one module of the package
(``drake_smpc.config.joint_ranges`` in the figure worker) does not load
the loaders and Drake's YAML and trajectories with it.
"""

from drake_smpc.lazy_names import first_use_names

# Each public name and the module of this package that defines it.
_PUBLIC = {
    "ADAPTATION_ERRORS": "drake_smpc.config.auxiliary",
    "ARM_MODELS": "drake_smpc.config.scenario",
    "AnncParams": "drake_smpc.config.params",
    "AuxiliaryParams": "drake_smpc.config.auxiliary",
    "BACKUP_SOLVERS": "drake_smpc.config.mpc",
    "CMPC_VARIANTS": "drake_smpc.config.params",
    "ComputedTorqueParams": "drake_smpc.config.params",
    "ConstrainedMpcParams": "drake_smpc.config.params",
    "ConstraintLayerParams": "drake_smpc.config.auxiliary",
    "ControllerParams": "drake_smpc.config.params",
    "ControllerSelection": "drake_smpc.config.scenario",
    "Disturbance": "drake_smpc.config.scenario",
    "DivergenceBounds": "drake_smpc.config.scenario",
    "FEEDBACK_UNITS": "drake_smpc.config.auxiliary",
    "HofaParams": "drake_smpc.config.mpc",
    "JointConstraints": "drake_smpc.config.scenario",
    "ObservationNoise": "drake_smpc.config.scenario",
    "OsqpOptions": "drake_smpc.config.mpc",
    "PACKAGE_DIRECTORY": "drake_smpc.config.loading",
    "PARAMS_DIRECTORY": "drake_smpc.config.loading",
    "PdParams": "drake_smpc.config.params",
    "PlantOptions": "drake_smpc.config.scenario",
    "QuinticWaypoints": "drake_smpc.config.scenario",
    "RbfNetworkParams": "drake_smpc.config.auxiliary",
    "ReferenceConfig": "drake_smpc.config.scenario",
    "SCENARIO_DIRECTORY": "drake_smpc.config.loading",
    "Scenario": "drake_smpc.config.scenario",
    "ServoConfig": "drake_smpc.config.scenario",
    "Sinusoid": "drake_smpc.config.scenario",
    "SlidingModeMpcParams": "drake_smpc.config.mpc",
    "controller_params_for": "drake_smpc.config.loading",
    "default_simulator_config": "drake_smpc.config.simulator",
    "derived_simulator_config": "drake_smpc.config.simulator",
    "held_signal_periods": "drake_smpc.config.simulator",
    "simulator_config_choice": "drake_smpc.config.simulator",
    "load_controller_params": "drake_smpc.config.loading",
    "load_scenario": "drake_smpc.config.loading",
    "load_scenario_file": "drake_smpc.config.loading",
    "load_scenario_source": "drake_smpc.config.loading",
    "load_typed_file": "drake_smpc.config.loading",
    "paper_scenario_names": "drake_smpc.config.loading",
    "scenario_controller_params": "drake_smpc.config.loading",
    "scenario_names": "drake_smpc.config.loading",
    "selected_controller": "drake_smpc.config.loading",
}
__all__ = list(_PUBLIC)
__getattr__, __dir__ = first_use_names(__name__, _PUBLIC)
