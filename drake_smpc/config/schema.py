"""The field-by-field check of a YAML file against its dataclass schema,
made before ``yaml_load_typed`` types it, so every mistake names its field.
"""

import dataclasses
import math
import re
import types as types_module
import typing
from pathlib import Path

import yaml

from drake_smpc.errors import ConfigError


class _Tagged(dict):
    """A YAML mapping with a type tag (``!QuinticWaypoints {...}``)."""

    tag = ""


class TaggedLoader(yaml.SafeLoader):
    """PyYAML's safe loader that keeps ``!Tag`` mappings as ``_Tagged``."""


def _construct_tagged(loader: yaml.SafeLoader, suffix: str, node):
    if not isinstance(node, yaml.MappingNode):
        return loader.construct_object(
            yaml.ScalarNode("tag:yaml.org,2002:str", "")
        )
    value = _Tagged(loader.construct_mapping(node, deep=True))
    value.tag = suffix
    return value


TaggedLoader.add_multi_constructor("!", _construct_tagged)


# YAML 1.2 floats (1e6, 1.0e-4: PyYAML's YAML 1.1 reads them as strings;
# Drake's loader, which types the file, reads them as numbers).
TaggedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+][0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _union_member(field_type, value, where: str, path: Path):
    """The class a (possibly tagged) mapping selects from a union type."""
    members = [m for m in typing.get_args(field_type) if m is not type(None)]
    if not isinstance(value, _Tagged):
        return members[0]
    for member in members:
        if member.__name__ == value.tag:
            return member
    names = ", ".join(f"!{member.__name__}" for member in members)
    raise ConfigError(
        f"{path}: '{where}' has the unknown type tag !{value.tag}; allowed: "
        f"{names}"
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
    for key, value in data.items():
        field_where = f"{prefix}{key}"
        if key not in types:
            raise ConfigError(
                f"{path}: unknown field '{field_where}'; allowed: "
                f"{', '.join(types)}"
            )
        _check_value(types[key], value, field_where, path)


def _check_value(field_type, value, where: str, path: Path) -> None:
    if isinstance(field_type, types_module.UnionType):
        if value is None and type(None) in typing.get_args(field_type):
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
        number = isinstance(value, int | float) and not isinstance(value, bool)
        _require_kind(number, "a number", value, where, path)
        _require_kind(math.isfinite(value), "finite", value, where, path)
    elif field_type is int:
        whole = isinstance(value, int) and not isinstance(value, bool)
        _require_kind(whole, "a whole number", value, where, path)
    elif field_type is bool:
        is_bool = isinstance(value, bool)
        _require_kind(is_bool, "true or false", value, where, path)
    elif field_type is str:
        _require_kind(isinstance(value, str), "a string", value, where, path)
    else:  # a Drake config struct (SimulatorConfig): its loader checks it
        _require_kind(isinstance(value, dict), "a mapping", value, where, path)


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
