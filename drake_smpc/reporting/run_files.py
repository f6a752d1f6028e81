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

from pathlib import Path
from typing import TYPE_CHECKING

from drake_smpc.io.files import write_json, write_log

if TYPE_CHECKING:
    from drake_smpc.closed_loop.simulation import SimulationResult


METRICS_FILE = "metrics.json"
LOG_FILE = "log.npz"
TIMING_FILE = "solver_timing.npz"
TRACKING_FIGURE = "tracking"
# What a run draws unless asked for more: the PNG. The SVG copy costs as
# much again (matplotlib draws the figure once per format).
RUN_FIGURE_FORMATS = ("png",)


def write_run(
    result: SimulationResult,
    out_dir: str | Path,
    title: str | None = None,
    figures: bool = True,
    figure_formats: tuple[str, ...] = RUN_FIGURE_FORMATS,
) -> list[Path]:
    """Writes one run's files into ``out_dir`` (created if needed) and
    returns their paths. ``title`` heads the tracking figure (default:
    "<controller>, scenario '<name>'"), written in ``figure_formats``
    (``("png", "svg")`` adds the vector copy); ``figures=False`` leaves it
    out. A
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
    from drake_smpc.reporting.plots import plot_run  # matplotlib: ~1 s

    constraints = result.closed_loop.constraints
    written += plot_run(
        result.logs,
        constraints.position_ranges(),
        constraints.velocity_limits(),
        title or f"{metrics['controller']}, scenario '{metrics['scenario']}'",
        driven_joint_labels(result.closed_loop.plant),
        out / TRACKING_FIGURE,
        figure_formats,
        diverged_at_s=metrics.get("diverged_at_s"),
    )
    return written
