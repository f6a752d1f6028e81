"""The package's layout: imports run one way, down the architecture.

    errors, io, lazy_names → config → arm → systems → closed_loop → robot
    → reporting → studies → cli

(README, "Code map"). A module may import from its own folder and from the
folders before it, never from one after it; ``io`` imports nothing from
the package. There is no import cycle, counting imports inside functions
too (only ``if TYPE_CHECKING:`` blocks are left out). Also: the names the
package exports, and every import the README's Python shows, import.
"""

from __future__ import annotations

import ast
import importlib
import re
import sys
import warnings
from pathlib import Path

import pytest

import drake_smpc

PACKAGE = Path(drake_smpc.__file__).resolve().parent
README = PACKAGE.parent / "README.md"
LAYERS = {
    "errors": 0,
    "io": 0,
    "lazy_names": 0,
    "config": 1,
    "arm": 2,
    "systems": 3,
    "closed_loop": 4,
    "robot": 5,
    "reporting": 6,
    "studies": 7,
    "cli": 8,
}
# Module and function sizes: past the soft limits a module is reported (a
# warning in pytest's summary: is there a better split?), past the hard
# ones it fails. A split that gives a worse shape (a base class reading
# its subclass's attributes, one LeafSystem's accessors in another file)
# is not made to stay under the soft limit.
SOFT_MODULE_LINES, HARD_MODULE_LINES = 400, 600
SOFT_FUNCTION_LINES, HARD_FUNCTION_LINES = 80, 120
COMPILED_KERNELS = {"systems/auxiliary/law.py"}  # numba's evaluate_law


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {
    module_name(path): path
    for path in sorted(PACKAGE.rglob("*.py"))
    if "__pycache__" not in path.parts
}


def _imported(tree: ast.AST, module: str, is_package: bool):
    """Every drake_smpc module ``module`` imports (outside TYPE_CHECKING)."""
    skipped = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(
            node.test
        ):
            skipped.update(id(child) for child in ast.walk(node))
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "drake_smpc":
                    yield alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module if is_package else module.rpartition(".")[0]
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                source = f"{base}.{node.module}" if node.module else base
            else:
                source = node.module or ""
            if source.split(".")[0] != "drake_smpc":
                continue
            for alias in node.names:
                # ``from drake_smpc.x import y``: y may be a module itself.
                candidate = f"{source}.{alias.name}"
                yield candidate if candidate in MODULES else source


IMPORTS = {
    module: sorted(
        set(
            _imported(
                ast.parse(path.read_text()),
                module,
                path.name == "__init__.py",
            )
        )
    )
    for module, path in MODULES.items()
}


def _folder(module: str) -> str | None:
    """The architecture folder of a module (None: the package's own
    ``__init__``/``__main__``, which may import anything)."""
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in ("__main__",):
        return None
    return parts[1]


def test_every_module_is_in_a_layer():
    unknown = {
        module
        for module in MODULES
        if _folder(module) is not None and _folder(module) not in LAYERS
    }
    assert not unknown, f"modules outside the layout: {sorted(unknown)}"


def test_no_upward_import():
    upward = []
    for module, imported in IMPORTS.items():
        folder = _folder(module)
        if folder is None:
            continue
        for target in imported:
            target_folder = _folder(target)
            if target_folder is None:
                upward.append(f"{module} → {target} (the package root)")
            elif folder == "io" or target_folder == folder:
                if folder == "io" and target_folder != "io":
                    upward.append(f"{module} → {target} (io imports nothing)")
            elif LAYERS[target_folder] >= LAYERS[folder]:
                upward.append(f"{module} → {target}")
    assert not upward, "imports against the layout:\n" + "\n".join(upward)


# What starts a simulation (reporting writes results made already).
RUNNERS = {
    "simulate",
    "build_closed_loop",
    "make_simulator",
    "Simulator",
    "run_sweep",
    "run_one",
}


def test_reporting_runs_nothing():
    """Reporting writes results; it imports no name that runs a closed
    loop (studies/ and cli/ run them and call the writers)."""
    found = []
    for module, path in MODULES.items():
        if _folder(module) != "reporting":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                names = {alias.name for alias in node.names}
                found += [f"{module}: {name}" for name in names & RUNNERS]
    assert not found, "reporting runs simulations:\n" + "\n".join(found)


def test_closed_loop_knows_no_figure_colours():
    """Colours are reporting's (``reporting/styles.py``)."""
    colour = re.compile(r"#[0-9a-fA-F]{6}\b")
    found = [
        module
        for module, path in MODULES.items()
        if _folder(module) == "closed_loop" and colour.search(path.read_text())
    ]
    assert not found, f"colours in {found}"


def _cycles() -> list[list[str]]:
    """Every import cycle (Tarjan's strongly connected components)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for target in IMPORTS.get(module, []):
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in on_stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == module:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for module in IMPORTS:
        if module not in index:
            visit(module)
    return found


def test_no_import_cycle():
    assert _cycles() == []


def test_the_cycle_check_finds_a_cycle():
    IMPORTS["drake_smpc.io.files"].append("drake_smpc.cli")
    try:
        assert any("drake_smpc.io.files" in c for c in _cycles())
    finally:
        IMPORTS["drake_smpc.io.files"].remove("drake_smpc.cli")


def _long_functions(tree: ast.AST, longer_than: int):
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            if length > longer_than:
                yield node.name, length


def _sizes() -> list[tuple[str, int, int, int]]:
    """(what, lines, soft limit, hard limit) of every module and function
    (a LeafSystem's declaring ``__init__`` and a compiled kernel aside)."""
    sizes = []
    for path in MODULES.values():
        relative = path.relative_to(PACKAGE).as_posix()
        if relative in COMPILED_KERNELS:
            continue
        text = path.read_text()
        sizes.append(
            (relative, text.count("\n"), SOFT_MODULE_LINES, HARD_MODULE_LINES)
        )
        for name, length in _long_functions(ast.parse(text), 1):
            if name != "__init__":
                sizes.append(
                    (
                        f"{relative}: {name}()",
                        length,
                        SOFT_FUNCTION_LINES,
                        HARD_FUNCTION_LINES,
                    )
                )
    return sizes


def test_modules_and_functions_are_small():
    """No module over 600 lines, no function over 120; those over ~400 and
    ~80 are reported (pytest's warnings summary)."""
    sizes = _sizes()
    too_long = [f"{what}: {n} lines" for what, n, _, hard in sizes if n > hard]
    assert not too_long, "\n".join(too_long)
    for what, lines, soft, _ in sizes:
        if lines > soft:
            warnings.warn(f"{what}: {lines} lines (over {soft})", stacklevel=1)


@pytest.mark.parametrize("name", drake_smpc.__all__)
def test_public_name_imports(name):
    assert getattr(drake_smpc, name) is not None


def _readme_imports() -> list[str]:
    """Every ``import``/``from ... import`` line of the README's and the
    user guide's Python blocks that names drake_smpc."""
    pages = [README, *sorted((README.parent / "docs" / "guide").glob("*.md"))]
    text = "".join(page.read_text() for page in pages)
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    lines = []
    for block in blocks:
        tree = ast.parse(block)
        for node in tree.body:
            if isinstance(node, ast.ImportFrom | ast.Import):
                text = ast.unparse(node)
                if "drake_smpc" in text:
                    lines.append(text)
    return lines


def test_readme_shows_imports():
    assert len(_readme_imports()) >= 4


@pytest.mark.parametrize("statement", _readme_imports())
def test_readme_import_works(statement):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        exec(statement, {})


@pytest.mark.parametrize(
    "old", ["drake_smpc.diagram", "drake_smpc.mpc", "drake_smpc.sweep"]
)
def test_the_flat_layouts_modules_are_gone(old):
    """No import hook forwards the earlier flat layout (CHANGELOG.md)."""
    sys.modules.pop(old, None)
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module(old)
    assert not [
        finder for finder in sys.meta_path
        if type(finder).__module__.startswith("drake_smpc")
    ]  # fmt: skip
