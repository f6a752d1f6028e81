"""Shared fixtures: each closed-loop run is simulated once per session, and
the compiled laws' check against their reference laws."""

import functools
import importlib
import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario
from drake_smpc.errors import DrakeSmpcWarning


@functools.cache
def _run(name: str, controller: str = "sm-atmpc"):
    return simulate(load_scenario(name), controller=controller)


@functools.cache
def _short_run(controller: str):
    return simulate(
        load_scenario("nominal"), duration_s=0.5, controller=controller
    )


@pytest.fixture(scope="session")
def short_nominal_run():
    """short_nominal_run(controller) -> SimulationResult of 0.5 s of
    ``nominal`` (the golden logs' run, docs/experiments/golden_logs.py)."""
    return _short_run


@pytest.fixture(scope="session")
def scenario_run():
    """scenario_run(name, controller="sm-atmpc") -> SimulationResult of the
    full 10 s scenario."""
    return _run


@pytest.fixture
def assert_law_equals():
    """Checks a controller's ``actuation`` and time derivatives in a context
    against a reference law's (torque, rates), to 1e-12 (the compiled laws'
    tests)."""

    def check(controller, context, torque, rates):
        np.testing.assert_allclose(
            controller.GetOutputPort("actuation").Eval(context),
            torque, rtol=1e-12, atol=1e-12,
        )  # fmt: skip
        np.testing.assert_allclose(
            controller.EvalTimeDerivatives(context).CopyToVector(),
            rates, rtol=1e-12, atol=1e-12,
        )  # fmt: skip

    return check


@pytest.fixture
def imported_modules():
    """The modules a ``python -X importtime`` process imported, from its
    stderr."""

    def names(stderr: str) -> list[str]:
        return [
            line.split("|")[-1].strip()
            for line in stderr.splitlines()
            if line.startswith("import time:")
        ]

    return names


@dataclass
class CliRun:
    """What one in-process ``drake-smpc`` command left (the fields of
    ``subprocess.CompletedProcess`` the tests read)."""

    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def run_cli(tmp_path, monkeypatch, capsys):
    """run_cli(arguments, files=None, cwd=tmp_path, path=()) -> CliRun:
    ``drake_smpc.cli.main(arguments)`` in this process, in ``cwd``, after
    writing ``files`` (name → text) into tmp_path, with tmp_path and
    ``path`` importable (for ``--plugin``; also by the processes the
    command starts). argparse's exits count as exit
    codes; any other exception propagates (a bug keeps its traceback).
    Controllers that plugins register and the plugin modules themselves are
    removed afterwards, so every test starts from the built-in table."""
    from drake_smpc.cli import main
    from drake_smpc.closed_loop import registry as controllers

    registered = controllers.registered_controllers()
    plugin_folders = [tmp_path]
    outer_python_path = os.environ.get("PYTHONPATH", "")
    monkeypatch.syspath_prepend(str(tmp_path))

    def run(arguments, files=None, cwd=None, path=()):
        for name, text in (files or {}).items():
            (tmp_path / name).write_text(text)
        for folder in path:
            plugin_folders.append(Path(folder))
            monkeypatch.syspath_prepend(str(folder))
        # Processes the command starts (sweep workers) import plugins too.
        monkeypatch.setenv(
            "PYTHONPATH",
            os.pathsep.join(
                [str(folder) for folder in plugin_folders] + [outer_python_path]
            ).rstrip(os.pathsep),
        )
        importlib.invalidate_caches()
        monkeypatch.chdir(cwd or tmp_path)
        capsys.readouterr()
        try:
            code = main([str(argument) for argument in arguments])
        except SystemExit as exit:
            code = exit.code if isinstance(exit.code, int) else 1
        out, err = capsys.readouterr()
        return CliRun(code, out, err)

    yield run
    for name in controllers.registered_controllers():
        if name not in registered:
            controllers.unregister_controller(name)
    # String prefixes, not Path.is_relative_to: the session holds ~2000
    # modules, and building a Path for each cost ~0.4 s per test.
    # A plugin's __file__ starts with the folder as put on sys.path.
    prefixes = tuple(
        os.path.join(path, "")
        for folder in plugin_folders
        for path in {str(folder), os.path.realpath(folder)}
    )
    for name, module in list(sys.modules.items()):
        origin = getattr(module, "__file__", None)
        if origin and origin.startswith(prefixes):
            del sys.modules[name]  # a plugin: imported afresh next time


@pytest.fixture
def package_warnings():
    """package_warnings() -> the messages of the package's warnings
    (``DrakeSmpcWarning``) issued in the test so far, every one recorded
    (no filter drops a repeat)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield lambda: [
            str(item.message)
            for item in caught
            if issubclass(item.category, DrakeSmpcWarning)
        ]
