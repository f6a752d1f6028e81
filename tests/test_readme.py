"""The README's "Use it from Python" examples run as written (in order, in
one namespace). The SLURM example elsewhere needs a cluster and is not run."""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_examples_run():
    text = README.read_text()
    section = text.split("## Use it from Python", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) >= 2
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)
    # The first example ran the loop for 10 s and read the state log.
    log = namespace["log"]
    assert log.sample_times()[-1] == 10.0
    assert namespace["dot"].startswith("digraph")


def test_readme_bring_your_own_arm_example_runs(monkeypatch):
    # Its paths are the repository's (examples/), as a reader runs it.
    monkeypatch.chdir(README.parent)
    text = README.read_text()
    section = text.split("## Bring your own arm", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```python\n(.*?)```", section, re.S)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    error = namespace["q"] - namespace["reference"].value(2.0)[:, 0]
    assert abs(error).max() < 1e-3
    assert namespace["controller"].get_name() == "sm_atmpc"
