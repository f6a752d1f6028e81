"""Every command and Python snippet of the README runs as written (the
output folders moved into a temporary one), and so do the user guide's
Python examples that the README sends its reader to. The README stays a
front page: at most 300 lines."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
GUIDE = ROOT / "docs" / "guide"
# The README's commands that are not drake-smpc runs: what .ci/run does
# itself (install, the tests, the documentation site) and opening the site.
SETUP_COMMANDS = (
    "python -m venv .venv && .venv/bin/pip install -e '.[test]'",
    ".venv/bin/ruff check . && .venv/bin/python -m pytest -q",
    ".venv/bin/pip install -e '.[docs]'",
    ".venv/bin/sphinx-build -W --keep-going -n docs docs/_build/html",
    "xdg-open docs/_build/html/index.html",
)


def _blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", text, re.S)


def _section(text: str, heading: str) -> str:
    return text.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]


def _readme_commands() -> list[str]:
    lines = []
    for block in _blocks(README.read_text(), "bash"):
        lines += [line for line in block.splitlines() if line.strip()]
    return lines


def test_the_readme_is_a_front_page():
    text = README.read_text()
    assert text.count("\n") <= 300
    # No lab notebook: no commit hashes, no bench history.
    assert not re.search(r"\b[0-9a-f]{7}\b", text)
    for line in _readme_commands():
        assert line in SETUP_COMMANDS or line.startswith(
            ".venv/bin/drake-smpc "
        ), line


def test_readme_python_example_runs():
    section = _section(README.read_text(), "Use it from Python")
    (block,) = _blocks(section, "python")
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    log = namespace["log"]
    assert log.sample_times()[-1] == 2.0
    assert namespace["dot"].startswith("digraph")
    assert namespace["result"].metrics["status"] == "ok"


@pytest.mark.slow
@pytest.mark.parametrize(
    "command",
    [line for line in _readme_commands() if line not in SETUP_COMMANDS],
)
def test_readme_command_runs(command, tmp_path):
    arguments = shlex.split(command)
    arguments = [
        str(tmp_path / argument) if argument.startswith("out/") else argument
        for argument in arguments
    ]
    program = [sys.executable, "-m", "drake_smpc", *arguments[1:]]
    done = subprocess.run(
        program, cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    if "--out" in arguments:
        out = Path(arguments[arguments.index("--out") + 1])
        assert any(out.iterdir())


def test_guide_python_examples_run():
    text = (GUIDE / "python.md").read_text()
    section = _section(text, "The closed loop in a Simulator")
    blocks = _blocks(section, "python")
    assert len(blocks) >= 2
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(GUIDE / "python.md"), "exec"), namespace)
    # The first example ran the loop for 10 s and read the state log.
    log = namespace["log"]
    assert log.sample_times()[-1] == 10.0
    assert namespace["dot"].startswith("digraph")


def test_guide_bring_your_own_arm_example_runs(monkeypatch):
    # Its paths are the repository's (examples/), as a reader runs it.
    monkeypatch.chdir(ROOT)
    text = (GUIDE / "arms.md").read_text()
    (block,) = _blocks(text, "python")
    namespace: dict = {}
    exec(compile(block, str(GUIDE / "arms.md"), "exec"), namespace)
    error = namespace["q"] - namespace["reference"].value(2.0)[:, 0]
    assert abs(error).max() < 1e-3
    assert namespace["controller"].get_name() == "sm_atmpc"
