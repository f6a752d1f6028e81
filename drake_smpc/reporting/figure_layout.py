"""How every figure is laid out and saved: matplotlib ``Figure`` objects
(never pyplot's state), fixed margins in place of a layout solver, a few
ticks per axis, and atomic PNG / SVG files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import (
    FixedLocator,
    FuncFormatter,
    MaxNLocator,
    NullLocator,
)

from drake_smpc.io.files import write_atomically


def subplots(rows: int, columns: int, **options):
    """(figure, axes) like ``pyplot.subplots``, without pyplot's state."""
    figsize = options.pop("figsize")
    figure = Figure(figsize=figsize)
    return figure, figure.subplots(rows, columns, **options)


FIGURE_FORMATS = ("png", "svg")
# the figures' resolution [dots per inch]
SAVE_DPI = 110


def save_figure(
    figure, path_stem: Path, formats: tuple[str, ...] = FIGURE_FORMATS
) -> list[Path]:
    """The figure in each of ``formats`` (PNG and SVG by default), each
    written to a temporary name and renamed (an interrupted run never
    leaves a half-written figure)."""
    paths = []
    for kind in formats:
        path = path_stem.with_suffix(f".{kind}")
        write_atomically(
            path,
            lambda temporary, kind=kind: figure.savefig(
                temporary, dpi=SAVE_DPI, format=kind
            ),
        )
        paths.append(path)
    return paths


# The margins every figure gets [in]: room for the y labels and tick
# labels on the left, the x labels below, the title above, and between
# the axes for their titles and labels. Fixed, so that no layout solver
# draws the figure once more before it is saved (tight_layout did: 40 %
# of a tracking figure's time).
MARGINS_IN = {
    "left": 0.85,
    "right": 0.2,
    "bottom": 0.55,
    "top": 0.8,
    "between_columns": 1.0,
    "between_rows": 0.4,
}


def _fixed_layout(figure, axes, **margins_in: float) -> None:
    """``subplots_adjust`` with ``MARGINS_IN`` (``margins_in`` overriding
    some) for the axes' grid."""
    rows, columns = np.atleast_2d(axes).shape
    width, height = figure.get_size_inches()
    margins = MARGINS_IN | margins_in
    inner_width = width - margins["left"] - margins["right"]
    inner_height = height - margins["bottom"] - margins["top"]
    axis_width = (
        inner_width - (columns - 1) * margins["between_columns"]
    ) / columns
    axis_height = (inner_height - (rows - 1) * margins["between_rows"]) / rows
    figure.subplots_adjust(
        left=margins["left"] / width,
        right=1.0 - margins["right"] / width,
        bottom=margins["bottom"] / height,
        top=1.0 - margins["top"] / height,
        wspace=margins["between_columns"] / axis_width,
        hspace=margins["between_rows"] / axis_height,
    )


# Ticks cost more than data here: matplotlib makes each tick of each axis
# a set of artists (two marks, a grid line, two labels), and drawing them
# was over half of a tracking figure's time. So every axis gets a few major
# ticks and no minor ones; a symmetric-log axis ticks its decades with
# plain labels (its default labels are mathtext, typeset one by one).
TIME_TICKS = 5
VALUE_TICKS = 4
# the symmetric-log axes are linear within ±DEVIATION_LINEAR_RANGE
DEVIATION_LINEAR_RANGE = 1e-2
SYMLOG_TICKS = (-1.0, -DEVIATION_LINEAR_RANGE, 0.0, DEVIATION_LINEAR_RANGE, 1.0)


def symlog_ticks(axis) -> list[float]:
    """0, ± the linear range and ± at most two decades up to the axis'
    top, for a symmetric-log axis (``SYMLOG_TICKS`` for the deviation
    plots' ±5 axis linear within ±1e-2)."""
    linear = axis.yaxis.get_transform().linthresh
    top = max(abs(limit) for limit in axis.get_ylim())
    low, high = np.log10(linear), np.floor(np.log10(top))
    decades = [low] if high <= low else [low, high]
    if high - low >= 4:
        decades.insert(1, np.round(0.5 * (low + high)))
    positive = [float(10.0**decade) for decade in decades]
    return [-v for v in reversed(positive)] + [0.0] + positive


def _plain_number(value: float, _position=None) -> str:
    return f"{value:g}"


def _few_ticks(axis) -> None:
    """A handful of major ticks, no minor ones (see TIME_TICKS)."""
    axis.xaxis.set_major_locator(MaxNLocator(TIME_TICKS))
    axis.xaxis.set_minor_locator(NullLocator())
    if axis.get_yscale() == "symlog":
        axis.yaxis.set_major_locator(FixedLocator(symlog_ticks(axis)))
        axis.yaxis.set_major_formatter(FuncFormatter(_plain_number))
    elif axis.get_yscale() == "linear":
        axis.yaxis.set_major_locator(MaxNLocator(VALUE_TICKS))
    axis.yaxis.set_minor_locator(NullLocator())


def lay_out_figure(
    figure,
    axes,
    title: str,
    time_axes: bool = True,
    **margins_in: float,
) -> None:
    """Grid on every axis (with few ticks if they are ``time_axes``), the
    title and the fixed margins."""
    for axis in np.ravel(axes):
        axis.grid(True, lw=0.3, alpha=0.6)
        if time_axes:
            _few_ticks(axis)
    figure.suptitle(title)
    _fixed_layout(figure, axes, **margins_in)


def finish_figure(
    figure,
    axes,
    title: str,
    path_stem: Path,
    formats: tuple[str, ...] = FIGURE_FORMATS,
    time_axes: bool = True,
    **margins_in: float,
) -> list[Path]:
    """``lay_out_figure``, then saved in ``formats``."""
    lay_out_figure(figure, axes, title, time_axes, **margins_in)
    return save_figure(figure, path_stem, formats)


def remove_drawing(axes) -> None:
    """Removes what was drawn on ``axes`` (lines, spans, fills, texts,
    images, containers, legends) and forgets its data limits, keeping the
    axes themselves with their ticks, so that the next drawing lays them
    out as a fresh figure would. Making axes costs more than drawing on
    them (their ticks are artists), which is why a figure drawn once to
    warm up (``reporting/figure_worker.py``) keeps them."""
    for axis in np.ravel(axes):
        for container in list(axis.containers):  # bars, error bars, stems
            container.remove()
        for artist in (
            *axis.lines, *axis.collections, *axis.patches, *axis.texts,
            *axis.images, *axis.artists,
        ):  # fmt: skip
            artist.remove()
        if axis.legend_ is not None:
            axis.legend_.remove()
        axis.ignore_existing_data_limits = True
        axis.set_autoscale_on(True)
