"""Figures of a run, in the style of the paper's Fig. 3.

Rows: joint position (actual, nominal, desired, limits), joint velocity
(with limits), tracking error e = q − q_d (with the ±0.01 rad band), and the
deviations |x_e1|, |x_e2| under the tube radius γ(t) (log scale).
One column per joint.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_smpc.metrics import SETTLING_TOLERANCE_RAD  # noqa: E402

ACTUAL_COLOR = "#1f5fa8"
NOMINAL_COLOR = "#e07b00"
DESIRED_COLOR = "#333333"
LIMIT_COLOR = "#c0392b"
TUBE_COLOR = "#9ecae1"
DEVIATION_FLOOR = 1e-5


def _limit_lines(axis, limit: float) -> None:
    for sign in (-1.0, 1.0):
        axis.axhline(sign * limit, color=LIMIT_COLOR, lw=0.8, ls="--")


def plot_run(
    logs: dict[str, np.ndarray],
    position_limit: np.ndarray,
    velocity_limit: np.ndarray,
    title: str,
    joint_labels: list[str],
    path_stem: Path,
) -> list[Path]:
    """Writes ``<path_stem>.png`` and ``.svg``; returns the paths."""
    time = logs["time"]
    n = logs["q"].shape[0]
    figure, axes = plt.subplots(
        5, n, figsize=(4.2 * n, 11.5), sharex=True, squeeze=False
    )
    for j in range(n):
        column = axes[:, j]
        axis = column[0]
        axis.plot(
            time,
            logs["q_d"][j],
            color=DESIRED_COLOR,
            lw=1.0,
            ls=":",
            label="desired $q_d$",
        )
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
        _limit_lines(axis, position_limit[j])
        axis.set_title(joint_labels[j])
        axis.set_ylabel("position [rad]")

        axis = column[1]
        axis.plot(time, logs["v_d"][j], color=DESIRED_COLOR, lw=1.0, ls=":")
        axis.plot(time, logs["v_nominal"][j], color=NOMINAL_COLOR, lw=1.2)
        axis.plot(time, logs["v"][j], color=ACTUAL_COLOR, lw=1.2)
        _limit_lines(axis, velocity_limit[j])
        axis.set_ylabel("velocity [rad/s]")

        axis = column[2]
        axis.plot(
            time,
            logs["q"][j] - logs["q_d"][j],
            color=ACTUAL_COLOR,
            lw=1.0,
            label="actual $q - q_d$",
        )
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
        )
        axis.set_ylim(-0.05, 0.05)
        axis.set_ylabel("tracking error [rad]")

        for row, (offset, unit) in enumerate(((0, "rad"), (n, "rad/s"))):
            axis = column[3 + row]
            gamma = logs["gamma"]
            # |x_e| against γ on a log scale shows both the tube and how far
            # inside it the deviation stays.
            axis.fill_between(
                time,
                DEVIATION_FLOOR,
                gamma,
                color=TUBE_COLOR,
                alpha=0.35,
                lw=0,
                label=r"tube $\gamma(t)$",
            )
            axis.plot(time, gamma, color=TUBE_COLOR, lw=1.0)
            magnitude = np.maximum(
                np.abs(logs["xe"][offset + j]), DEVIATION_FLOOR
            )
            name = r"$|x_{e1}|$" if row == 0 else r"$|x_{e2}|$"
            axis.semilogy(
                time, magnitude, color=ACTUAL_COLOR, lw=0.9, label=name
            )
            axis.set_ylim(DEVIATION_FLOOR, 10.0)
            axis.set_ylabel(f"deviation {name} [{unit}]")
        column[-1].set_xlabel("time [s]")
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[2, 0].legend(loc="best", fontsize=8)
    axes[3, 0].legend(loc="lower left", fontsize=8)
    for axis in axes.ravel():
        axis.grid(True, lw=0.3, alpha=0.6)
    figure.suptitle(title)
    figure.tight_layout()
    paths = []
    for suffix in (".png", ".svg"):
        path = path_stem.with_suffix(suffix)
        figure.savefig(path, dpi=110)
        paths.append(path)
    plt.close(figure)
    return paths
