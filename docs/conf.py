"""Sphinx configuration of drake_smpc's documentation site.

Build it with ``.venv/bin/sphinx-build -W --keep-going -n docs
docs/_build/html`` (the ``[docs]`` extra installs what it needs); ``.ci/run``
does, with warnings as errors.
"""

from __future__ import annotations

import re
import sys
from importlib.metadata import version as package_version
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))

project = "drake_smpc"
author = "the drake_smpc developers"
copyright = "2026, the drake_smpc developers"
release = package_version("drake_smpc")

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
]
exclude_patterns = [
    "_build",
    "conf.py",
    "experiments",  # scripts and their inputs, linked from the pages
    "results/**/runs",
]
# The tutorial is a jupytext percent script (examples/bring_your_own_arm.py,
# linked here): myst-nb reads it with jupytext and executes it at build.
nb_custom_formats = {".py": ["jupytext.reads", {"fmt": "py:percent"}]}
nb_execution_mode = "force"
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]

html_theme = "alabaster"
html_title = "drake_smpc"
html_theme_options = {"description": "SM-ATMPC for robot arms, in Drake"}

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
# The systems' docstrings list their ports and state the way Drake's do.
napoleon_custom_sections = [
    ("Inputs", "params_style"),
    ("Outputs", "params_style"),
    ("State", "params_style"),
    ("Subsystems", "notes_style"),
]

# Nitpicky on our own references only: pydrake, numpy and the standard
# library have no inventory here (the site is built offline).
nitpicky = True
nitpick_ignore_regex = [(r"py:.*", r"(?!drake_smpc\b).*")]


def _escape_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """``|x|`` in our docstrings is a norm, not an RST substitution:
    escape the bars outside inline literals."""
    for index, line in enumerate(lines):
        parts = re.split(r"(``.*?``)", line)
        lines[index] = "".join(
            part if part.startswith("``") else part.replace("|", "\\|")
            for part in parts
        )


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)
