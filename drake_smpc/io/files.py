"""Atomic file writing: every file of the package (run files, sweep
records, figures, reports) goes through ``write_atomically``: written to a
temporary file in the target folder and renamed, with the permissions a
plain ``open`` would give (0666 less the umask), and the temporary file
removed if writing fails.

This package imports nothing from drake_smpc.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    pass


def write_atomically(path: Path, write: Callable[[Path], Any]) -> None:
    """Calls ``write(temporary)`` and renames the temporary file to
    ``path`` (its folder created if needed); an interrupted or failed write
    leaves neither a half-written ``path`` nor the temporary file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(
        dir=path.parent, prefix=f".tmp-{path.stem}-", suffix=path.suffix
    )
    os.close(handle)
    try:
        write(Path(temporary))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def write_text(path: Path, text: str) -> None:
    write_atomically(path, lambda temporary: temporary.write_text(text))


def write_json(path: Path, data: Any, indent: int = 2) -> None:
    write_text(path, json.dumps(data, indent=indent) + "\n")


def write_log(path: Path, logs: dict[str, np.ndarray]) -> None:
    def save(temporary: Path) -> None:
        with open(temporary, "wb") as stream:
            np.savez_compressed(stream, **logs)

    write_atomically(path, save)
