"""Shared fixtures: each closed-loop scenario is simulated once per session."""

import functools

import pytest

from drake_smpc.config import load_scenario
from drake_smpc.simulation import simulate


@functools.cache
def _run(name: str):
    return simulate(load_scenario(name))


@pytest.fixture(scope="session")
def scenario_run():
    """scenario_run(name) -> SimulationResult of the full 10 s scenario."""
    return _run
