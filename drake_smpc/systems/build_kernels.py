"""Builds the ahead-of-time module of the loop kernels (``kernels.py``).

``python -m drake_smpc.systems.build_kernels FOLDER NAME`` imports the
kernel sources (numba's JIT form, ``DRAKE_SMPC_KERNELS=jit``), exports
every declared kernel with its signature through ``numba.pycc`` and
compiles them for the platform's generic CPU (a module any machine of the
platform can load) into ``FOLDER/NAME<extension suffix>``, written whole
or not at all. ``NAME`` carries the key of the sources and the
environment (``kernel_cache.module_name``); if the sources are not those of
the key before and after the build (edited meanwhile), it writes nothing
and exits with ``kernel_cache.SOURCES_CHANGED_EXIT``.
``kernel_cache.module_path`` runs it when the module it needs is missing.
"""

from __future__ import annotations

import importlib
import os
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from drake_smpc.systems import kernel_cache, kernels


def _require_this_environment(name: str) -> str:
    """The caller's environment key is this process's (returned): else the
    build is for another interpreter or packages (a parent run with ``-I``
    or an edited ``sys.path``) and would fail again."""
    environment = kernel_cache.environment_key()
    if not name.endswith("_" + environment):
        raise RuntimeError(
            f"the builder's environment ({sys.prefix}, numpy "
            f"{np.__version__}) is not the caller's: module {name}, this "
            f"environment's key {environment}"
        )
    return environment


def build(folder: Path, name: str) -> Path | None:
    """Compiles every kernel of ``kernel_cache.KERNEL_MODULES`` into
    ``folder/name<suffix>``; returns the path, or None when the sources
    are no longer those ``name`` was asked for."""
    if kernels.requested_form() != "jit":
        raise RuntimeError(
            f"build_kernels needs {kernels.FORM_VARIABLE}=jit (it compiles "
            "numba's form of the kernels)"
        )
    environment = _require_this_environment(name)

    def sources_unchanged() -> bool:
        return name == kernel_cache.module_name(
            kernel_cache.source_key(), environment
        )

    if not sources_unchanged():
        return None
    for module in kernel_cache.KERNEL_MODULES:
        importlib.import_module(module)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pycc's pending deprecation
        from numba.pycc import CC

    prefix = kernel_cache.MODULE_PREFIX + "scratch"
    with tempfile.TemporaryDirectory(dir=folder, prefix=prefix) as scratch:
        compiler = CC(name)
        compiler.output_dir = scratch
        compiler.verbose = False
        for export, (function, signature) in kernels.DECLARED.items():
            compiler.export(export, signature)(function)
        compiler.compile()
        if not sources_unchanged():
            return None
        (built,) = Path(scratch).glob(name + "*")
        target = folder / built.name
        os.replace(built, target)  # whole or not at all
    return target


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m drake_smpc.systems.build_kernels FOLDER NAME",
              file=sys.stderr)  # fmt: skip
        return 2
    if build(Path(argv[0]), argv[1]) is None:
        print("SourcesChanged: the kernels' sources changed during the build",
              file=sys.stderr)  # fmt: skip
        return kernel_cache.SOURCES_CHANGED_EXIT
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
