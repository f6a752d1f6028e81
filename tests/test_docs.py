"""The documentation site's API page lists every public name and every
public Drake system (the site's build, ``sphinx-build -W`` in .ci/run,
renders each docstring with its Inputs / Outputs / State)."""

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

from pydrake.systems.framework import Diagram, LeafSystem

import drake_smpc

DOCS = Path(__file__).resolve().parent.parent / "docs"
API = (DOCS / "api.md").read_text()
DOCUMENTED = set(re.findall(r"\.\. auto\w+:: (drake_smpc[\w.]+)", API)) | {
    f"{module}.{member.strip()}"
    for module, members in re.findall(
        r"\.\. automodule:: (drake_smpc[\w.]+)\n\s+:members: ([^:]+)", API
    )
    for member in members.replace("\n", " ").split(",")
}


def _public_systems() -> set[str]:
    found = set()
    for info in pkgutil.walk_packages(drake_smpc.__path__, "drake_smpc."):
        if info.name.startswith("drake_smpc.cli") or info.name.endswith(
            "__main__"
        ):
            continue
        module = importlib.import_module(info.name)
        for name, value in vars(module).items():
            if (
                inspect.isclass(value)
                and issubclass(value, (LeafSystem, Diagram))
                and value.__module__ == info.name
                and not name.startswith("_")
            ):
                found.add(f"{info.name}.{name}")
    return found


def test_the_api_page_lists_every_public_name():
    for name in drake_smpc.__all__:  # documented where it is defined
        module = getattr(drake_smpc, name).__module__
        assert f"{module}.{name}" in DOCUMENTED, name


def test_the_api_page_lists_every_public_system_with_its_ports():
    systems = _public_systems()
    assert len(systems) >= 12
    for path in sorted(systems):
        assert path in DOCUMENTED, path
        module, name = path.rsplit(".", 1)
        doc = inspect.getdoc(getattr(importlib.import_module(module), name))
        if "WithoutContinuousState" not in name:  # a base, no ports
            assert "Inputs" in doc or "Outputs" in doc or "ports" in doc, path


def test_every_page_is_in_the_table_of_contents():
    index = (DOCS / "index.md").read_text()
    for page in sorted((DOCS / "guide").glob("*.md")):
        assert f"guide/{page.stem}" in index, page.name
    for page in ("method", "results/index", "performance", "design", "api"):
        assert page in index
