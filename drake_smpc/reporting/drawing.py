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

from pydrake.systems.framework import Diagram

from drake_smpc.closed_loop.diagram import ClosedLoop
from drake_smpc.errors import ConfigError

DIAGRAMS_DIRECTORY = Path(__file__).resolve().parents[2] / "diagrams"
GRAPHVIZ_OPTIONS = {"plant/split": "I/O"}
_ID_PATTERN = re.compile(
    r"(?P<prefix>digraph _|clusters|cluster|\bs)(?P<id>\d+)"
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
    # Sort each run of consecutive edges on its own: an edge moved into
    # another subgraph would pull its nodes into that cluster.
    run: list[int] = []
    for row in [*range(len(lines)), len(lines)]:
        if row < len(lines) and " -> " in lines[row]:
            run.append(row)
            continue
        for target, line in zip(
            run, sorted(lines[i] for i in run), strict=True
        ):
            lines[target] = line
        run = []
    return "\n".join(lines)


def diagram_dot(
    closed_loop: ClosedLoop | Diagram,
    max_depth: int = 1,
    all_plant_ports: bool = False,
) -> str:
    """The block diagram of a closed loop, or of any Diagram (one built by
    hand), as DOT text: ``max_depth=1`` draws the controller as one block
    (reference → controller → arm → back), ``max_depth=2`` opens it
    (SM-ATMPC's MPC, HOFA model and auxiliary controller). A plant's
    unconnected ports (about 20 of its 34) are left out unless
    ``all_plant_ports``; its block says how many."""
    diagram = (
        closed_loop.diagram
        if isinstance(closed_loop, ClosedLoop)
        else closed_loop
    )
    dot = diagram.GetGraphvizString(
        max_depth=max_depth, options=GRAPHVIZ_OPTIONS
    )
    if not all_plant_ports:
        dot = hide_unconnected_split_ports(dot)
    return stable_dot(dot)


_SPLIT_NODE = re.compile(
    r"^(?P<node>s\d+(?:in|out)) \[shape=none, border=0, label=<\n"
    r"(?:(?!\n>\];).)*?\(split\).*?\n>\];$",
    re.DOTALL | re.MULTILINE,
)
_SPLIT_CELL = re.compile(
    r'<TD BORDER="1" STYLE="dotted" COLOR="cadetblue" ROWSPAN="\d+">\n'
    r'<FONT COLOR="cadetblue">\(split\)</FONT>\n</TD>\n'
)
_PORT_ROW = re.compile(r'<TR>\n<TD PORT="(?P<port>\w+)" [^\n]*</TD>\n</TR>\n')


def hide_unconnected_split_ports(dot: str) -> str:
    """Drops the rows of unconnected ports from the split (plant) blocks
    and notes their number there."""

    def prune(block: re.Match) -> str:
        node = block["node"]
        used = set(re.findall(rf"\b{node}:(\w+):", dot))
        text = _SPLIT_CELL.sub("", block[0]).replace('COLSPAN="2"', "")
        hidden = 0

        def keep(row: re.Match) -> str:
            nonlocal hidden
            if row["port"] in used:
                return row[0]
            hidden += 1
            return ""

        text = _PORT_ROW.sub(keep, text)
        note = (
            '<TR><TD BORDER="0"><FONT COLOR="cadetblue">(split; '
            f"{hidden} unconnected ports not drawn)</FONT></TD></TR>\n"
        )
        return text.replace("</TABLE>", note + "</TABLE>", 1)

    return _SPLIT_NODE.sub(prune, dot)


def render_svg(dot: str, path: Path) -> None:
    """Renders DOT text with graphviz's ``dot`` (Debian package graphviz)."""
    executable = shutil.which("dot")
    if executable is None:
        raise ConfigError(
            "graphviz's 'dot' is not installed (apt-get install graphviz)"
        )
    completed = subprocess.run(
        [executable, "-Tsvg", "-o", str(path)],
        input=dot,
        text=True,
        capture_output=True,
    )
    if completed.returncode != 0:
        raise ConfigError(f"dot failed: {completed.stderr.strip()}")
