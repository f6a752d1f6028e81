"""How figures draw each controller: its label and one colour in every
figure.

A built-in controller's colour is this module's ``BUILT_IN_COLORS``; a
registered one keeps the ``color`` (and ``label``) it was registered with,
or takes one of ``OTHER_COLORS`` by its place among the controllers known.
"""

from __future__ import annotations

from drake_smpc.closed_loop.registry import controller_entries

BUILT_IN_COLORS = {
    "sm-atmpc": "#1f5fa8",
    "pd": "#7f7f7f",
    "annc": "#2ca02c",
    "cmpc": "#d62728",
    "cmpc-2": "#ff7f0e",
    "cmpc-3": "#9467bd",
    "computed-torque": "#8c564b",
}
OTHER_COLORS = ("#17becf", "#bcbd22", "#e377c2", "#393b79")


def controller_style(name: str) -> tuple[str, str]:
    """(label, colour) of the controller ``name`` in figures: the
    built-ins' of ``BUILT_IN_COLORS``, a registered entry's own; a name
    without either takes one of ``OTHER_COLORS`` by its place among the
    names known."""
    entries = controller_entries()
    entry = entries.get(name)
    label = entry.figure_label if entry is not None else name
    color = BUILT_IN_COLORS.get(name) or (entry.color if entry else "")
    if color:
        return label, color
    others = [
        other
        for other, known in entries.items()
        if not (BUILT_IN_COLORS.get(other) or known.color)
    ]
    if name not in others:
        others.append(name)
    return label, OTHER_COLORS[others.index(name) % len(OTHER_COLORS)]


def controller_color(name: str) -> str:
    """The controller's colour in every figure."""
    return controller_style(name)[1]


def controller_label(name: str) -> str:
    """How figures name the controller (its registry entry's label)."""
    return controller_style(name)[0]
