"""The field-by-field check of a YAML file against its dataclass schema,
made when ``yaml_load_typed`` refuses the file, so the error names the
field at fault; and the check of a typed object's numbers, which Drake's
loader does not make (finite, a joint range's shape).
"""

import dataclasses
import math
import re
import types as types_module
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_load_data
from yaml import YAMLError

from drake_smpc.config.joint_ranges import PositionEntry
from drake_smpc.errors import ConfigError, did_you_mean

TAG_KEY = "_tag"  # how Drake's yaml_load_data reports a !Tag


def read_yaml(text: str, path: Path):
    """The plain data of a YAML text, read by Drake's own loader
    (``yaml_load_data``: a ``!Tag`` becomes a ``_tag`` entry of its
    mapping), so the check below sees what ``yaml_load_typed`` will.
    Top-level keys that start with ``_`` are dropped, as Drake's loaders
    do (they hold YAML anchors)."""
    try:
        data = yaml_load_data(text)
    except YAMLError as error:
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        mark = getattr(error, "problem_mark", None)
        where = "" if mark is None else f" (line {mark.line + 1})"
        raise ConfigError(f"{path}: not valid YAML{where}: {first}") from None
    return {} if data is None else data


def untagged(block: dict) -> dict:
    """A mapping without its type tag."""
    return {key: value for key, value in block.items() if key != TAG_KEY}


# A float as YAML 1.2 writes one (1e6, 1.0e-4, .5, .inf): PyYAML's YAML 1.1
# rules, which Drake's loader uses, leave some of them strings, which
# Drake's typed loader then converts; other strings are not numbers.
_FLOAT = re.compile(
    r"""[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN)""",
    re.X,
)


def _as_float(value) -> float:
    """A number of the plain data as a float (YAML's ``.inf``, ``.nan``
    too)."""
    if isinstance(value, str):
        value = value.replace(".inf", "inf").replace(".Inf", "inf")
        value = value.replace(".INF", "inf").replace(".nan", "nan")
        value = value.replace(".NaN", "nan").replace(".NAN", "nan")
    return float(value)


def _number(value) -> bool:
    """A number as Drake's typed loader reads one: an int or a float, or a
    string in YAML 1.2's float syntax."""
    if isinstance(value, bool):
        return False
    if isinstance(value, int | float):
        return True
    return isinstance(value, str) and _FLOAT.fullmatch(value) is not None


def _union_member(field_type, value, where: str, path: Path):
    """The class a (possibly tagged) mapping selects from a union type."""
    members = [m for m in typing.get_args(field_type) if m is not type(None)]
    if not isinstance(value, dict) or TAG_KEY not in value:
        return members[0]
    tag = value[TAG_KEY]
    if not (isinstance(tag, str) and tag.startswith("!")):
        raise ConfigError(
            f"{path}: '{where}' has a field '{TAG_KEY}': a type is given "
            "with a YAML tag (!Name {...}), not a field"
        )
    tag = tag.removeprefix("!")
    for member in members:
        if member.__name__ == tag:
            return member
    names = ", ".join(f"!{member.__name__}" for member in members)
    raise ConfigError(
        f"{path}: '{where}' has the unknown type tag !{tag}; allowed: {names}"
    )


def check_schema(schema: type, data, prefix: str, path: Path) -> None:
    """Checks the plain YAML ``data`` against the dataclass ``schema``
    before the typed loader sees it, so every mistake names its field: an
    unknown key (with the allowed ones), a mapping where a number belongs,
    a number where a list belongs, a word where a number belongs."""
    where = prefix.rstrip(".") or "the file"
    if not isinstance(data, dict):
        raise ConfigError(
            f"{path}: {where} must be a mapping of fields "
            f"({', '.join(f.name for f in dataclasses.fields(schema))}), "
            f"got {_describe(data)}"
        )
    types = {f.name: f.type for f in dataclasses.fields(schema)}
    for key, value in untagged(data).items():
        field_where = f"{prefix}{key}"
        if key not in types:
            raise ConfigError(
                f"{path}: unknown field '{field_where}';"
                f"{did_you_mean(str(key), types)} allowed: "
                f"{', '.join(types)}"
            )
        _check_value(types[key], value, field_where, path)


def _check_value(field_type, value, where: str, path: Path) -> None:
    if isinstance(field_type, types_module.UnionType):
        if value is None and type(None) in typing.get_args(field_type):
            return
        if field_type == PositionEntry:
            _check_position_entry(value, where, path)
            return
        field_type = _union_member(field_type, value, where, path)
    origin = typing.get_origin(field_type)
    if dataclasses.is_dataclass(field_type):
        check_schema(field_type, value, f"{where}.", path)
    elif origin is dict:
        _require_kind(isinstance(value, dict), "a mapping", value, where, path)
        _, item_type = typing.get_args(field_type)
        for name, item in value.items():
            _check_value(item_type, item, f"{where}.{name}", path)
    elif origin is list:
        _require_kind(isinstance(value, list), "a list", value, where, path)
        (item_type,) = typing.get_args(field_type)
        for index, item in enumerate(value):
            _check_value(item_type, item, f"{where}[{index}]", path)
    elif field_type is float:
        _require_kind(_number(value), "a number", value, where, path)
        finite = math.isfinite(_as_float(value))
        _require_kind(finite, "finite", value, where, path)
    elif field_type in SCALAR_KINDS:
        _check_scalar(field_type, value, where, path)
    else:  # a Drake config struct (SimulatorConfig): its loader checks it
        _require_kind(isinstance(value, dict), "a mapping", value, where, path)


# The kind each scalar field must be, as an error words it.
SCALAR_KINDS = {int: "a whole number", bool: "true or false", str: "a string"}


def _check_scalar(field_type: type, value, where: str, path: Path) -> None:
    """An int (not a bool), a bool or a str field's value."""
    ok = isinstance(value, field_type)
    if field_type is int:
        ok = ok and not isinstance(value, bool)
    _require_kind(ok, SCALAR_KINDS[field_type], value, where, path)


def _check_position_entry(value, where: str, path: Path) -> None:
    """A joint's position range: a limit or a pair [lower, upper], where
    ``.inf`` marks a side without bound (config/joint_ranges.py)."""
    items = value if isinstance(value, list) else [value]
    kind = "a limit or a pair [lower, upper] of numbers"
    _require_kind(
        len(items) in (1, 2) and len(items) == (2 if isinstance(value, list)
        else 1) and all(_number(item) for item in items),
        kind, value, where, path,
    )  # fmt: skip
    _require_kind(
        not any(math.isnan(_as_float(item)) for item in items),
        "a number, not .nan", value, where, path,
    )  # fmt: skip


def _require_kind(ok: bool, kind: str, value, where: str, path: Path) -> None:
    if not ok:
        raise ConfigError(
            f"{path}: '{where}' must be {kind}, got {_describe(value)}"
        )


def _describe(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list {value!r}"
    return repr(value)


def check_finite(typed, schema: type, path: Path, prefix: str = "") -> None:
    """ConfigError naming the first field of the typed ``schema`` object
    that is empty but not optional, whose number is not finite (a joint
    range's side may be ±inf, never .nan) or whose joint range is not a
    limit or a pair."""
    for item in dataclasses.fields(schema):
        _check_typed(
            item.type, getattr(typed, item.name), f"{prefix}{item.name}", path
        )


def _check_typed(field_type, value, where: str, path: Path) -> None:
    if value is None:  # an empty section: only an optional field may be
        optional = type(None) in typing.get_args(field_type)
        if not optional:
            _check_value(field_type, value, where, path)  # words it
        return
    if field_type == PositionEntry:
        _check_position_entry(value, where, path)
        return
    if isinstance(field_type, types_module.UnionType):
        members = [
            m for m in typing.get_args(field_type) if isinstance(value, m)
        ]
        field_type = members[0] if members else type(value)
    origin = typing.get_origin(field_type)
    if dataclasses.is_dataclass(field_type):
        check_finite(value, field_type, path, f"{where}.")
    elif origin is dict:
        _, item_type = typing.get_args(field_type)
        for name, item in value.items():
            _check_typed(item_type, item, f"{where}.{name}", path)
    elif origin is list:
        (item_type,) = typing.get_args(field_type)
        for index, item in enumerate(value):
            _check_typed(item_type, item, f"{where}[{index}]", path)
    elif field_type is float:
        _require_kind(math.isfinite(value), "finite", value, where, path)
    elif field_type in SCALAR_KINDS:
        _check_scalar(field_type, value, where, path)
