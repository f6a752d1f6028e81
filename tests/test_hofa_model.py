"""HOFA nominal model against the matrix-exponential solution."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from scipy.linalg import expm

from drake_smpc.systems.hofa_model import HofaNominalModel, zero_order_hold


@pytest.mark.parametrize(
    "a0, a1",
    [([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]), ([2.0, 4.0, 1.0], [3.0, 4.0, 0.5])],
)
def test_simulated_nominal_state_matches_matrix_exponential(a0, a1):
    model = HofaNominalModel(np.array(a0), np.array(a1))
    context = model.CreateDefaultContext()
    initial = np.array([0.3, -0.2, 0.1, 0.5, 0.0, -0.4])
    model.set_initial_state(context, initial)
    nominal_input = np.array([1.5, -2.0, 0.7])
    model.get_input_port().FixValue(context, nominal_input)
    simulator = Simulator(model, context)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    duration = 0.7
    simulator.AdvanceTo(duration)
    simulated = model.get_output_port().Eval(context)

    # x(t) = e^{Āt} x0 + ∫₀ᵗ e^{Ās} ds B̄ u via one augmented exponential.
    n = 3
    a_bar = np.zeros((2 * n, 2 * n))
    a_bar[:n, n:] = np.eye(n)
    a_bar[n:, :n] = -np.diag(a0)
    a_bar[n:, n:] = -np.diag(a1)
    augmented = np.zeros((2 * n + 1, 2 * n + 1))
    augmented[: 2 * n, : 2 * n] = a_bar
    augmented[n : 2 * n, -1] = nominal_input
    exact = expm(augmented * duration) @ np.concatenate([initial, [1.0]])
    np.testing.assert_allclose(simulated, exact[:-1], atol=1e-7)


def test_zero_order_hold_of_a_double_integrator_is_the_textbook_one():
    dt = 0.01
    a_bar = np.array([[0.0, 1.0], [0.0, 0.0]])
    b_bar = np.array([[0.0], [1.0]])
    phi, gamma = zero_order_hold(a_bar, b_bar, dt)
    np.testing.assert_allclose(phi, [[1.0, dt], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(gamma, [[dt**2 / 2], [dt]], atol=1e-15)


def test_state_output_is_not_direct_feedthrough():
    model = HofaNominalModel(np.zeros(3), np.zeros(3))
    assert not model.HasDirectFeedthrough(0, 0)


def test_mismatched_coefficients_are_rejected():
    with pytest.raises(ValueError, match="a0 and a1"):
        HofaNominalModel(np.zeros(3), np.zeros(2))
