"""The Meshcat recording of a run, saved as one standalone HTML file that plays
offline (Drake's ``Meshcat.StaticHtml`` inlines the viewer).
"""

from __future__ import annotations

from pathlib import Path

from pydrake.geometry import (
    Meshcat,
)

from drake_smpc.io.files import write_text


def write_static_html(meshcat: Meshcat, path: Path) -> None:
    """Publishes the recording and writes the standalone HTML replay."""
    meshcat.StopRecording()
    meshcat.PublishRecording()
    write_text(path, meshcat.StaticHtml())
