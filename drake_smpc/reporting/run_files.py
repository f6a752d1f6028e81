"""Run files: what a run leaves on disk, written the same way everywhere.

``write_run(result, out_dir)`` writes one simulation's ``metrics.json``,
``log.npz`` (deterministic signals), ``solver_timing.npz`` (wall-clock
solve times, only for controllers with an MPC) and ``tracking.png`` (the
paper's Fig. 3; ``tracking.svg`` too on request). The CLI's ``simulate``
calls it, ``compare`` for every run (``DIR/runs/<scenario>/<controller>/``,
without figures); Python users call it on the ``SimulationResult`` that
``simulate`` returns.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from drake_smpc.errors import DrakeSmpcWarning
from drake_smpc.io.files import write_json, write_log

if TYPE_CHECKING:
    from drake_smpc.closed_loop.diagram import ClosedLoop
    from drake_smpc.closed_loop.simulation import SimulationResult
    from drake_smpc.reporting.figure_worker import RunFigureWorker
    from drake_smpc.reporting.run_figure_layout import RunFigureLayout


METRICS_FILE = "metrics.json"
LOG_FILE = "log.npz"
TIMING_FILE = "solver_timing.npz"
TRACKING_FIGURE = "tracking"
# What a run draws unless asked for more: the PNG. The SVG copy costs as
# much again (matplotlib draws the figure once per format).
RUN_FIGURE_FORMATS = ("png",)


def run_figure_layout(closed_loop: ClosedLoop) -> RunFigureLayout:
    """The layout of ``closed_loop``'s tracking figure, known before it
    runs: one column per actuated joint, the nominal and tube rows if it
    logs them."""
    from drake_smpc.reporting.run_figure_layout import RunFigureLayout

    loggers = closed_loop.loggers
    return RunFigureLayout(
        num_joints=loggers["actuation"].get_input_port().size(),
        has_nominal="nominal_state" in loggers,
        has_tube="deviation" in loggers,
    )


def write_run(
    result: SimulationResult,
    out_dir: str | Path,
    title: str | None = None,
    figures: bool = True,
    figure_formats: tuple[str, ...] = RUN_FIGURE_FORMATS,
    figure_worker: RunFigureWorker | None = None,
) -> list[Path]:
    """Writes one run's files into ``out_dir`` (created if needed) and
    returns their paths. ``title`` heads the tracking figure (default:
    "<controller>, scenario '<name>'"), written in ``figure_formats``
    (``("png", "svg")`` adds the vector copy); ``figures=False`` leaves it
    out. With ``figure_worker`` (``reporting/figure_worker.py``) the figure
    is drawn there; if the worker fails, here, with a warning. A
    ``solver_timing.npz`` left by an earlier run in the same folder is
    removed when this run has none."""
    from drake_smpc.closed_loop.logs import split_timing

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
    for kind in ("png", "svg"):  # an earlier run's figure would mislead
        if not figures or kind not in figure_formats:
            (out / TRACKING_FIGURE).with_suffix(f".{kind}").unlink(
                missing_ok=True
            )
    if not figures:
        return written
    from drake_smpc.arm.plant import driven_joint_labels

    constraints = result.closed_loop.constraints
    arguments = (
        result.logs,
        constraints.position_ranges(),
        constraints.velocity_limits(),
        title or f"{metrics['controller']}, scenario '{metrics['scenario']}'",
        driven_joint_labels(result.closed_loop.plant),
        out / TRACKING_FIGURE,
        figure_formats,
        metrics.get("diverged_at_s"),
    )
    if figure_worker is not None:
        from drake_smpc.reporting.figure_worker import FigureWorkerError

        try:
            return written + figure_worker.draw(*arguments)
        except FigureWorkerError as error:
            warnings.warn(
                f"{error}; drawing the figure in this process instead",
                DrakeSmpcWarning,
                stacklevel=2,
            )
    from drake_smpc.reporting.run_figure import plot_run  # matplotlib

    return written + plot_run(*arguments)
