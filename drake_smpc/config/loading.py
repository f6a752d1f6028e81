"""Loading: shipped scenarios by name, scenario and parameter files by
path, and the parameters a run uses.

Each file is typed once by Drake's ``yaml_load_typed``, over defaults (the
chaining manipulation's ``LoadScenario`` uses). Only when Drake's loader
refuses a file is it read again, field by field (``schema.py``), to name
the field at fault. A scenario file is typed a second time only where its
defaults depend on the file itself: a ``controller:`` block in a file that
names its own parameter table (the block is merged over that table), and
a ``simulator_config:`` block (merged over ``default_simulator_config``,
not over Drake's ``SimulatorConfig()``).
"""

import copy
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from drake_smpc.config.params import CMPC_VARIANTS, ControllerParams
from drake_smpc.config.scenario import (
    ARM_MODELS,
    ControllerSelection,
    PlantOptions,
    Scenario,
)
from drake_smpc.config.schema import check_finite, check_schema, read_yaml
from drake_smpc.config.simulator import default_simulator_config
from drake_smpc.errors import ConfigError, did_you_mean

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
            f"unknown scenario '{name}';{did_you_mean(name, names)} "
            f"choose one of: {', '.join(names)}"
        )
    return load_scenario_file(SCENARIO_DIRECTORY / f"{name}.yaml")


def load_scenario_file(path: str | Path) -> Scenario:
    """Loads a scenario YAML file; unknown keys are an error. Without a
    ``name:`` the scenario is named after the file's stem. Its
    ``controller`` is always set: the file's ``controller:`` block merged
    over the parameter table the scenario names, else SM-ATMPC on that
    table."""
    path = Path(path)
    text = _read(path)
    defaults = Scenario(name=path.stem)
    scenario = _typed(Scenario, path, text, defaults)
    table = scenario_controller_params(scenario)
    again = scenario.controller is not None and bool(scenario.controller_params)
    if scenario.controller is None or again:
        defaults.controller = ControllerSelection(params=table)
    if scenario.simulator_config is not None:
        # A partial block keeps our default's other fields (accuracy 1e-4),
        # not SimulatorConfig()'s; an absent one stays None (derived).
        defaults.simulator_config = default_simulator_config()
        again = True
    if again:
        scenario = _typed(Scenario, path, text, defaults)
    if scenario.controller is None:  # no controller: block
        scenario.controller = defaults.controller
    check_cmpc_variants(scenario.controller.params, f"{path}: controller")
    _resolve_model_paths(scenario.plant, path)
    return scenario


def _resolve_model_paths(options: PlantOptions, path: Path) -> None:
    """A relative model, model file or package path means: next to the
    scenario file. ConfigError for a file that gives both ``model`` and
    ``arm``."""
    folder = path.parent
    model = Path(options.model)
    if options.model.endswith(".urdf") and not model.is_absolute():
        options.model = str((folder / model).resolve())
    if options.arm is None:
        return
    if options.model != PlantOptions().model:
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


def selected_controller(scenario: Scenario) -> str:
    """The controller a scenario runs by default (its ``controller:``
    block's name, else SM-ATMPC)."""
    if scenario.controller is None:
        return "sm-atmpc"
    return scenario.controller.name


def load_scenario_source(source: str) -> Scenario:
    """A shipped scenario by name, or a scenario file by path (anything
    ending in .yaml/.yml or naming an existing file)."""
    if source.endswith((".yaml", ".yml")) or Path(source).is_file():
        return load_scenario_file(source)
    return load_scenario(source)


def load_controller_params(
    path: str | Path | None = None, defaults: ControllerParams | None = None
) -> ControllerParams:
    """Loads controller parameters (default: the paper's table,
    ``controllers.yaml``).

    A file states only what differs from ``defaults`` (default: the
    dataclass defaults, which are the paper's 3-joint table). ``cmpc`` may
    only hold the paper's variants (a misspelt one would silently become
    another controller); a new controller is registered with
    ``controllers.register_controller`` instead."""
    path = Path(path or PARAMS_DIRECTORY / "controllers.yaml")
    params = _typed(
        ControllerParams, path, _read(path), defaults or ControllerParams()
    )
    check_cmpc_variants(params, str(path))
    return params


def check_cmpc_variants(params: ControllerParams, where: str) -> None:
    """ConfigError for a ``cmpc`` entry that is not one of the paper's
    variants (a misspelt one would silently be ignored)."""
    for variant in params.cmpc:
        if variant not in CMPC_VARIANTS:
            raise ConfigError(
                f"{where}: unknown CMPC variant 'cmpc.{variant}'; allowed: "
                f"{', '.join(CMPC_VARIANTS)}"
            )


def scenario_controller_params(scenario: Scenario) -> ControllerParams:
    """The table a scenario names (its ``controller_params``): a file in
    ``drake_smpc/params``, or the paper's table (``ControllerParams()``,
    which ``controllers.yaml`` states with its sources)."""
    if not scenario.controller_params:
        return ControllerParams()
    return load_controller_params(PARAMS_DIRECTORY / scenario.controller_params)


def controller_params_for(
    scenario: Scenario, params_file: str | Path | None = None
) -> ControllerParams:
    """The parameters a run of ``scenario`` uses (a copy): its
    ``controller`` block's table (else the table it names), then
    ``params_file`` (the command line's ``--params``) over it, stating
    only what differs."""
    if scenario.controller is not None:
        table = copy.deepcopy(scenario.controller.params)
    else:
        table = scenario_controller_params(scenario)
    if not params_file:
        return table
    return load_controller_params(params_file, defaults=table)


def load_typed_file(schema: type, path: str | Path):
    """A YAML file typed as the dataclass ``schema`` (fields it does not
    state keep their defaults); ConfigError naming the file and the field
    for any mistake."""
    path = Path(path)
    return _typed(schema, path, _read(path), schema())


def _read(path: Path) -> str:
    if not path.is_file():
        raise ConfigError(f"configuration file not found: {path}")
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{path}: cannot read it: {error}") from None


def _typed(schema: type, path: Path, text: str, defaults):
    """``text`` typed as ``schema`` over ``defaults`` (an empty file: the
    defaults). When Drake's loader refuses it, the field-by-field check
    names the field at fault; a non-finite number is refused too."""
    try:
        typed = yaml_load_typed(schema=schema, data=text, defaults=defaults)
        check_finite(typed, schema, path)
    except Exception as error:  # Drake's loader raises many kinds
        data = read_yaml(text, path)  # a YAML error is worded here
        if data == {}:  # an empty file (or only comments): the defaults
            return copy.deepcopy(defaults)
        check_schema(schema, data, "", path)  # the file's words, if it can
        if isinstance(error, ConfigError):
            raise
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise ConfigError(f"{path}: {first}") from None
    return typed
