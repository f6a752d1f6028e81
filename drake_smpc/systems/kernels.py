"""The compiled loop kernels, built ahead of time.

The auxiliary law (``auxiliary/law.py``), the ANNC law
(``baselines/annc_law.py``) and the MPC's rate rows (``mpc/rows.py``) are
loop kernels written for numba, each marked ``@kernel(signature)`` with its
numba signature. numba compiles all of them ahead of time (``numba.pycc``)
into one extension module, once for each version of their sources, kept in
``__pycache__`` beside this file (or, where that cannot be written, in
``$XDG_CACHE_HOME/drake_smpc``). Every later process imports that module:
no numba, no LLVM and no SciPy at its start. numba's import and its first
load of cached kernels cost ~0.7 s of every command's start
(docs/performance.md).

The first process after a change of the sources builds the module
(~15 s, in a child process ``python -m drake_smpc.systems.build_kernels``;
one process builds, the others wait for it). Where it cannot be built (no C
compiler, a numba without ``pycc``), or with ``DRAKE_SMPC_KERNELS=jit``,
the kernels are numba's ``njit(cache=True)`` of the same functions,
compiled at their first call and cached by numba; ``NUMBA_DISABLE_JIT=1``
then runs them as Python, for a debugger. Both forms compute the same
numbers bit for bit (tests/test_kernels.py). ``kernel_form()`` says which
one this process uses.
"""

from __future__ import annotations

import fcntl
import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import subprocess
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import TypeVar

import numpy as np

from drake_smpc.errors import DrakeSmpcWarning

Function = TypeVar("Function", bound=Callable)

# The files that hold kernels (relative to this folder): their text is the
# compiled module's key, and the builder imports them.
KERNEL_SOURCES = ("auxiliary/law.py", "mpc/rows.py", "baselines/annc_law.py")
KERNEL_MODULES = tuple(
    "drake_smpc.systems." + source.removesuffix(".py").replace("/", ".")
    for source in KERNEL_SOURCES
)
FORM_VARIABLE = "DRAKE_SMPC_KERNELS"  # "aot" (the default) or "jit"
FORMS = ("aot", "jit")
MODULE_PREFIX = "drake_smpc_kernels_"
BUILD_TIMEOUT_S = 600.0

# Every kernel of the imported sources: export name → (Python function,
# numba signature). Filled as the sources import; the builder reads it.
DECLARED: dict[str, tuple[Callable, str]] = {}


def kernel(signature: str) -> Callable[[Function], Function]:
    """Marks a numba kernel: ``signature`` is its numba signature (the
    ahead-of-time module exports it with exactly these argument types:
    C-contiguous float64 arrays ``f8[::1]``, ``i8`` integers, ``b1``
    booleans). Returns the ahead-of-time compiled function, or numba's
    ``njit(cache=True)`` of the function where there is none."""

    def declare(function: Function) -> Function:
        name = export_name(function)
        DECLARED[name] = (function, signature)
        compiled = compiled_module()
        if compiled is None:
            from numba import njit

            return njit(cache=True)(function)
        try:
            return getattr(compiled, name)
        except AttributeError:
            raise RuntimeError(
                f"kernel {function.__module__}.{function.__name__} is not in "
                f"the compiled module: is its file in KERNEL_SOURCES?"
            ) from None

    return declare


def export_name(function: Callable) -> str:
    """The kernel's name in the compiled module: its module's last name and
    its own (``law_evaluate_law``)."""
    return f"{function.__module__.rsplit('.', 1)[-1]}_{function.__name__}"


def kernel_form() -> str:
    """"aot" when this process runs the ahead-of-time module, else "jit"
    (numba's, or Python under ``NUMBA_DISABLE_JIT=1``)."""
    return "jit" if compiled_module() is None else "aot"


def requested_form() -> str:
    """``DRAKE_SMPC_KERNELS``: "aot" (default) or "jit"."""
    form = os.environ.get(FORM_VARIABLE, "aot").strip().lower() or "aot"
    if form not in FORMS:
        warnings.warn(
            f"{FORM_VARIABLE}={form!r} is not one of {', '.join(FORMS)}; "
            "using aot",
            DrakeSmpcWarning,
            stacklevel=2,
        )
        return "aot"
    return form


def kernel_key(folder: Path | None = None) -> str:
    """What the compiled module is built from: the kernels' source files
    (in ``folder``, default this package's ``systems``), this file,
    NumPy's version (its C API) and the platform."""
    digest = hashlib.sha256()
    here = folder or Path(__file__).resolve().parent
    for source in (*KERNEL_SOURCES, Path(__file__).name):
        digest.update((here / source).read_bytes())
    digest.update(np.__version__.encode())
    digest.update(sys.platform.encode())
    return digest.hexdigest()[:16]


def module_name(key: str) -> str:
    return MODULE_PREFIX + key


def kernel_cache_folders() -> list[Path]:
    """Where the compiled module may be: ``__pycache__`` beside this file,
    then ``$XDG_CACHE_HOME/drake_smpc`` (``~/.cache/drake_smpc``)."""
    cache_home = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return [
        Path(__file__).resolve().parent / "__pycache__",
        Path(cache_home) / "drake_smpc",
    ]


@functools.cache
def compiled_module() -> ModuleType | None:
    """The ahead-of-time module of the current sources (built now if
    there is none), or None: ``DRAKE_SMPC_KERNELS=jit``, or it cannot be
    built (a ``DrakeSmpcWarning`` says why, once per version of the
    sources)."""
    if requested_form() == "jit":
        return None
    key = kernel_key()
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    name = module_name(key)
    for folder in kernel_cache_folders():
        if (folder / (name + suffix)).exists():
            return _load(name, folder / (name + suffix))
    for folder in kernel_cache_folders():
        if _writable(folder):
            path = _build_once(folder, name, suffix)
            return None if path is None else _load(name, path)
    return None


def _load(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def _build_once(folder: Path, name: str, suffix: str) -> Path | None:
    """Builds the module into ``folder`` unless another process did (or
    failed to) while this one waited for the lock."""
    target = folder / (name + suffix)
    failure = folder / (name + ".failed")
    with open(folder / (MODULE_PREFIX + "lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if target.exists():
            return target
        if failure.exists():
            return None
        reason = _build(folder, name)
        if reason is None and target.exists():
            _remove_other_versions(folder, name)
            return target
        reason = reason or "the builder wrote no module"
        failure.write_text(reason + "\n")
    warnings.warn(
        f"the compiled kernels could not be built ({reason}); using numba's "
        f"JIT, which adds ~0.7 s to every start (delete {failure} to retry)",
        DrakeSmpcWarning,
        stacklevel=3,
    )
    return None


def _build(folder: Path, name: str) -> str | None:
    """Runs the builder; None when it succeeded, else its last error
    line."""
    command = [
        sys.executable, "-m", "drake_smpc.systems.build_kernels",
        str(folder), name,
    ]  # fmt: skip
    environment = {**os.environ, FORM_VARIABLE: "jit"}
    try:
        done = subprocess.run(
            command,
            env=environment,
            capture_output=True,
            text=True,
            timeout=BUILD_TIMEOUT_S,
        )
    except (OSError, subprocess.TimeoutExpired) as error:
        return str(error)
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines() or [f"exit {done.returncode}"]
        return lines[-1]
    return None


def _remove_other_versions(folder: Path, name: str) -> None:
    """Only in this package's own ``__pycache__``: the modules of earlier
    sources of this checkout."""
    if folder != kernel_cache_folders()[0]:
        return
    for old in folder.glob(MODULE_PREFIX + "*"):
        if not old.name.startswith(name) and not old.name.endswith("lock"):
            old.unlink(missing_ok=True)
