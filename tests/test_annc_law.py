"""The compiled ANNC law equals the numpy law it replaced to 1e-12.

``numpy_annc`` is the previous implementation (commit 414b568,
``AdaptiveNnController._features``, ``_calc_actuation`` and
``DoCalcTimeDerivatives``) kept as the reference.
"""

import numpy as np
import pytest

from drake_smpc.config.loading import load_controller_params
from drake_smpc.systems.auxiliary.rbf import gaussian_activations
from drake_smpc.systems.baselines.annc import AdaptiveNnController, annc_centers


def numpy_annc(params, effort, state, desired, acceleration, weights):
    """(τ, Ŵ̇) by the numpy law of commit 414b568."""
    n = len(effort)
    k1, kp = np.asarray(params.k1), np.asarray(params.kp)
    centers = annc_centers(n)
    z1 = desired[:n] - state[:n]
    alpha1 = desired[n:] + k1 * z1
    alpha1_rate = acceleration + k1 * (desired[n:] - state[n:])
    z2 = alpha1 - state[n:]
    network_input = np.concatenate([state, alpha1, alpha1_rate])
    phi = gaussian_activations(network_input, centers, params.variance)
    matrix = weights.reshape(-1, n)
    torque = params.position_error_sign * z1 + kp * z2 + matrix.T @ phi
    rate = params.learning_rate * (
        np.outer(phi, z2) - params.sigma_modification * matrix
    )
    return np.clip(torque, -effort, effort), rate.reshape(-1)


@pytest.mark.parametrize("scale", [0.1, 3.0])
def test_compiled_annc_equals_the_numpy_law(scale, assert_law_equals):
    params = load_controller_params().annc
    effort = np.array([150.0, 80.0, 40.0])
    controller = AdaptiveNnController(params, effort)
    generator = np.random.default_rng(int(scale * 10))
    saturated = 0
    for _ in range(30):
        context = controller.CreateDefaultContext()
        signals = (
            generator.normal(0.0, scale, 6),
            generator.normal(0.0, scale, 6),
            generator.normal(0.0, 5.0 * scale, 3),
        )
        weights = generator.normal(0.0, 10.0 * scale, 64 * 3)
        context.SetContinuousState(weights)
        for name, value in zip(
            ("estimated_state", "desired_state", "desired_acceleration"),
            signals,
            strict=True,
        ):
            controller.GetInputPort(name).FixValue(context, value)
        torque, rates = numpy_annc(params, effort, *signals, weights)
        assert_law_equals(controller, context, torque, rates)
        saturated += bool(np.any(np.abs(torque) == effort))
    # Large signals reach the effort limits, small ones do not.
    assert (saturated > 0) == (scale > 1.0)
