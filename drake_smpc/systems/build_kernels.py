"""Builds the ahead-of-time module of the loop kernels (``kernels.py``).

``python -m drake_smpc.systems.build_kernels FOLDER NAME`` imports the
kernel sources (numba's JIT form, ``DRAKE_SMPC_KERNELS=jit``), exports
every declared kernel with its signature through ``numba.pycc`` and
compiles them for a generic x86-64 (or the platform's generic) CPU into
``FOLDER/NAME<extension suffix>``, written whole or not at all.
``kernels.compiled_module`` runs it when the module of the current sources
is missing.
"""

from __future__ import annotations

import importlib
import os
import sys
import tempfile
import warnings
from pathlib import Path

from drake_smpc.systems import kernels


def build(folder: Path, name: str) -> Path:
    """Compiles every kernel of ``kernels.KERNEL_MODULES`` into
    ``folder/name<suffix>``; returns the path."""
    if kernels.requested_form() != "jit":
        raise RuntimeError(
            f"build_kernels needs {kernels.FORM_VARIABLE}=jit (it compiles "
            "numba's form of the kernels)"
        )
    for module in kernels.KERNEL_MODULES:
        importlib.import_module(module)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pycc's pending deprecation
        from numba.pycc import CC

    with tempfile.TemporaryDirectory(dir=folder) as scratch:
        compiler = CC(name)
        compiler.output_dir = scratch
        compiler.verbose = False
        for export, (function, signature) in kernels.DECLARED.items():
            compiler.export(export, signature)(function)
        compiler.compile()
        (built,) = Path(scratch).glob(name + "*")
        target = folder / built.name
        os.replace(built, target)  # whole or not at all
    return target


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m drake_smpc.systems.build_kernels FOLDER NAME",
              file=sys.stderr)  # fmt: skip
        return 2
    build(Path(argv[0]), argv[1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
