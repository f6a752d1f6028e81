"""Typed configuration: scenarios, controller parameters, simulator options.

Everything is a dataclass loaded with ``pydrake.common.yaml.yaml_load_typed``
(the way ``manipulation/station.py`` loads scenarios); a file Drake's loader
refuses is checked field by field against the same dataclasses
(``schema.py``) so the error names the field; sizes and signs are checked
by each dataclass's ``validate``.

The paper's parameter table (docs/method.md §10) lives in
``drake_smpc/params/controllers.yaml``; the named scenarios in
``drake_smpc/scenarios/*.yaml``. The names below are the ones users import
(``from drake_smpc.config import load_scenario``).
"""
from drake_smpc.config.auxiliary import (
    ADAPTATION_ERRORS,
    FEEDBACK_UNITS,
    AuxiliaryParams,
    ConstraintLayerParams,
    RbfNetworkParams,
)
from drake_smpc.config.loading import (
    PACKAGE_DIRECTORY,
    PARAMS_DIRECTORY,
    SCENARIO_DIRECTORY,
    controller_params_for,
    load_controller_params,
    load_scenario,
    load_scenario_file,
    load_scenario_source,
    load_typed_file,
    paper_scenario_names,
    scenario_controller_params,
    scenario_names,
    selected_controller,
)
from drake_smpc.config.mpc import (
    BACKUP_SOLVERS,
    HofaParams,
    OsqpOptions,
    SlidingModeMpcParams,
)
from drake_smpc.config.params import (
    CMPC_VARIANTS,
    AnncParams,
    ComputedTorqueParams,
    ConstrainedMpcParams,
    ControllerParams,
    PdParams,
)
from drake_smpc.config.scenario import (
    ARM_MODELS,
    ControllerSelection,
    Disturbance,
    DivergenceBounds,
    JointConstraints,
    ObservationNoise,
    PlantOptions,
    QuinticWaypoints,
    ReferenceConfig,
    Scenario,
    ServoConfig,
    Sinusoid,
)
from drake_smpc.config.simulator import (
    default_simulator_config,
    derived_simulator_config,
    held_signal_periods,
    simulator_config_choice,
)

__all__ = [
    "ADAPTATION_ERRORS",
    "ARM_MODELS",
    "AnncParams",
    "AuxiliaryParams",
    "BACKUP_SOLVERS",
    "CMPC_VARIANTS",
    "ComputedTorqueParams",
    "ConstrainedMpcParams",
    "ConstraintLayerParams",
    "ControllerParams",
    "ControllerSelection",
    "Disturbance",
    "DivergenceBounds",
    "FEEDBACK_UNITS",
    "HofaParams",
    "JointConstraints",
    "ObservationNoise",
    "OsqpOptions",
    "PACKAGE_DIRECTORY",
    "PARAMS_DIRECTORY",
    "PdParams",
    "PlantOptions",
    "QuinticWaypoints",
    "RbfNetworkParams",
    "ReferenceConfig",
    "SCENARIO_DIRECTORY",
    "Scenario",
    "ServoConfig",
    "Sinusoid",
    "SlidingModeMpcParams",
    "controller_params_for",
    "default_simulator_config",
    "derived_simulator_config",
    "held_signal_periods",
    "simulator_config_choice",
    "load_controller_params",
    "load_scenario",
    "load_scenario_file",
    "load_scenario_source",
    "load_typed_file",
    "paper_scenario_names",
    "scenario_controller_params",
    "scenario_names",
    "selected_controller",
]
