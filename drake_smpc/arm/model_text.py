"""Line-preserving edits of a model file's XML text, and Drake's parser
warnings told against the user's file.

The loader sometimes parses a model from a rewritten text (meshes Drake
cannot use dropped, relative mesh paths made absolute, masses scaled).
Drake's parser then names ``<literal-string>.urdf`` and the line in that
text. Every edit here keeps each element on its original line (a dropped
element leaves its newlines, a rewritten tag is padded to its original
line count), so a warning's line is the user's line, and
``parser_warnings_named`` puts the user's path in front of it: each kind
of warning once per file, with the lines it occurs on.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import re
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat
from xml.sax.saxutils import escape as xml_escape

from drake_smpc.errors import ConfigError, warn

# How Drake's parser names a model parsed from a string.
LITERAL_SOURCE = re.compile(r"^<literal-string>\.(urdf|sdf|xml)")
WARNING_LINE = re.compile(
    r"^(?P<source>\S+?):(?P<line>\d+): warning: (?P<what>.*)$"
)


@dataclass
class Element:
    """One element of the text: its tag, attributes, the byte span of its
    start tag and of the whole element, and its text (the character data
    directly inside it)."""

    tag: str
    attributes: dict[str, str]
    start: int
    start_tag_end: int
    end: int = -1
    text: str = ""
    children: list[Element] = field(default_factory=list)


def elements(data: bytes, path: Path) -> list[Element]:
    """Every element of ``data`` in document order (ConfigError naming
    ``path`` for text that is not XML)."""
    parser = expat.ParserCreate()
    found: list[Element] = []
    stack: list[Element] = []

    def start(tag, attributes) -> None:
        index = parser.CurrentByteIndex
        element = Element(tag, attributes, index, _tag_end(data, index))
        if stack:
            stack[-1].children.append(element)
        stack.append(element)
        found.append(element)

    def characters(text) -> None:
        if stack:
            stack[-1].text += text

    def end(tag) -> None:
        element = stack.pop()
        if data[: element.start_tag_end].endswith(b"/>"):  # no end tag
            element.end = element.start_tag_end
        else:
            element.end = _tag_end(data, parser.CurrentByteIndex)

    parser.StartElementHandler = start
    parser.CharacterDataHandler = characters
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as error:
        raise ConfigError(f"{path}: not valid XML: {error}") from None
    return found


def _tag_end(data: bytes, index: int) -> int:
    """The byte after the tag that starts at ``index`` (a ``>`` inside a
    quoted attribute value does not end it)."""
    quote = None
    for position in range(index, len(data)):
        byte = data[position : position + 1]
        if quote is not None:
            quote = None if byte == quote else quote
        elif byte in (b'"', b"'"):
            quote = byte
        elif byte == b">":
            return position + 1
    return len(data)


def decoded(data: bytes, path: Path) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"{path}: not UTF-8 text ({error.reason})") from None


def edited(data: bytes, edits: list[tuple[int, int, bytes]]) -> bytes:
    """``data`` with each span [start, end) replaced, padded with the
    newlines it held so that every later line keeps its number."""
    pieces, position = [], 0
    for start, end, replacement in sorted(edits):
        pieces += [data[position:start], replacement]
        missing = data.count(b"\n", start, end) - replacement.count(b"\n")
        pieces.append(b"\n" * max(missing, 0))
        position = end
    pieces.append(data[position:])
    return b"".join(pieces)


def start_tag(element: Element, data: bytes, attributes: dict) -> bytes:
    """``element``'s start tag written with ``attributes``."""
    closing = b"/>" if data[: element.start_tag_end].endswith(b"/>") else b">"
    written = "".join(
        f' {key}="{escaped(str(value))}"' for key, value in attributes.items()
    )
    return f"<{element.tag}{written}".encode() + closing


def escaped(value: str) -> str:
    """``value`` as XML writes it in a double-quoted attribute or text."""
    return xml_escape(value, {'"': "&quot;"})


@contextlib.contextmanager
def parser_warnings_named(path: Path):
    """Collects the warnings Drake's parser logs while the block runs and
    reports them against ``path``: one line per kind of warning, with the
    lines it occurs on, once per file and process."""
    logger = logging.getLogger("drake")
    collected: list[tuple[int, str]] = []

    def keep(record: logging.LogRecord) -> bool:
        match = WARNING_LINE.match(record.getMessage())
        if match is None or record.levelno != logging.WARNING:
            return True
        source = match["source"]
        if not (LITERAL_SOURCE.match(source) or source == str(path)):
            return True
        collected.append((int(match["line"]), match["what"]))
        return False

    logger.addFilter(keep)
    try:
        yield
    finally:
        logger.removeFilter(keep)
        kinds: dict[str, list[int]] = {}
        for line, what in collected:
            kinds.setdefault(what, []).append(line)
        for what, lines in kinds.items():
            _report(str(path), what, tuple(lines))


@functools.lru_cache(maxsize=256)
def _report(path: str, what: str, lines: tuple[int, ...]) -> None:
    where = f"line {lines[0]}" if len(lines) == 1 else (
        f"{len(lines)} lines: " + ", ".join(map(str, lines))
    )
    warn(f"{path} ({where}): {what}")
