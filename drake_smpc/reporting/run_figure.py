"""The run's tracking figure (the paper's Fig. 3): positions, velocities
and tracking errors and, for a tube controller, x_e1 and x_e2 inside
±γ(t), one column per joint.

Made in two steps, so that a figure can be made before its run ends and
drawn when it does (``reporting/figure_worker.py``, what ``drake-smpc
simulate`` uses): ``run_figure_axes`` makes the figure and its axes for a
``RunFigureLayout``, ``draw_run`` draws a run's logs on them (removing
an earlier drawing, so one figure serves several runs). ``plot_run`` does
both and saves the figure.

This module imports matplotlib and numpy and, of Drake, only what the
configuration imports, so that the figure worker starts fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from drake_smpc.closed_loop.metrics import SETTLING_TOLERANCE_RAD
from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.reporting.figure_layout import (
    DEVIATION_LINEAR_RANGE,
    FIGURE_FORMATS,
    lay_out_figure,
    remove_drawing,
    save_figure,
    subplots,
)
from drake_smpc.reporting.run_figure_layout import RunFigureLayout

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

ACTUAL_COLOR = "#1f5fa8"
NOMINAL_COLOR = "#e07b00"
DESIRED_COLOR = "#333333"
LIMIT_COLOR = "#c0392b"
TUBE_COLOR = "#9ecae1"
# the log axes of |q − q_d| stop here at most (plots.error_floor)
ERROR_FLOOR = 1e-5


def _limit_lines(axis, lower: float, upper: float) -> None:
    """Dashed lines at a range's finite ends (none for a continuous
    joint's position)."""
    for limit in (lower, upper):
        if np.isfinite(limit):
            axis.axhline(limit, color=LIMIT_COLOR, lw=0.8, ls="--")


def _plot_position(axis, logs, j, ranges: PositionRanges, has_nominal) -> None:
    time = logs["time"]
    axis.plot(
        time,
        logs["q_d"][j],
        color=DESIRED_COLOR,
        lw=1.0,
        ls=":",
        label="desired $q_d$",
    )
    if has_nominal:
        axis.plot(
            time,
            logs["q_nominal"][j],
            color=NOMINAL_COLOR,
            lw=1.2,
            label=r"nominal $\bar q$",
        )
    axis.plot(
        time, logs["q"][j], color=ACTUAL_COLOR, lw=1.2, label="actual $q$"
    )
    _limit_lines(axis, ranges.lower[j], ranges.upper[j])
    axis.set_ylabel("position [rad]")


def _plot_velocity(axis, logs, j, limit, has_nominal) -> None:
    time = logs["time"]
    axis.plot(time, logs["v_d"][j], color=DESIRED_COLOR, lw=1.0, ls=":")
    if has_nominal:
        axis.plot(time, logs["v_nominal"][j], color=NOMINAL_COLOR, lw=1.2)
    axis.plot(time, logs["v"][j], color=ACTUAL_COLOR, lw=1.2)
    _limit_lines(axis, -limit, limit)
    axis.set_ylabel("velocity [rad/s]")


def draw_error_panel(
    axis: Axes, logs: dict[str, np.ndarray], j: int, has_nominal: bool
) -> None:
    """q − q_d of joint ``j`` (and the nominal's, ``has_nominal``) with the
    settling band, on a symmetric-log axis."""
    time = logs["time"]
    axis.plot(
        time,
        logs["q"][j] - logs["q_d"][j],
        color=ACTUAL_COLOR,
        lw=1.0,
        label="actual $q - q_d$",
    )
    if has_nominal:
        axis.plot(
            time,
            logs["q_nominal"][j] - logs["q_d"][j],
            color=NOMINAL_COLOR,
            lw=1.0,
            label=r"nominal $\bar q - q_d$",
        )
    axis.axhspan(
        -SETTLING_TOLERANCE_RAD,
        SETTLING_TOLERANCE_RAD,
        color="#cccccc",
        alpha=0.5,
        lw=0,
        label=f"±{SETTLING_TOLERANCE_RAD:g} rad",
    )
    # Symmetric-log: the start's 0.1 rad and a steady 1e-5 rad both show.
    error = np.abs(logs["q"][j] - logs["q_d"][j])
    finite = error[np.isfinite(error)]
    small = steady_error(error)
    threshold = 10.0 ** np.floor(np.log10(small)) if small > 0.0 else 1e-4
    threshold = float(np.clip(threshold, 1e-8, SETTLING_TOLERANCE_RAD))
    top = max(float(finite.max()) if finite.size else 0.0, 0.05)
    axis.set_yscale("symlog", linthresh=threshold)
    axis.set_ylim(-1.5 * top, 1.5 * top)
    axis.set_ylabel("error [rad], symlog")


def draw_deviation_panel(
    axis: Axes, logs: dict[str, np.ndarray], row: int, index: int, unit: str
) -> None:
    """x_e with the tube ±γ(t) shaded around it, on a symmetric-log scale
    (linear within ±DEVIATION_LINEAR_RANGE), so that both the 3.5-wide tube
    and millimetre deviations are visible."""
    time, gamma = logs["time"], logs["tube_radius"]
    axis.fill_between(
        time,
        -gamma,
        gamma,
        color=TUBE_COLOR,
        alpha=0.35,
        lw=0,
        label=r"tube $\pm\gamma(t)$",
    )
    for sign in (-1.0, 1.0):
        axis.plot(time, sign * gamma, color=TUBE_COLOR, lw=1.0)
    name = r"$x_{e1}$" if row == 0 else r"$x_{e2}$"
    deviation = logs["deviation"][index]
    axis.plot(time, deviation, color=ACTUAL_COLOR, lw=0.9, label=name)
    axis.set_yscale("symlog", linthresh=DEVIATION_LINEAR_RANGE)
    axis.set_ylim(-5.0, 5.0)
    axis.set_ylabel(f"deviation {name} [{unit}], symlog")


def run_figure_axes(layout: RunFigureLayout) -> tuple[Figure, np.ndarray]:
    """(figure, axes[row, joint]) of a run's figure, nothing drawn."""
    n = layout.num_joints
    return subplots(
        layout.rows,
        n,
        figsize=(4.2 * n, 2.3 * layout.rows),
        sharex=True,
        squeeze=False,
    )


def draw_run(
    figure: Figure,
    axes: np.ndarray,
    logs: dict[str, np.ndarray],
    position_ranges: PositionRanges | np.ndarray,
    velocity_limit: np.ndarray,
    title: str,
    joint_labels: list[str],
    diverged_at_s: float | None = None,
) -> None:
    """Draws ``logs`` on ``axes`` (of ``run_figure_axes`` for
    ``RunFigureLayout.of(logs)``), replacing what they showed. A run that
    diverged (``diverged_at_s``) gets a dotted red line there on every
    panel and says so in its title."""
    layout = RunFigureLayout.of(logs)
    if np.shape(axes) != (layout.rows, layout.num_joints):
        raise ValueError(
            f"a run figure for {layout} needs axes of shape "
            f"({layout.rows}, {layout.num_joints}), got {np.shape(axes)}"
        )
    remove_drawing(axes)
    ranges = PositionRanges.of(position_ranges)
    n, has_nominal = layout.num_joints, layout.has_nominal
    for j in range(n):
        column = axes[:, j]
        _plot_position(column[0], logs, j, ranges, has_nominal)
        column[0].set_title(joint_labels[j])
        _plot_velocity(column[1], logs, j, velocity_limit[j], has_nominal)
        draw_error_panel(column[2], logs, j, has_nominal)
        if layout.has_tube:
            draw_deviation_panel(column[3], logs, 0, j, "rad")
            draw_deviation_panel(column[4], logs, 1, n + j, "rad/s")
        column[-1].set_xlabel("time [s]")
    if diverged_at_s is not None:
        for axis in axes.flat:
            axis.axvline(diverged_at_s, **DIVERGED_LINE)
        axes[0, 0].plot([], [], **DIVERGED_LINE, label="diverged")
        title += f" — DIVERGED at {diverged_at_s:.2f} s"
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[2, 0].legend(loc="best", fontsize=8)
    if layout.has_tube:
        axes[3, 0].legend(loc="lower right", fontsize=8)
    lay_out_figure(figure, axes, title)


def plot_run(
    logs: dict[str, np.ndarray],
    position_ranges: PositionRanges | np.ndarray,
    velocity_limit: np.ndarray,
    title: str,
    joint_labels: list[str],
    path_stem: Path,
    formats: tuple[str, ...] = FIGURE_FORMATS,
    diverged_at_s: float | None = None,
) -> list[Path]:
    """A run's figure (``draw_run`` on a new ``run_figure_axes``), written
    in ``formats`` (``RUN_FIGURE_FORMATS`` is what a run writes)."""
    figure, axes = run_figure_axes(RunFigureLayout.of(logs))
    draw_run(
        figure,
        axes,
        logs,
        position_ranges,
        velocity_limit,
        title,
        joint_labels,
        diverged_at_s,
    )
    return save_figure(figure, path_stem, formats)


# Where a diverged run stopped.
DIVERGED_LINE = {"color": "#c00000", "ls": ":", "lw": 1.2}


def steady_error(error: np.ndarray) -> float:
    """The median of one joint's finite |q − q_d| samples over the second
    half of the run (0 without samples): the steady error the error axes
    are scaled around."""
    finite = error[np.isfinite(error)]
    steady = finite[finite.size // 2 :]
    return float(np.median(steady)) if steady.size else 0.0
