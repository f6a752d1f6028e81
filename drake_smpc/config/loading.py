"""Loading: shipped scenarios by name, scenario and parameter files by
path (schema check, then ``yaml_load_typed``), the parameters a run uses,
and the validation entry points.
"""

import copy
import functools
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from drake_smpc.config.params import CMPC_VARIANTS, ControllerParams
from drake_smpc.config.scenario import (
    ARM_MODELS,
    PlantOptions,
    Scenario,
)
from drake_smpc.config.schema import (
    check_schema,
    choice_member,
    read_yaml,
    untagged,
)
from drake_smpc.config.simulator import default_simulator_config
from drake_smpc.errors import ConfigError

PACKAGE_DIRECTORY = Path(__file__).resolve().parents[1]
SCENARIO_DIRECTORY = PACKAGE_DIRECTORY / "scenarios"
PARAMS_DIRECTORY = PACKAGE_DIRECTORY / "params"


def scenario_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return sorted(path.stem for path in SCENARIO_DIRECTORY.glob("*.yaml"))


def paper_scenario_names() -> list[str]:
    """The named scenarios of the paper's 3-joint arm (``compare all``)."""
    return [
        name
        for name in scenario_names()
        if load_scenario(name).plant.model == ARM_MODELS[0]
    ]


def load_scenario(name: str) -> Scenario:
    """Loads a named scenario shipped in ``drake_smpc/scenarios``."""
    names = scenario_names()
    if name not in names:
        raise ConfigError(
            f"unknown scenario '{name}'; choose one of: {', '.join(names)}"
        )
    return load_scenario_file(SCENARIO_DIRECTORY / f"{name}.yaml")


def load_scenario_file(path: str | Path) -> "Scenario":
    """Loads a scenario YAML file; unknown keys are an error. Without a
    ``name:`` the scenario is named after the file's stem. The fields its
    ``controller:`` choice leaves out come from the parameter table the
    scenario names."""
    path = Path(path)
    scenario, data = _load_with_data(
        Scenario, path, defaults_for=_scenario_defaults
    )
    if not isinstance(data, dict):
        return scenario
    if "name" not in data:
        scenario.name = path.stem
    _resolve_model_paths(scenario.plant, data.get("plant"), path)
    return scenario


def _resolve_model_paths(options: PlantOptions, data, path: Path) -> None:
    """A relative model, model file or package path means: next to the
    scenario file. ConfigError for a file that gives both ``model`` and
    ``arm``."""
    folder = path.parent
    model = Path(options.model)
    if options.model.endswith(".urdf") and not model.is_absolute():
        options.model = str((folder / model).resolve())
    if options.arm is None:
        return
    if isinstance(data, dict) and "model" in data:
        raise ConfigError(
            f"{path}: plant gives both 'model' and 'arm'; an arm description "
            "names its own model_file"
        )
    arm = options.arm
    if arm.model_file and not arm.model_file.startswith("package://"):
        arm.model_file = str((folder / arm.model_file).resolve())
    arm.package_xml = [str((folder / p).resolve()) for p in arm.package_xml]
    arm.package_paths = {
        name: str((folder / p).resolve())
        for name, p in arm.package_paths.items()
    }


def _scenario_defaults(data: dict) -> "Scenario":
    """Scenario defaults whose controller choice (the one the file's tag
    selects) holds the named parameter table's values, so that
    ``yaml_load_typed`` merges the file's choice into them."""
    defaults = Scenario()
    if "simulator_config" in data:
        # A partial block keeps our default's other fields (max step 10 ms),
        # not SimulatorConfig()'s; an absent one stays None (derived).
        defaults.simulator_config = default_simulator_config()
    block = data.get("controller")
    if not isinstance(block, dict):
        return defaults
    choice_type = choice_member(block)
    table = Scenario(controller_params=data.get("controller_params", ""))
    defaults.controller = choice_type.from_table(
        scenario_controller_params(table), untagged(block)
    )
    return defaults


def selected_controller(scenario: "Scenario") -> str:
    """The controller a scenario runs by default (its ``controller:``
    choice, else SM-ATMPC)."""
    if scenario.controller is None:
        return "sm-atmpc"
    return scenario.controller.controller_name


def load_scenario_source(source: str) -> "Scenario":
    """A shipped scenario by name, or a scenario file by path (anything
    ending in .yaml/.yml or naming an existing file)."""
    if source.endswith((".yaml", ".yml")) or Path(source).is_file():
        return load_scenario_file(source)
    return load_scenario(source)


def load_controller_params(
    path: str | Path | None = None, defaults: ControllerParams | None = None
) -> ControllerParams:
    """Loads controller parameters (default: the paper's table).

    A file states only what differs from ``defaults`` (default: the
    dataclass defaults, which are the paper's 3-joint table). ``cmpc`` may
    only hold the paper's variants (a misspelt one would silently become
    another controller); a new controller is registered with
    ``controllers.register_controller`` instead."""
    path = Path(path or PARAMS_DIRECTORY / "controllers.yaml")
    params = _load(ControllerParams, path, defaults)
    for variant in params.cmpc:
        if variant not in CMPC_VARIANTS:
            raise ConfigError(
                f"{path}: unknown CMPC variant 'cmpc.{variant}'; allowed: "
                f"{', '.join(CMPC_VARIANTS)}"
            )
    return params


def scenario_controller_params(scenario: "Scenario") -> "ControllerParams":
    """The parameters a scenario asks for (its ``controller_params``)."""
    if not scenario.controller_params:
        return load_controller_params()
    return load_controller_params(PARAMS_DIRECTORY / scenario.controller_params)


def controller_params_for(
    scenario: "Scenario", params_file: str | Path | None = None
) -> "ControllerParams":
    """The parameters a run of ``scenario`` uses: the table it names, its
    ``controller:`` choice's sections over it, then ``params_file`` (the
    command line's ``--params``) over those, each stating only what
    differs."""
    table = scenario_controller_params(scenario)
    if scenario.controller is not None:
        table = scenario.controller.apply_to(table)
    if not params_file:
        return table
    return load_controller_params(params_file, defaults=table)


def _load(schema: type, path: Path, defaults=None):
    return _load_with_data(schema, path, defaults)[0]


def load_typed_file(schema: type, path: str | Path):
    """A YAML file typed as the dataclass ``schema`` (fields it does not
    state keep their defaults); ConfigError naming the file and the field
    for any mistake."""
    return _load(schema, Path(path))


def _load_with_data(schema: type, path: Path, defaults=None, defaults_for=None):
    """(the typed object, the plain YAML data) of one file, read once:
    Drake's loader gives the plain data, the schema check names any
    mistake's field, then ``yaml_load_typed`` types the text.

    Fields the file does not state keep ``defaults`` (a ``schema`` object;
    default: ``schema()``, or ``defaults_for(data)``), the way
    ``yaml_load_typed(defaults=...)`` merges them."""
    if not path.is_file():
        raise ConfigError(f"configuration file not found: {path}")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{path}: cannot read it: {error}") from None
    if defaults is None and defaults_for is None:
        # Copies: callers may change what they are given.
        return copy.deepcopy(_typed_with_schema_defaults(schema, path, text))
    return _typed(schema, path, text, defaults, defaults_for)


@functools.lru_cache(maxsize=32)
def _typed_with_schema_defaults(schema: type, path: Path, text: str):
    """``_typed`` with ``schema()`` as defaults, kept per (schema, path,
    text): Drake's loaders parse in Python, twice (the plain data, then the
    typed object), ~60 ms for the parameter table, which every run reads
    again. A ConfigError is not kept, so it is raised again each time."""
    return _typed(schema, path, text, None, None)


def _typed(schema: type, path: Path, text: str, defaults, defaults_for):
    data = read_yaml(text, path)  # an empty file: every field its default
    check_schema(schema, data, "", path)
    if defaults is None:
        defaults = defaults_for(data) if defaults_for else schema()
    if not data:
        return copy.deepcopy(defaults), data
    try:
        typed = yaml_load_typed(schema=schema, data=text, defaults=defaults)
    except (RuntimeError, ValueError, TypeError, AssertionError) as error:
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise ConfigError(f"{path}: {first}") from None
    return typed, data


def validate_plant_options(options: PlantOptions) -> None:
    """Checks the plant options (before the plant is built)."""
    options.validate()


def validate_scenario(scenario: Scenario, num_joints: int) -> None:
    """Checks sizes and signs of a scenario for an arm of ``num_joints``."""
    scenario.validate(num_joints)


def validate_controller(
    params: ControllerParams, num_joints: int, controller: str = "sm-atmpc"
) -> None:
    """Checks the parameters ``controller`` uses (``sm-atmpc``, ``pd``,
    ``annc``, ``computed-torque`` or a ``cmpc`` variant): each section
    validates itself."""
    if controller == "pd":
        params.pd.validate(num_joints)
    elif controller == "annc":
        params.annc.validate(num_joints)
    elif controller == "computed-torque":
        params.computed_torque.validate()
    else:
        params.validate_tube_mpc(num_joints)
        if controller in params.cmpc:
            params.cmpc[controller].validate(controller, params.mpc.period_s)
