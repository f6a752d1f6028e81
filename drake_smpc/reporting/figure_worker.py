"""A run's figure made in a second process while the run simulates.

matplotlib costs a run about a second: its import, making fifteen axes
with their ticks, and the first drawing of each font and formula. None of
it needs the run's data. ``drake-smpc simulate`` therefore starts a
``RunFigureWorker`` before it builds the diagram: the worker imports
matplotlib on the machine's other core, makes the figure's axes as soon as
it is told their ``RunFigureLayout`` and draws a stand-in run on them once
(in memory). When the run ends, only the run's curves remain to be drawn
on the warm figure and saved; the figure is the same, pixel for pixel, as
``run_figure.plot_run`` makes in one process.

The worker reads pickled requests on its stdin and answers on its stdout:
``("prepare", layout)`` (no answer), ``("draw", arguments of plot_run)``
(answered ``("written", paths)`` or ``("failed", message)``). It exits at
the end of its input, so it never outlives its parent.

Run it as ``python -m drake_smpc.reporting.figure_worker``; it imports
numpy, matplotlib and this package's figure modules (with the
configuration's: Drake's YAML and trajectories, not its multibody or
systems code). ``simulate`` starts it only where the process may use two
cores (``figure_worker_useful``).
"""

from __future__ import annotations

import gc
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO

import numpy as np

if TYPE_CHECKING:
    from drake_smpc.config.joint_ranges import PositionRanges
    from drake_smpc.reporting.run_figure_layout import RunFigureLayout

# The worker's niceness: below the simulation where they share a core.
WORKER_NICENESS = 10
# the logs the figure draws (a run's others stay in this process)
FIGURE_LOGS = (
    "time", "q", "v", "q_d", "v_d", "q_nominal", "v_nominal", "deviation",
    "tube_radius",
)  # fmt: skip


def figure_worker_useful() -> bool:
    """Whether this process may run on two cores or more: on one, the
    worker would only take time from the simulation."""
    try:
        return len(os.sched_getaffinity(0)) >= 2
    except AttributeError:  # no sched_getaffinity (macOS)
        return (os.cpu_count() or 1) >= 2


class FigureWorkerError(RuntimeError):
    """The worker could not make the figure (it failed to start, died, or
    raised); the message says why."""


class RunFigureWorker:
    """The client side: starts the worker process, tells it the layout,
    asks for the figure. A context manager (closing ends the worker). The
    worker runs at a lower priority (``WORKER_NICENESS``): where the two
    processes share a core, the simulation and its timings come first."""

    def __init__(self) -> None:
        self._failure: str | None = None
        self._errors = tempfile.TemporaryFile()
        self._errors_said = 0  # how much of the worker's stderr was passed on
        try:
            self._process: subprocess.Popen | None = subprocess.Popen(
                [sys.executable, "-m", __name__],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=self._errors,
            )
        except OSError as error:
            self._process = None
            self._failure = f"the figure worker did not start: {error}"

    def __enter__(self) -> RunFigureWorker:
        return self

    def __exit__(self, *exception) -> None:
        self.close()

    def prepare(self, layout: RunFigureLayout) -> None:
        """Makes the axes of ``layout`` and warms them, while this process
        goes on. A worker that is gone already is not this process's error:
        ``draw`` reports it."""
        if self._failure is not None:
            return
        try:
            self._send(("prepare", layout))
        except FigureWorkerError as error:
            self._failure = str(error)

    def draw(
        self,
        logs: dict[str, np.ndarray],
        position_ranges: PositionRanges | np.ndarray,
        velocity_limit: np.ndarray,
        title: str,
        joint_labels: list[str],
        path_stem: Path,
        formats: tuple[str, ...],
        diverged_at_s: float | None = None,
    ) -> list[Path]:
        """``run_figure.plot_run`` with these arguments, in the worker;
        waits for its files. What the worker printed on stderr meanwhile
        (matplotlib's warnings) is printed here."""
        if self._failure is not None:
            raise FigureWorkerError(self._failure)
        figure_logs = {k: v for k, v in logs.items() if k in FIGURE_LOGS}
        arguments = (
            figure_logs, position_ranges, np.asarray(velocity_limit), title,
            list(joint_labels), Path(path_stem), tuple(formats), diverged_at_s,
        )  # fmt: skip
        self._send(("draw", arguments))
        try:
            kind, answer = pickle.load(self._process.stdout)
        except (EOFError, OSError, pickle.UnpicklingError) as error:
            raise FigureWorkerError(self._why(error)) from None
        self._pass_on_stderr()
        if kind != "written":
            raise FigureWorkerError(answer)
        return answer

    def close(self) -> None:
        """Ends the worker. Its files are written before it answers, so
        nothing is lost by killing it; a worker still warming up a figure
        that will not be drawn (the run failed or was interrupted) is not
        waited for."""
        if self._process is not None:
            if self._process.poll() is None:
                self._process.kill()
            self._process.wait()
            for stream in (self._process.stdin, self._process.stdout):
                try:  # a dead worker's pipe may still hold what it never read
                    stream.close()
                except OSError:
                    pass
        self._errors.close()

    def _send(self, message: tuple) -> None:
        try:
            pickle.dump(message, self._process.stdin, protocol=5)
            self._process.stdin.flush()
        except OSError as error:  # the worker is gone
            raise FigureWorkerError(self._why(error)) from None

    def _pass_on_stderr(self) -> None:
        self._errors.seek(self._errors_said)
        said = self._errors.read()
        self._errors_said += len(said)
        if said:
            sys.stderr.write(said.decode(errors="replace"))

    def _why(self, error: BaseException) -> str:
        """What the worker said on stderr before it stopped, or ``error``."""
        try:
            self._process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass
        self._errors.seek(0)
        said = self._errors.read().decode(errors="replace").strip()
        last = said.splitlines()[-1] if said else repr(error)
        status = self._process.poll()
        return f"the figure worker stopped (exit {status}): {last}"


def stand_in_logs(layout: RunFigureLayout) -> dict[str, np.ndarray]:
    """A run of ``layout``'s shape to warm the figure with: 10 s of slow
    sinusoids of a real run's sizes (so its ticks and labels are of the
    same kind)."""
    time = np.linspace(0.0, 10.0, 1001)
    n = layout.num_joints
    wave = np.sin(np.outer(np.arange(1, n + 1), time))
    logs = {
        "time": time,
        "q": 0.5 * wave,
        "v": 0.5 * wave,
        "q_d": 0.5 * wave + 1e-3,
        "v_d": 0.5 * wave,
    }
    if layout.has_nominal:
        logs["q_nominal"] = logs["q"] + 1e-4
        logs["v_nominal"] = logs["v"]
    if layout.has_tube:
        logs["deviation"] = 1e-3 * np.vstack([wave, wave])
        logs["tube_radius"] = 3.5 * np.exp(-time) + 0.05
    return logs


def _serve(requests: BinaryIO, answers: BinaryIO) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from drake_smpc.reporting import run_figure
    from drake_smpc.reporting.figure_layout import SAVE_DPI, save_figure

    figures: dict[Any, tuple] = {}
    while True:
        try:
            kind, body = pickle.load(requests)
        except EOFError:
            return
        if kind == "prepare":
            figure, axes = run_figure.run_figure_axes(body)
            logs = stand_in_logs(body)
            limits = np.full(body.num_joints, 2.0)
            labels = [f"joint {j + 1}" for j in range(body.num_joints)]
            run_figure.draw_run(figure, axes, logs, limits, limits, "", labels)
            # drawn at the saved resolution, not encoded (the PNG's part
            # is the same every time)
            figure.set_dpi(SAVE_DPI)
            FigureCanvasAgg(figure).draw()
            figures[body] = (figure, axes)
            continue
        try:
            logs, ranges, limit, title, labels, stem, formats, diverged = body
            layout = run_figure.RunFigureLayout.of(logs)
            if layout not in figures:  # not prepared: made now, kept
                figures[layout] = run_figure.run_figure_axes(layout)
            figure, axes = figures[layout]
            run_figure.draw_run(
                figure, axes, logs, ranges, limit, title, labels, diverged
            )
            answer = ("written", save_figure(figure, stem, formats))
        except Exception as error:  # noqa: BLE001 (the client reports it)
            answer = ("failed", f"{type(error).__name__}: {error}")
        pickle.dump(answer, answers, protocol=5)
        answers.flush()


def main() -> None:
    # A short-lived process of many small objects: the collector's
    # passes would be a third of the figure's drawing.
    gc.disable()
    os.nice(WORKER_NICENESS)
    try:
        _serve(sys.stdin.buffer, sys.stdout.buffer)
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group
        os._exit(130)
    # Nothing is left to flush or close: skip the interpreter's teardown of
    # matplotlib's objects, which the parent would wait for.
    os._exit(0)


if __name__ == "__main__":
    main()
