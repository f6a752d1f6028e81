"""Shared fixtures: each closed-loop run is simulated once per session, and
the compiled laws' check against their reference laws."""

import functools

import numpy as np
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
