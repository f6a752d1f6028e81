"""Block diagrams of the closed loops, as graphviz DOT and SVG.

The DOT text comes from Drake's ``GetGraphvizString`` with the plant split
into its input and output halves (so the feedback loop reads left to right
without a long back edge). Drake numbers the nodes by process-wide system
ids; ``stable_dot`` renumbers them in order of appearance (and sorts the
edges), so the text
depends only on the diagram and the committed ``diagrams/`` can be checked
for staleness.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from drake_smpc.diagram import ClosedLoop

DIAGRAMS_DIRECTORY = Path(__file__).resolve().parent.parent / "diagrams"
GRAPHVIZ_OPTIONS = {"plant/split": "I/O"}
_ID_PATTERN = re.compile(
    r"(?P<prefix>digraph _|cluster|\bs)(?P<id>\d+)"
    r"(?P<suffix>diagram\b|subsystems\b|in\b|out\b|\b)"
)


def stable_dot(dot: str) -> str:
    """Renumbers Drake's system ids in order of first appearance and sorts
    the edges (Drake emits them in an address-dependent order)."""
    numbers: dict[str, int] = {}

    def renumber(match: re.Match) -> str:
        number = numbers.setdefault(match["id"], len(numbers))
        return f"{match['prefix']}{number}{match['suffix']}"

    lines = _ID_PATTERN.sub(renumber, dot).split("\n")
    edge_rows = [i for i, line in enumerate(lines) if " -> " in line]
    for row, line in zip(
        edge_rows, sorted(lines[i] for i in edge_rows), strict=True
    ):
        lines[row] = line
    return "\n".join(lines)


def diagram_dot(closed_loop: ClosedLoop) -> str:
    """The closed loop's block diagram as DOT text (top level only)."""
    return stable_dot(
        closed_loop.diagram.GetGraphvizString(
            max_depth=1, options=GRAPHVIZ_OPTIONS
        )
    )


def render_svg(dot: str, path: Path) -> None:
    """Renders DOT text with graphviz's ``dot`` (Debian package graphviz)."""
    executable = shutil.which("dot")
    if executable is None:
        raise ValueError(
            "graphviz's 'dot' is not installed (apt-get install graphviz)"
        )
    completed = subprocess.run(
        [executable, "-Tsvg", "-o", str(path)],
        input=dot,
        text=True,
        capture_output=True,
    )
    if completed.returncode != 0:
        raise ValueError(f"dot failed: {completed.stderr.strip()}")
