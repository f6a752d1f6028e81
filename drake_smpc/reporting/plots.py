"""Figures of a comparison (Fig. 5–9) and of a sweep; a run's own figure
(Fig. 3, ``plot_run``) is ``reporting/run_figure.py``.

Every figure is written as PNG and SVG. Each controller keeps one colour
in every figure (``reporting.styles``). Figures are
``matplotlib.figure.Figure`` objects, not pyplot's: nothing here chooses or
changes the user's backend (a notebook keeps its own).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_smpc.closed_loop.metrics import SETTLING_TOLERANCE_RAD
from drake_smpc.reporting.figure_layout import finish_figure, subplots
from drake_smpc.reporting.run_figure import (
    ACTUAL_COLOR,
    DESIRED_COLOR,
    ERROR_FLOOR,
    draw_deviation_panel,
    draw_error_panel,
    plot_run,
    steady_error,
)
from drake_smpc.reporting.styles import controller_color, controller_label

__all__ = [
    "error_floor",
    "plot_errors",
    "plot_robustness",
    "plot_run",
    "plot_sweep_distributions",
    "plot_torques",
    "steady_error",
]


def _diverged_label(name: str, diverged: dict[str, float]) -> str:
    label = controller_label(name)
    if name in diverged:
        label += f" (diverged at {diverged[name]:.2f} s)"
    return label


def _mark_end(axis, name, time, values, diverged: dict[str, float]) -> None:
    """An × where a diverged run's curve ends."""
    if name in diverged and len(time):
        axis.plot(time[-1], values[-1], "x", color=controller_color(name), ms=8)


def plot_errors(
    runs: dict[str, dict[str, np.ndarray]],
    title: str,
    joint_labels: list[str],
    path_stem: Path,
    diverged: dict[str, float] | None = None,
) -> list[Path]:
    """|q − q_d| of several controllers, per joint, on a log scale; a run
    in ``diverged`` (name → time) ends in an × and says so."""
    diverged = diverged or {}
    n = len(joint_labels)
    figure, axes = subplots(
        1, n, figsize=(4.6 * n + LEGEND_WIDTH_IN, 3.8), sharey=True,
        squeeze=False,
    )  # fmt: skip
    floor = error_floor(runs)
    for j, axis in enumerate(axes[0]):
        for name, logs in runs.items():
            error = np.maximum(np.abs(logs["q"][j] - logs["q_d"][j]), floor)
            axis.semilogy(
                logs["time"],
                error,
                color=controller_color(name),
                lw=1.0,
                label=_diverged_label(name, diverged),
            )
            _mark_end(axis, name, logs["time"], error, diverged)
        axis.axhline(
            SETTLING_TOLERANCE_RAD,
            color="#555555",
            lw=0.8,
            ls="--",
            label=f"settling band {SETTLING_TOLERANCE_RAD:g} rad",
        )
        axis.set_title(joint_labels[j])
        axis.set_xlabel("time [s]")
        axis.set_ylim(floor, 1.0)
    axes[0, 0].set_ylabel(r"tracking error $|q - q_d|$ [rad]")
    # Beside the axes, where it covers no curve.
    axes[0, -1].legend(
        loc="upper left", bbox_to_anchor=(1.03, 1.0), fontsize=8, frameon=False
    )
    return finish_figure(
        figure, axes, title, path_stem, right=LEGEND_WIDTH_IN + 0.2
    )


# Room beside the last axes for a figure's legend [in].
LEGEND_WIDTH_IN = 1.9


def error_floor(runs: dict[str, dict[str, np.ndarray]]) -> float:
    """The log axis' floor for |q − q_d|: a decade below the smallest
    steady error of any run (the median over the run's second half, per
    joint), so that the best controller's error is drawn, not the axis;
    ERROR_FLOOR at most, 1e-9 at least."""
    positive = [
        value
        for logs in runs.values()
        for error in np.abs(logs["q"] - logs["q_d"])
        if (value := steady_error(error)) > 0.0
    ]
    if not positive:
        return ERROR_FLOOR
    floor = 10.0 ** (np.floor(np.log10(min(positive))) - 1.0)
    return float(np.clip(floor, 1e-9, ERROR_FLOOR))


def plot_torques(
    runs: dict[str, dict[str, np.ndarray]],
    title: str,
    joint_labels: list[str],
    path_stem: Path,
    diverged: dict[str, float] | None = None,
) -> list[Path]:
    """Controller torques of several controllers, per joint, with the
    reference above them (to show where it changes); a run in
    ``diverged`` ends in an ×."""
    diverged = diverged or {}
    n = len(joint_labels)
    figure, axes = subplots(
        2,
        n,
        figsize=(4.6 * n, 5.6),
        sharex=True,
        squeeze=False,
        gridspec_kw={"height_ratios": [1, 2]},
    )
    first = next(iter(runs.values()))
    for j in range(n):
        axes[0, j].plot(
            first["time"], first["q_d"][j], color=DESIRED_COLOR, lw=1.0
        )
        axes[0, j].set_title(joint_labels[j])
        for name, logs in runs.items():
            axes[1, j].plot(
                logs["time"],
                logs["actuation"][j],
                color=controller_color(name),
                lw=0.9,
                label=_diverged_label(name, diverged),
            )
            torque = logs["actuation"][j]
            _mark_end(axes[1, j], name, logs["time"], torque, diverged)
        axes[1, j].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("reference $q_d$ [rad]")
    axes[1, 0].set_ylabel(r"controller torque $\tau$ [N·m]")
    axes[1, -1].legend(loc="upper right", fontsize=8)
    return finish_figure(figure, axes, title, path_stem)


def plot_robustness(
    logs: dict[str, np.ndarray],
    title: str,
    joint_labels: list[str],
    path_stem: Path,
) -> list[Path]:
    """One run under a disturbance: tracking error, x_e1 in ±γ, torque."""
    n = len(joint_labels)
    figure, axes = subplots(
        3, n, figsize=(4.6 * n, 7.5), sharex=True, squeeze=False
    )
    for j in range(n):
        has_nominal = "q_nominal" in logs
        draw_error_panel(axes[0, j], logs, j, has_nominal)
        axes[0, j].set_title(joint_labels[j])
        draw_deviation_panel(axes[1, j], logs, 0, j, "rad")
        axes[2, j].plot(
            logs["time"], logs["actuation"][j], color=ACTUAL_COLOR, lw=0.7
        )
        axes[2, j].set_ylabel(r"torque $\tau$ [N·m]")
        axes[2, j].set_xlabel("time [s]")
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[1, 0].legend(loc="lower right", fontsize=8)
    return finish_figure(figure, axes, title, path_stem)


def plot_sweep_distributions(
    summary_runs: dict[str, dict[str, list[float]]],
    title: str,
    path_stem: Path,
) -> list[Path]:
    """Box plots per controller of the worst joint's settling time and
    steady RMSE over the sweep's runs (each run a dot)."""
    names = list(summary_runs)
    figure, axes = subplots(1, 2, figsize=(11.0, 4.2))
    for axis, key, label, log in (
        (axes[0], "settling_time_s", "settling time (worst joint) [s]", False),
        (
            axes[1],
            "rmse_steady_rad",
            "steady RMSE t ≥ 2 s (worst joint) [rad]",
            True,
        ),
    ):
        data = [
            [value for value in summary_runs[name][key] if value is not None]
            for name in names
        ]
        boxes = axis.boxplot(
            data,
            tick_labels=[controller_label(name) for name in names],
            patch_artist=True,
            showfliers=False,
        )
        for patch, name in zip(boxes["boxes"], names, strict=True):
            patch.set_facecolor(controller_color(name))
            patch.set_alpha(0.35)
        generator = np.random.default_rng(0)
        for position, (name, values) in enumerate(
            zip(names, data, strict=True), start=1
        ):
            jitter = generator.uniform(-0.12, 0.12, len(values))
            axis.scatter(
                position + jitter,
                values,
                s=8,
                color=controller_color(name),
                zorder=3,
            )
        if key == "settling_time_s":
            axis.axhline(2.0, color="#555555", lw=0.8, ls="--")
        if not any(data):
            axis.text(
                0.5,
                0.5,
                "no run has samples at t ≥ 2 s",
                transform=axis.transAxes,
                ha="center",
                color="#555555",
            )
        elif log and any(v > 0 for values in data for v in values):
            axis.set_yscale("log")
        axis.set_ylabel(label)
        axis.tick_params(axis="x", rotation=30)
        for tick in axis.get_xticklabels():
            tick.set_horizontalalignment("right")
    # Room for the rotated controller names below the axes.
    return finish_figure(
        figure,
        axes,
        title,
        path_stem,
        time_axes=False,
        bottom=1.15,
        left=1.0,
    )
