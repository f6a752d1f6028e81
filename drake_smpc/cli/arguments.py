"""Reading and checking the command line's arguments (output places, numbers,
controllers, scenarios).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from drake_smpc.config.loading import (
    controller_params_for,
    load_scenario,
    load_scenario_file,
)
from drake_smpc.config.scenario import ServoConfig
from drake_smpc.errors import ConfigError, did_you_mean

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_HELD = 4  # a served controller held the arm and stopped; a robot stopped
EXIT_INTERRUPTED = 130


def output_folder(text: str, flag: str = "--out") -> Path:
    """The folder ``text``, checked before any work (so a run never finds
    an unwritable output only at its end): a folder or nothing yet, under
    a folder we may write in. It is created when the first file is
    written, so bad input leaves nothing behind."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{flag} {path} exists and is not a folder")
    _check_writable_place(path, path, flag)
    return path


def output_file(text: str, flag: str = "--out") -> Path:
    """The file ``text``, checked like ``output_folder``: not a folder, in
    a folder (or a place for one) we may write in."""
    path = Path(text)
    if path.is_dir():
        raise ConfigError(f"{flag} {path} is a folder; give a file name")
    _check_writable_place(path.parent, path, flag)
    return path


def _check_writable_place(folder: Path, path: Path, flag: str) -> None:
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{flag} {path}: {existing} is not a folder")
    try:  # a real write (permission bits do not stop root; mounts do)
        handle, probe = tempfile.mkstemp(dir=existing, prefix=".probe-")
        os.close(handle)
        os.remove(probe)
    except OSError as error:
        raise ConfigError(
            f"{flag} {path}: cannot write in {existing} ({error.strerror})"
        ) from None


def check_numbers(arguments: argparse.Namespace) -> None:
    """The CLI's numbers, before anything runs: finite positive durations,
    seeds ≥ 0, at least one worker, run, row or level."""
    duration = getattr(arguments, "duration", None)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ConfigError(
            f"--duration must be a finite number of seconds > 0, got "
            f"{duration:g}"
        )
    seed = getattr(arguments, "seed", None)
    if seed is not None and not 0 <= seed < 2**32:
        raise ConfigError(f"--seed must be in [0, 2**32), got {seed}")
    for flag in ("workers", "runs", "limit", "depth"):
        value = getattr(arguments, flag, None)
        if value is not None and value < 1:
            raise ConfigError(f"--{flag} must be ≥ 1, got {value}")


def params_for(arguments: argparse.Namespace, scenario):
    """--params over the scenario's table, else that table."""
    return controller_params_for(scenario, arguments.params)


def parse_controllers(text: str | None) -> list[str]:
    """Comma-separated names; empty or 'all' means every controller."""
    from drake_smpc.closed_loop.registry import controller_names

    known = controller_names()
    if not text or text == "all":
        return known
    chosen = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in chosen if name not in known]
    if unknown:
        raise ConfigError(
            f"unknown controller '{unknown[0]}';"
            f"{did_you_mean(unknown[0], known)} choose from: "
            f"{', '.join(known)}"
        )
    return chosen


def parse_times(text: str) -> list[float]:
    """'0.3,1,3' → [0.3, 1.0, 3.0]; each finite and ≥ 0."""
    try:
        times = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise ConfigError(
            f"--times takes comma-separated seconds, got '{text}'"
        ) from None
    if not times or not all(np.isfinite(t) and t >= 0.0 for t in times):
        raise ConfigError(f"--times needs finite times ≥ 0, got '{text}'")
    return times


def scenario_from(arguments: argparse.Namespace):
    """The scenario of --scenario / --config, with the servo defaults when
    --servo is given and the file has no servo: section."""
    if arguments.config:
        scenario = load_scenario_file(arguments.config)
    else:
        scenario = load_scenario(arguments.scenario)
    if getattr(arguments, "servo", False) and scenario.servo is None:
        scenario.servo = ServoConfig()
    return scenario


def file_of(arguments: argparse.Namespace, source: str) -> str:
    """The file that holds an ill-posed field: the scenario (--config, or
    the shipped one named by --scenario) or the parameters (--params, or
    the table the scenario names)."""
    config = getattr(arguments, "config", None)
    scenario = config or getattr(arguments, "scenario", None) or "nominal"
    if source == "scenario":
        return config or f"scenario '{scenario}'"
    params = getattr(arguments, "params", None)
    return params or f"the parameter table of scenario '{scenario}'"


def progress_bar(arguments, total: float, label: str, unit: str = "s"):
    """A ProgressBar drawn on a terminal unless ``--quiet``."""
    from drake_smpc.reporting.progress import ProgressBar

    enabled = not arguments.quiet and sys.stderr.isatty()
    return ProgressBar(total, label, enabled, unit=unit)


class RunBars:
    """Progress bars over runs for the CLI's studies: ``for_study(label)``
    gives the callback ``run_sweep`` calls as each run ends. A study's bar
    is made at its first finished run (when the runs left are known), and
    closed when the next study starts or by ``close``."""

    def __init__(self, arguments: argparse.Namespace) -> None:
        self._arguments = arguments
        self._label: str | None = None
        self._bar = None

    def for_study(self, label: str):
        def update(done: int, total: int, name: str) -> None:
            if label != self._label:
                self.close()
                self._bar = progress_bar(self._arguments, total, label, "runs")
                self._label = label
            self._bar.update(done, name)

        return update

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
            self._label = None


# Where the replay's camera is and what it looks at, in the world [m].
REPLAY_CAMERA_M = (1.2, -1.5, 1.0)
REPLAY_TARGET_M = (0.3, 0.0, 0.45)


def start_meshcat(arguments: argparse.Namespace):
    if not (arguments.meshcat or arguments.meshcat_html):
        return None
    from pydrake.common import _set_log_level
    from pydrake.geometry import Meshcat

    # Drake's Meshcat says where it listens; for an offline file that line
    # would send the user to a server that is gone when the run ends.
    level = _set_log_level("warn") if not arguments.meshcat else None
    try:
        meshcat = Meshcat()
    finally:
        if level is not None:
            _set_log_level(level)
    # Meshcat's default camera sits at the floor's height, 3 m away: the
    # arm is small and seen edge-on. This one looks down on it from the
    # front right, at its middle (an arm of about 1 m).
    meshcat.SetCameraPose(
        camera_in_world=REPLAY_CAMERA_M, target_in_world=REPLAY_TARGET_M
    )
    if arguments.meshcat:
        print(f"Meshcat is serving the arm at {meshcat.web_url()}", flush=True)
    return meshcat


def finish_meshcat(arguments: argparse.Namespace, meshcat) -> None:
    from drake_smpc.reporting.replay import write_static_html

    if arguments.meshcat_html:
        path = Path(arguments.meshcat_html)
        write_static_html(meshcat, path)
        print(f"wrote the 3-D replay {path}")
    else:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    if arguments.meshcat and sys.stdin.isatty():
        input(f"replay at {meshcat.web_url()}; press Enter to quit ")
