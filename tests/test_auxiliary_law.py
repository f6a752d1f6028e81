"""The compiled auxiliary law equals the numpy law it replaced to 1e-12.

``numpy_law`` is the previous implementation (commit 414b568,
``NodeAdaptiveAuxiliaryController._calc_terms``), kept here line for line
as the reference, on random signals, weights, node sets and both parameter
sets (v1: torque units, tube error; v2: acceleration units, inertia prior,
prediction error), 3 and 7 joints, inside and outside the tube.
"""

import math

import numpy as np
import pytest

from drake_smpc.config.loading import PARAMS_DIRECTORY, load_controller_params
from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)
from drake_smpc.systems.auxiliary.law_setup import (
    controller_inertia_model,
    joint_learning_rates,
)
from drake_smpc.systems.auxiliary.rbf import gaussian_activations


def numpy_law(params, a0, a1, effort, inertia, time, state, nominal,
              nominal_input, weights, f_centers, b_centers):  # fmt: skip
    """(τ, ẋ_c, x_e, clipped) by the numpy law of commit 414b568."""
    n = len(effort)
    f_rates = joint_learning_rates(params.f_network, n)
    b_rates = joint_learning_rates(params.b_network, n)
    f_weight_size = params.f_network.capacity * n
    weight_size = f_weight_size + params.b_network.capacity * n * n
    predicts = params.adaptation_error == "prediction"
    decay = params.tube_amplitude * math.exp(-params.tube_decay_rate * time)
    radius = decay + params.tube_floor
    radius_rate = -params.tube_decay_rate * decay
    deviation = state - nominal
    ratio = deviation / radius
    limit = 1.0 - params.tube_clip
    clipped = bool(np.abs(ratio).max() > limit)
    if clipped:
        ratio = np.clip(ratio, -limit, limit)
    chi = np.arctanh(ratio)
    chi1, chi2 = chi[:n], chi[n:]
    gain = 1.0 / (radius * (1.0 - ratio * ratio))
    zero = chi2 == 0.0
    beta2 = radius * np.where(zero, 1.0, ratio[n:] / np.where(zero, 1.0, chi2))
    alpha1 = (radius_rate / radius) * ratio[:n] - np.asarray(params.k1) * chi1
    z2 = chi2 - alpha1
    nominal_acceleration = nominal_input
    if np.any(a0) or np.any(a1):
        nominal_acceleration = (
            nominal_input - a1 * nominal[n:] - a0 * nominal[:n]
        )
    l_f, l_b = len(f_centers), len(b_centers)
    active_f = weights[: l_f * n].reshape(l_f, n)
    b_end = f_weight_size + l_b * n * n
    active_b = weights[f_weight_size:b_end].reshape(-1, n)
    network_input = np.concatenate([state, deviation, [radius]])
    f, b = params.f_network, params.b_network
    phi_f = gaussian_activations(network_input, f_centers, f.variance)
    phi_b = gaussian_activations(state[:n], b_centers, b.variance)
    b_features = (phi_b[:, None] * nominal_acceleration).reshape(-1)
    learned = phi_f @ active_f + b_features @ active_b
    feedback = np.asarray(params.k2) * z2 + gain[:n] * beta2 * chi1
    if predicts:
        prediction_error = state[n:] - weights[weight_size:]
        feedback = feedback + params.prediction_gain * prediction_error
    if params.feedback_units == "acceleration":
        feedback = inertia @ feedback
    torque = learned - feedback
    if params.inertia_prior:
        torque = torque + inertia @ nominal_acceleration
    torque = np.minimum(np.maximum(torque, -effort), effort)
    rates = np.zeros_like(weights)
    if predicts:
        error_signal = inertia @ prediction_error
        f_rates = f_rates / (1.0 + phi_f @ phi_f)
        b_rates = b_rates / (1.0 + b_features @ b_features)
        rates[weight_size:] = (
            np.linalg.inv(inertia) @ (torque - learned)
            + params.prediction_gain * prediction_error
        )
    else:
        error_signal = gain[n:] * z2
    rates[: l_f * n] = (
        -f_rates * (phi_f[:, None] * error_signal
                    + params.f_network.sigma_modification * active_f)
    ).reshape(-1)  # fmt: skip
    rates[f_weight_size : f_weight_size + l_b * n * n] = (
        -b_rates * (b_features[:, None] * error_signal
                    + params.b_network.sigma_modification * active_b)
    ).reshape(-1)  # fmt: skip
    return torque, rates, deviation, clipped


def _params(version, num_joints):
    """The shipped table for ``num_joints``; "v1" takes the v1 choices
    (there is no seven-joint v1 table). The numpy law predates the
    constraint layer, so it is off here (test_constraints.py tests it)."""
    if num_joints == 3:
        v1 = PARAMS_DIRECTORY / "reconstruction-v1.yaml"
        params = load_controller_params(v1 if version == "v1" else None)
        params.auxiliary.constraint_layer.enabled = False
        return params.auxiliary
    table = PARAMS_DIRECTORY / "controllers_7dof.yaml"
    params = load_controller_params(table).auxiliary
    params.constraint_layer.enabled = False
    if version == "v1":
        params.feedback_units = "torque"
        params.inertia_prior = False
        params.adaptation_error = "tube"
    return params


def _random_case(generator, version, num_joints, tube_scale):
    """A controller and a context with random nodes, weights and signals;
    ``tube_scale`` is |x_e| / γ at most (> 1: outside the tube)."""
    params = _params(version, num_joints)
    n = num_joints
    a0 = generator.uniform(0.0, 50.0, n)
    a1 = generator.uniform(0.0, 15.0, n)
    effort = generator.uniform(20.0, 150.0, n)
    root = generator.normal(size=(n, n))
    inertia = root @ root.T + n * np.eye(n)
    controller = NodeAdaptiveAuxiliaryController(
        params, a0, a1, effort, inertia_estimate=inertia
    )
    context = controller.CreateDefaultContext()
    time = generator.uniform(0.0, 12.0)
    context.SetTime(time)
    l_f = generator.integers(8, params.f_network.capacity + 1)
    l_b = generator.integers(2, params.b_network.capacity + 1)
    f_centers = generator.normal(size=(params.f_network.capacity, 4 * n + 1))
    b_centers = generator.normal(size=(params.b_network.capacity, n))
    state = context.get_mutable_discrete_state()
    state.get_mutable_vector(0).SetFromVector(f_centers.reshape(-1))
    state.get_mutable_vector(1).SetFromVector(b_centers.reshape(-1))
    state.get_mutable_vector(2).SetFromVector([l_f, l_b])
    weights = generator.normal(0.0, 3.0, controller.num_continuous_states())
    context.SetContinuousState(weights)
    radius = (
        params.tube_amplitude * math.exp(-params.tube_decay_rate * time)
        + params.tube_floor
    )
    nominal = generator.normal(0.0, 0.5, 2 * n)
    deviation = generator.uniform(-tube_scale, tube_scale, 2 * n) * radius
    if generator.random() < 0.3:
        deviation[n + generator.integers(n)] = 0.0  # χ2 = 0: β2 = γ
    nominal_input = generator.normal(0.0, 5.0, n)
    signals = (nominal + deviation, nominal, nominal_input)
    for name, value in zip(
        ("estimated_state", "nominal_state", "nominal_input"),
        signals,
        strict=True,
    ):
        controller.GetInputPort(name).FixValue(context, value)
    reference = numpy_law(
        params, a0, a1, effort,
        controller_inertia_model(params, inertia, n), time,
        *signals, weights, f_centers[:l_f], b_centers[:l_b],
    )  # fmt: skip
    return controller, context, reference


@pytest.mark.parametrize("version", ["v1", "v2"])
@pytest.mark.parametrize("num_joints", [3, 7])
@pytest.mark.parametrize("tube_scale", [0.9, 1.5])
def test_compiled_law_equals_the_numpy_law(
    version, num_joints, tube_scale, assert_law_equals
):
    generator = np.random.default_rng(num_joints * 10 + int(tube_scale))
    clipped_cases = 0
    for _ in range(25):
        controller, context, reference = _random_case(
            generator, version, num_joints, tube_scale
        )
        torque, rates, deviation, clipped = reference
        assert_law_equals(controller, context, torque, rates)
        np.testing.assert_array_equal(
            controller.GetOutputPort("deviation").Eval(context), deviation
        )
        assert controller.GetOutputPort("tube_clipped").Eval(context)[0] == (
            float(clipped)
        )
        clipped_cases += clipped
    # The cases outside the tube exercise the clip, the others do not.
    assert (clipped_cases > 0) == (tube_scale > 1.0)
