"""Shared fixtures: each closed-loop run is simulated once per session."""

import functools

import pytest

from drake_smpc.config import load_scenario
from drake_smpc.simulation import simulate


@functools.cache
def _run(name: str, controller: str = "sm-atmpc"):
    return simulate(load_scenario(name), controller=controller)


@pytest.fixture(scope="session")
def scenario_run():
    """scenario_run(name, controller="sm-atmpc") -> SimulationResult of the
    full 10 s scenario."""
    return _run
