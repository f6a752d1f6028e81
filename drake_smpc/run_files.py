"""Run files: what a run leaves on disk, written the same way everywhere.

``write_run(result, out_dir)`` writes one simulation's ``metrics.json``,
``log.npz`` (deterministic signals), ``solver_timing.npz`` (wall-clock
solve times, only for controllers with an MPC) and ``tracking.png/.svg``
(the paper's Fig. 3). The CLI's ``simulate`` calls it, ``compare`` for
every run (``DIR/runs/<scenario>/<controller>/``, without figures); Python
users call it on the ``SimulationResult`` that ``simulate`` returns. Sweep
records (``sweep.py``) go through the same writer.

Every file of the package (run files, sweep records, figures, reports) goes
through ``write_atomically``: written to a temporary file in the target
folder and renamed, with the permissions a plain ``open`` would give
(0666 less the umask), and the temporary file removed if writing fails.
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
    from drake_smpc.simulation import SimulationResult

METRICS_FILE = "metrics.json"
LOG_FILE = "log.npz"
TIMING_FILE = "solver_timing.npz"
TRACKING_FIGURE = "tracking"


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


def write_run(
    result: SimulationResult,
    out_dir: str | Path,
    title: str | None = None,
    figures: bool = True,
) -> list[Path]:
    """Writes one run's files into ``out_dir`` (created if needed) and
    returns their paths. ``title`` heads the tracking figure (default:
    "<controller>, scenario '<name>'"); ``figures=False`` leaves it out. A
    ``solver_timing.npz`` left by an earlier run in the same folder is
    removed when this run has none."""
    from drake_smpc.plotting import plot_run
    from drake_smpc.simulation import joint_labels, split_timing

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = result.metrics
    write_json(out / METRICS_FILE, metrics)
    signals, timing = split_timing(result.logs)
    write_log(out / LOG_FILE, signals)
    written = [out / METRICS_FILE, out / LOG_FILE]
    if timing:
        write_log(out / TIMING_FILE, timing)
        written.append(out / TIMING_FILE)
    else:
        (out / TIMING_FILE).unlink(missing_ok=True)
    if not figures:
        return written
    constraints = result.scenario.constraints
    written += plot_run(
        result.logs,
        np.asarray(constraints.position_rad),
        np.asarray(constraints.velocity_rad_s),
        title or f"{metrics['controller']}, scenario '{metrics['scenario']}'",
        joint_labels(result.closed_loop),
        out / TRACKING_FIGURE,
    )
    return written
