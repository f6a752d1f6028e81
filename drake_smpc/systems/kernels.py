"""The compiled loop kernels, built ahead of time.

The auxiliary law (``auxiliary/law.py``), the ANNC law
(``baselines/annc_law.py``) and the MPC's rate rows (``mpc/rows.py``) are
loop kernels written for numba, each marked ``@kernel(signature)`` with its
numba signature. numba compiles all of them ahead of time (``numba.pycc``)
into one extension module, once for each version of their sources and of
the environment (the venv, Python, NumPy, numba), kept in ``__pycache__``
beside this file (or, where that cannot be written, in
``$XDG_CACHE_HOME/drake_smpc``; ``kernel_cache.py``).
Every later process imports that module: no numba, no LLVM and no SciPy in
it. numba's import and its first load of cached kernels cost ~0.6 s of
every command's start (docs/performance.md).

The first process after a change builds the module (~15–20 s, in a child
process ``python -m drake_smpc.systems.build_kernels``; one process builds,
the others wait for it). Where it cannot be built (no C compiler, a numba
without ``pycc``), with ``DRAKE_SMPC_KERNELS=jit`` or with
``NUMBA_DISABLE_JIT=1``, the kernels are numba's ``njit(cache=True)`` of
the same functions, compiled at their first call and cached by numba
(``NUMBA_DISABLE_JIT=1``: run as Python, for a debugger). Both forms
compute the same numbers bit for bit (tests/test_kernels.py);
``kernel_form()`` says which one this process uses.

A compiled kernel checks its arguments (``CompiledKernel``): pycc's own
wrapper checks only their number, and its code would read any buffer as
its signature says. The controllers' own calls, whose buffers they make,
take ``unchecked(kernel)``.
"""

from __future__ import annotations

import functools
import importlib.machinery
import importlib.util
import os
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar

import numpy as np

from drake_smpc.errors import DrakeSmpcWarning
from drake_smpc.systems import kernel_cache
from drake_smpc.systems.kernel_cache import FORM_VARIABLE

Function = TypeVar("Function", bound=Callable)

FORMS = ("aot", "jit")  # the values of FORM_VARIABLE
# The argument types a signature may use: numba's name → NumPy's dtype.
ARRAY_TYPES = {"f8": np.dtype(np.float64), "i8": np.dtype(np.int64)}
BOOLEAN = (bool, np.bool_)
# numba's scalar types → the Python values a kernel takes for them.
SCALAR_TYPES = {
    "f8": (float, int, np.floating, np.integer),
    "i8": (int, np.integer),
    "b1": BOOLEAN,
}

# Every kernel of the imported sources: export name → (Python function,
# numba signature). Filled as the sources import; the builder reads it.
DECLARED: dict[str, tuple[Callable, str]] = {}
# The kernel modules checked against the source key of the compiled
# module this process loaded (compiled code, like numba's, is loaded once
# per process).
_CHECKED_MODULES: set[str] = set()


class CompiledKernel:
    """An ahead-of-time compiled kernel behind a check of its arguments:
    each array a C-contiguous, aligned ``numpy.ndarray`` of the signature's
    dtype and dimensions (writable for the argument named ``out``), each
    scalar a number, an integer or a bool as the signature says; else
    ``TypeError``."""

    def __init__(
        self,
        compiled: Callable,
        function: Callable,
        arguments: list[tuple[np.dtype, int] | str],
    ):
        """``arguments``: ``argument_types`` of the kernel's signature."""
        self.compiled = compiled
        self.py_func = function
        self.__name__ = function.__name__
        self.__qualname__ = function.__qualname__
        self.__module__ = function.__module__
        self.__doc__ = function.__doc__
        self._count = len(arguments)
        names = function.__code__.co_varnames[: self._count]
        self._arrays = [
            (index, kind, names[index] == "out")  # ``out`` is written
            for index, kind in enumerate(arguments)
            if not isinstance(kind, str)
        ]
        self._scalars = [
            (index, SCALAR_TYPES[kind])
            for index, kind in enumerate(arguments)
            if isinstance(kind, str)
        ]

    def __call__(self, *arguments: Any) -> Any:
        if len(arguments) != self._count:
            raise TypeError(
                f"{self.__name__}() takes {self._count} arguments, "
                f"got {len(arguments)}"
            )
        for index, (dtype, dimensions), written in self._arrays:
            value = arguments[index]
            if not (
                type(value) is np.ndarray
                and value.dtype == dtype
                and value.ndim == dimensions
                and value.flags.c_contiguous
                and value.flags.aligned
                and (value.flags.writeable or not written)
            ):
                what = "writable " if written else ""
                raise TypeError(
                    f"{self.__name__}() argument {index + 1} must be a "
                    f"{what}C-contiguous {dtype} array of {dimensions} "
                    f"dimension(s), got {_described(value)}"
                )
        for index, accepted in self._scalars:
            value = arguments[index]
            if not isinstance(value, accepted) or (
                isinstance(value, bool | np.bool_) and accepted is not BOOLEAN
            ):
                raise TypeError(
                    f"{self.__name__}() argument {index + 1} must be "
                    f"{accepted_name(accepted)}, got {type(value).__name__}"
                )
        return self.compiled(*arguments)

    def __repr__(self) -> str:
        return f"<compiled kernel {self.__module__}.{self.__qualname__}>"


def kernel(signature: str) -> Callable[[Function], Function]:
    """Marks a numba kernel: ``signature`` is its numba signature, with
    arrays ``f8[::1]``, ``f8[:,::1]``, ``i8[::1]`` (C-contiguous) and
    scalars ``f8``, ``i8``, ``b1``. Returns the ahead-of-time compiled
    function (a ``CompiledKernel``), or numba's ``njit(cache=True)`` of
    the function where there is none."""
    arguments = argument_types(signature)  # one it cannot check: refused

    def declare(function: Function) -> Function:
        name = export_name(function)
        earlier = DECLARED.get(name)
        if earlier is not None and (
            earlier[0].__module__,
            earlier[0].__qualname__,
        ) != (function.__module__, function.__qualname__):
            raise RuntimeError(
                f"kernels {earlier[0].__module__}.{earlier[0].__qualname__} "
                f"and {function.__module__}.{function.__qualname__} have "
                f"the same compiled name {name}"
            )
        DECLARED[name] = (function, signature)
        compiled = compiled_module()
        if compiled is None:
            from numba import njit

            return njit(cache=True)(function)
        _require_loaded_sources(function.__module__, compiled)
        try:
            return CompiledKernel(getattr(compiled, name), function, arguments)
        except AttributeError:
            raise RuntimeError(
                f"kernel {function.__module__}.{function.__name__} is not in "
                f"the compiled module: is its file in KERNEL_SOURCES?"
            ) from None

    return declare


def _require_loaded_sources(module: str, compiled: ModuleType) -> None:
    """The kernels' sources are those of the ``compiled`` module this
    process loaded (its name carries their key; checked once per kernel
    module: a file edited, or a module reloaded, after the first kernel
    was loaded would wrap new Python around old compiled code)."""
    if module in _CHECKED_MODULES:
        return
    sources = kernel_cache.module_name(kernel_cache.source_key(), "")
    if not compiled.__name__.startswith(sources):
        raise RuntimeError(
            f"the kernels' sources changed after this process loaded their "
            f"compiled module (importing {module}); start a new process"
        )
    _CHECKED_MODULES.add(module)


def unchecked(compiled: Callable) -> Callable:
    """The kernel without its argument check (numba's dispatcher as it
    is): for calls whose buffers the caller made of the signature's
    types."""
    if isinstance(compiled, CompiledKernel):
        return compiled.compiled
    return compiled


def accepted_name(accepted: tuple[type, ...]) -> str:
    return {BOOLEAN: "a bool", SCALAR_TYPES["i8"]: "an integer"}.get(
        accepted, "a number"
    )


def argument_types(signature: str) -> list[tuple[np.dtype, int] | str]:
    """Per argument of ``signature``: (dtype, dimensions) of an array, or
    the scalar's numba type ("f8", "i8", "b1")."""
    text = signature.strip()
    start = _opening_of_last_group(text)
    if start is None:
        raise ValueError(f"kernel signature {signature!r} is not ret(args)")
    kinds: list[tuple[np.dtype, int] | str] = []
    for argument in _top_level_split(text[start + 1 : -1]):
        argument = argument.strip()
        array = re.fullmatch(r"(\w+)\[((?::,)*)::1\]", argument)
        if array is not None and array.group(1) in ARRAY_TYPES:
            kinds.append(
                (ARRAY_TYPES[array.group(1)], array.group(2).count(":") + 1)
            )
        elif argument in SCALAR_TYPES:
            kinds.append(argument)
        else:
            raise ValueError(
                f"kernel signature {signature!r}: argument {argument!r} is "
                f"not one of {', '.join(SCALAR_TYPES)} or a C-contiguous "
                f"array of {', '.join(ARRAY_TYPES)}"
            )
    return kinds


def _opening_of_last_group(text: str) -> int | None:
    """Where the parenthesis that closes ``text`` opens."""
    if not text.endswith(")"):
        return None
    depth = 0
    for index in range(len(text) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(text[index], 0)
        if depth == 0:
            return index if index > 0 else None
    return None


def _top_level_split(text: str) -> list[str]:
    """``text`` split at the commas outside brackets and parentheses."""
    parts, depth, start = [], 0, 0
    for index, character in enumerate(text):
        depth += {"[": 1, "(": 1, "]": -1, ")": -1}.get(character, 0)
        if character == "," and depth == 0:
            parts.append(text[start:index])
            start = index + 1
    parts.append(text[start:])
    return [part for part in parts if part.strip()]


def export_name(function: Callable) -> str:
    """The kernel's name in the compiled module: its module's last name and
    its own (``law_evaluate_law``)."""
    return f"{function.__module__.rsplit('.', 1)[-1]}_{function.__name__}"


def kernel_form() -> str:
    """"aot" when this process runs the ahead-of-time module, else "jit"
    (numba's, or Python under ``NUMBA_DISABLE_JIT=1``)."""
    return "jit" if compiled_module() is None else "aot"


def requested_form() -> str:
    """``DRAKE_SMPC_KERNELS``: "aot" (default) or "jit"; "jit" also
    under ``NUMBA_DISABLE_JIT=1`` (Python, for a debugger)."""
    form = os.environ.get(FORM_VARIABLE, "aot").strip().lower() or "aot"
    if form not in FORMS:
        warnings.warn(
            f"{FORM_VARIABLE}={form!r} is not one of {', '.join(FORMS)}; "
            "using aot",
            DrakeSmpcWarning,
            stacklevel=2,
        )
        form = "aot"
    if os.environ.get("NUMBA_DISABLE_JIT", "0").strip() not in ("", "0"):
        return "jit"
    return form


@functools.cache
def compiled_module() -> ModuleType | None:
    """The ahead-of-time module of the current sources and environment
    (built now if there is none), or None: the JIT form was asked for, or
    the module could not be built or loaded (a ``DrakeSmpcWarning`` says
    why)."""
    if requested_form() == "jit":
        return None
    found = kernel_cache.module_path(kernel_cache.source_key())
    if found is None:
        return None
    try:
        return _load(*found)
    except (OSError, ImportError) as error:
        kernel_cache.warn_fallback(
            f"{found[1]} could not be loaded ({error}); delete it to build "
            "it again"
        )
        return None


def _load(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _described(value: Any) -> str:
    if isinstance(value, np.ndarray):
        layout = "C-contiguous" if value.flags.c_contiguous else "strided"
        return f"a {layout} {value.dtype} array of shape {value.shape}"
    return type(value).__name__
