"""Where the compiled kernels' module is kept, and its build
(``kernels.py`` uses them).

The module's name carries two keys: of the sources (the kernels' files and
the modules that compile and load them) and of the environment (the
interpreter, NumPy, numba, the machine). It is kept in ``__pycache__``
beside this file, or in ``$XDG_CACHE_HOME/drake_smpc`` where that cannot
be written. One process builds it (``build_kernels``, in a child process),
under a lock the others wait on; a build that would fail again leaves a
``.failed`` file beside it, a timeout or a signal does not.
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import re
import shutil
import site
import subprocess
import sys
import time as wall_clock
import warnings
from pathlib import Path

import numpy as np

from drake_smpc.errors import DrakeSmpcWarning

# The files that hold kernels (relative to this folder): their text is the
# compiled module's key, and the builder imports them.
KERNEL_SOURCES = ("auxiliary/law.py", "mpc/rows.py", "baselines/annc_law.py")
KERNEL_MODULES = tuple(
    "drake_smpc.systems." + source.removesuffix(".py").replace("/", ".")
    for source in KERNEL_SOURCES
)
# What else goes into the key: the modules that compile and load them.
KEY_SOURCES = (
    *KERNEL_SOURCES, "kernels.py", "kernel_cache.py", "build_kernels.py",
)  # fmt: skip
FORM_VARIABLE = "DRAKE_SMPC_KERNELS"  # "aot" (the default) or "jit"
MODULE_PREFIX = "drake_smpc_kernels_"
BUILD_TIMEOUT_S = 600.0
SOURCES_CHANGED_EXIT = 3  # the builder's exit when the sources moved on
STALE_SCRATCH_S = 3600.0  # a killed build's scratch folder, removed after


def source_key(folder: Path | None = None) -> str:
    """The kernels' sources (in ``folder``, default this package's
    ``systems``) and the modules that compile and load them."""
    digest = hashlib.sha256()
    here = folder or Path(__file__).resolve().parent
    for source in KEY_SOURCES:
        digest.update((here / source).read_bytes())
    return digest.hexdigest()[:16]


def environment_key() -> str:
    """What else the module depends on: the environment (``sys.prefix``:
    a venv, whatever name its interpreter is called by), the interpreter's
    version and extension suffix, NumPy's version (its C API), numba's and
    llvmlite's (the compiler; read from their files, not imported), the
    machine."""
    digest = hashlib.sha256()
    for part in (
        os.path.realpath(sys.prefix), sys.version,
        importlib.machinery.EXTENSION_SUFFIXES[0], np.__version__,
        platform.machine(), sys.platform,
    ):  # fmt: skip
        digest.update(part.encode() + b"\0")
    for package in ("numba", "llvmlite"):
        spec = importlib.util.find_spec(package)
        for location in (spec.submodule_search_locations or []) if spec else []:
            version = Path(location) / "_version.py"
            if version.exists():
                digest.update(version.read_bytes())
    return digest.hexdigest()[:12]


def module_name(sources: str, environment: str) -> str:
    return f"{MODULE_PREFIX}{sources}_{environment}"


def kernel_cache_folders() -> list[Path]:
    """Where the compiled module may be: ``__pycache__`` beside this file,
    then ``$XDG_CACHE_HOME/drake_smpc`` (``~/.cache/drake_smpc``; none
    for a user without a home)."""
    folders = [Path(__file__).resolve().parent / "__pycache__"]
    try:
        cache_home = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    except RuntimeError:  # no HOME and no passwd entry
        return folders
    return [*folders, Path(cache_home) / "drake_smpc"]


def module_path(sources: str) -> tuple[str, Path] | None:
    """(name, path) of the module of ``sources`` (``source_key()``) and
    this environment, built now if no cache folder holds it; None if it
    could not be built, a ``DrakeSmpcWarning`` saying why (in every
    process, until the ``.failed`` file it names is deleted)."""
    name = module_name(sources, environment_key())
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    folders = kernel_cache_folders()
    for folder in folders:
        if (folder / (name + suffix)).exists():
            return name, folder / (name + suffix)
    problems = []
    for folder in folders:
        if not _writable(folder):
            problems.append(f"{folder} cannot be written")
            continue
        try:
            path = _build_once(folder, name, sources, suffix)
        except OSError as error:  # its lock, its files
            problems.append(f"{folder}: {error}")
            continue
        return None if path is None else (name, path)
    warn_fallback("no folder to build it in: " + "; ".join(problems))
    return None


def warn_fallback(reason: str, stacklevel: int = 4) -> None:
    warnings.warn(
        f"the compiled kernels are not used ({reason}); using numba's JIT, "
        "which adds ~0.6 s to every start",
        DrakeSmpcWarning,
        stacklevel=stacklevel,
    )


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def _build_once(
    folder: Path, name: str, sources: str, suffix: str
) -> Path | None:
    """Builds the module into ``folder`` unless another process did (or
    failed to, for good) while this one waited for the lock."""
    target = folder / (name + suffix)
    failure = folder / (name + ".failed")
    # Read-only and created if missing: a lock another user made still
    # takes flock.
    lock = os.open(folder / (MODULE_PREFIX + "lock"), os.O_RDONLY | os.O_CREAT)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if target.exists():
            return target
        if failure.exists():
            reason, lasting = failure.read_text().strip(), True
        else:
            reason, lasting = _build(folder, name)
            if reason is None and target.exists():
                _remove_stale(folder, sources)
                return target
            reason = reason or "the builder wrote no module"
            if lasting:
                failure.write_text(reason + "\n")
    finally:
        os.close(lock)
    retry = (
        f"delete {failure} to retry, or set {FORM_VARIABLE}=jit"
        if lasting
        else "retried next time"
    )
    warn_fallback(f"it could not be built: {reason}; {retry}")
    return None


def _build(folder: Path, name: str) -> tuple[str | None, bool]:
    """Runs the builder on this package (``-P`` and ``PYTHONPATH``: not
    one the working folder holds), without the caller's numba settings.
    (None, _) when it succeeded, else (its error, whether it would fail
    again: not a timeout, a signal or sources that changed meanwhile)."""
    command = [
        sys.executable, "-P", "-m", "drake_smpc.systems.build_kernels",
        str(folder), name,
    ]  # fmt: skip
    root = str(Path(__file__).resolve().parents[2])
    sites = {os.path.realpath(path) for path in site.getsitepackages()}
    environment = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith("NUMBA_")
    }
    environment[FORM_VARIABLE] = "jit"
    # An installed package is found as it was; a checkout (an editable
    # install) goes first, before any drake_smpc of the working folder.
    first = [] if os.path.realpath(root) in sites else [root]
    environment["PYTHONPATH"] = os.pathsep.join(
        [*first, *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    try:
        done = subprocess.run(
            command,
            env=environment,
            capture_output=True,
            text=True,
            timeout=BUILD_TIMEOUT_S,
        )
    except subprocess.TimeoutExpired:
        return f"no module after {BUILD_TIMEOUT_S:g} s", False
    except OSError as error:
        return str(error), True
    if done.returncode == 0:
        return None, True
    lasting = done.returncode > 0 and done.returncode != SOURCES_CHANGED_EXIT
    return _error_line(done.stderr, done.returncode), lasting


def _error_line(stderr: str, status: int) -> str:
    """The builder's exception (``SomeError: ...``), else its last line."""
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    for line in reversed(lines):
        if re.match(r"^[\w.]*(Error|Exception|Exit)\b", line):
            return line
    return lines[-1] if lines else f"exit {status}"


def _remove_stale(folder: Path, sources: str) -> None:
    """Only in this package's own ``__pycache__``: the modules of earlier
    sources of this checkout (for any environment), and the scratch
    folders of builds that were killed."""
    if folder != kernel_cache_folders()[0]:
        return
    current = MODULE_PREFIX + sources
    for old in folder.glob(MODULE_PREFIX + "*"):
        if old.is_dir():  # a build's scratch folder
            if wall_clock.time() - old.stat().st_mtime > STALE_SCRATCH_S:
                shutil.rmtree(old, ignore_errors=True)
        elif not (old.name.startswith(current) or old.name.endswith("lock")):
            try:
                old.unlink(missing_ok=True)
            except OSError:  # another user's: left
                pass
