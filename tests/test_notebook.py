"""The tutorial notebook (examples/bring_your_own_arm.py, jupytext) runs
from top to bottom in a Jupyter kernel: any error in a cell fails."""

from pathlib import Path

import pytest

# The test extras ([test] in pyproject.toml) install them; CI has them.
jupytext = pytest.importorskip("jupytext")
nbclient = pytest.importorskip("nbclient")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DOCS_TUTORIAL = EXAMPLES.parent / "docs" / "tutorial"


def test_the_tutorial_notebook_runs(tmp_path):
    notebook = jupytext.read(EXAMPLES / "bring_your_own_arm.py")
    client = nbclient.NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        # Where the documentation site runs it, not examples/: it finds
        # its arm description from any folder of the repository.
        resources={"metadata": {"path": str(DOCS_TUTORIAL)}},
    )
    client.execute()
    outputs = [o for cell in notebook.cells for o in cell.get("outputs", [])]
    text = "".join(o.get("text", "") for o in outputs)
    assert "steady RMSE per joint" in text
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 2  # the tracking/tube figure and the baseline's
    assert any("image/svg+xml" in o.get("data", {}) for o in outputs)
