"""The node-adaptive auxiliary controller, evaluated in isolation."""

import numpy as np
import pytest

from drake_smpc.config.loading import (
    PARAMS_DIRECTORY,
    load_controller_params,
)
from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)
from drake_smpc.systems.auxiliary.rbf import gaussian_activations, new_center

EFFORT = np.array([150.0, 80.0, 40.0])
# A symmetric positive definite inertia estimate with strong coupling.
INERTIA = np.array(
    [[4.19, 1.779, 0.406], [1.779, 0.933, 0.236], [0.406, 0.236, 0.08]]
)
V1_PARAMS = PARAMS_DIRECTORY / "reconstruction-v1.yaml"


def _controller(version: str = "v1", **changes):
    """The v1 law (torque units, tube error) or the default ("v2")."""
    params = load_controller_params(
        V1_PARAMS if version == "v1" else None
    ).auxiliary
    # The law alone: the constraint layer has tests of its own
    # (test_constraints.py).
    params.constraint_layer.enabled = False
    for key, value in changes.items():
        setattr(params, key, value)
    controller = NodeAdaptiveAuxiliaryController(
        params, np.zeros(3), np.zeros(3), EFFORT, inertia_estimate=INERTIA
    )
    context = controller.CreateDefaultContext()
    return controller, context, params


def _tube_terms(params, time, deviation):
    """Independent evaluation of χ1, z, â1 χ1 (eqs 28, 33, 35, 37)."""
    gamma = 3.0 * np.exp(-0.4 * time) + 0.5
    gamma_rate = -1.2 * np.exp(-0.4 * time)
    chi = 0.5 * np.log((gamma + deviation) / (gamma - deviation))
    chi1, chi2 = chi[:3], chi[3:]
    a1 = gamma / (gamma**2 - deviation[:3] ** 2)
    a2 = gamma / (gamma**2 - deviation[3:] ** 2)
    beta2 = deviation[3:] / chi2
    alpha1 = -np.array(params.k1) * chi1 + gamma_rate / gamma * np.tanh(chi1)
    z = chi2 - alpha1
    return z, a1 * beta2 * chi1, a2


def _fix_inputs(controller, context, state, nominal, nominal_input):
    controller.GetInputPort("estimated_state").FixValue(context, state)
    controller.GetInputPort("nominal_state").FixValue(context, nominal)
    controller.GetInputPort("nominal_input").FixValue(context, nominal_input)


def test_zero_weights_give_the_backstepping_feedback_of_eq_48():
    controller, context, params = _controller()
    context.SetTime(1.0)
    nominal = np.array([0.2, -0.1, 0.3, 0.1, 0.0, -0.2])
    deviation = np.array([0.05, -0.02, 0.01, 0.1, 0.03, -0.04])
    _fix_inputs(
        controller,
        context,
        nominal + deviation,
        nominal,
        np.array([1.0, 2.0, -1.0]),
    )
    torque = controller.GetOutputPort("actuation").Eval(context)

    # Independent evaluation of τ = −K2 z − â1 χ1 (weights are zero).
    z, cross_term, _ = _tube_terms(params, 1.0, deviation)
    expected = -np.array(params.k2) * z - cross_term
    np.testing.assert_allclose(torque, expected, rtol=1e-12)
    # The v1 choices keep no identifier state.
    assert controller.num_continuous_states() == (
        params.f_network.capacity * 3 + params.b_network.capacity * 9
    )


def test_default_law_acts_through_the_inertia_estimate():
    controller, context, params = _controller("v2")
    context.SetTime(1.0)
    nominal = np.array([0.2, -0.1, 0.3, 0.1, 0.0, -0.2])
    deviation = np.array([0.05, -0.02, 0.01, 0.1, 0.03, -0.04])
    nominal_input = np.array([1.0, 2.0, -1.0])
    predicted_velocity = np.array([0.15, 0.1, -0.3])
    state = context.get_mutable_continuous_state_vector()
    for joint in range(3):
        state.SetAtIndex(state.size() - 3 + joint, predicted_velocity[joint])
    _fix_inputs(
        controller, context, nominal + deviation, nominal, nominal_input
    )
    torque = controller.GetOutputPort("actuation").Eval(context)

    # τ = M̂ q̄̈ − M̂ (K2 z + â1 χ1 + L e_p) with zero weights.
    z, cross_term, _ = _tube_terms(params, 1.0, deviation)
    error = (nominal + deviation)[3:] - predicted_velocity
    expected = INERTIA @ nominal_input - INERTIA @ (
        np.array(params.k2) * z + cross_term + params.prediction_gain * error
    )
    np.testing.assert_allclose(torque, expected, rtol=1e-12)

    # The identifier: M̂ v̂̇ = τ − F̂ − B̂_net q̄̈ + M̂ L e_p (zero weights).
    derivatives = controller.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_allclose(
        derivatives[-3:],
        np.linalg.solve(INERTIA, torque) + params.prediction_gain * error,
        rtol=1e-12,
    )
    # (50) with e_a = M̂ e_p and Γ / (1 + ‖φ‖²): every active F̂ node.
    network_input = np.concatenate([nominal + deviation, deviation, [0]])
    network_input[-1] = 3.0 * np.exp(-0.4) + 0.5
    centers = np.asarray(context.get_discrete_state(0).value()).reshape(
        params.f_network.capacity, -1
    )[:8]
    phi = gaussian_activations(network_input, centers, 25.0)
    rate = params.f_network.learning_rate / (1.0 + phi @ phi)
    expected_rates = -rate * np.outer(phi, INERTIA @ error)
    f_rates = derivatives[: params.f_network.capacity * 3].reshape(-1, 3)
    np.testing.assert_allclose(f_rates[:8], expected_rates, rtol=1e-12)
    np.testing.assert_array_equal(f_rates[8:], 0.0)


def test_default_law_needs_an_inertia_estimate():
    params = load_controller_params().auxiliary
    with pytest.raises(ValueError, match="inertia estimate"):
        NodeAdaptiveAuxiliaryController(
            params, np.zeros(3), np.zeros(3), EFFORT
        )
    with pytest.raises(ValueError, match="symmetric positive definite"):
        NodeAdaptiveAuxiliaryController(
            params,
            np.zeros(3),
            np.zeros(3),
            EFFORT,
            inertia_estimate=-np.eye(3),
        )


def test_unknown_design_choice_is_rejected():
    params = load_controller_params()
    params.auxiliary.adaptation_error = "lyapunov"
    with pytest.raises(ValueError, match="adaptation_error 'lyapunov'"):
        params.validate_tube_mpc(3)


def test_weight_derivatives_follow_the_adaptive_laws():
    controller, context, params = _controller()
    nominal = np.zeros(6)
    state = np.array([0.1, 0.0, 0.0, 0.2, 0.0, 0.0])
    _fix_inputs(controller, context, state, nominal, np.array([3.0, 0, 0]))
    derivatives = controller.EvalTimeDerivatives(context).CopyToVector()
    f_rates = derivatives[: params.f_network.capacity * 3].reshape(-1, 3)
    # Only the 8 active F̂ nodes learn; the others stay at zero.
    assert np.all(f_rates[8:] == 0.0)
    assert np.any(f_rates[:8] != 0.0)
    # The arm is ahead of the nominal (x_e > 0): F̂ on joint 1 decreases.
    assert np.all(f_rates[:8, 0] < 0.0)


def test_joint_learning_rate_scales_each_output_joints_adaptation():
    state = np.array([0.1, -0.05, 0.08, 0.2, -0.1, 0.15])
    nominal_input = np.array([3.0, -1.0, 2.0])
    derivatives = []
    for scale in ([], [1.0, 0.25, 3.0]):
        params = load_controller_params(V1_PARAMS).auxiliary
        params.f_network.joint_learning_rate_scale = scale
        params.b_network.joint_learning_rate_scale = scale
        controller = NodeAdaptiveAuxiliaryController(
            params, np.zeros(3), np.zeros(3), EFFORT
        )
        context = controller.CreateDefaultContext()
        _fix_inputs(controller, context, state, np.zeros(6), nominal_input)
        derivatives.append(
            controller.EvalTimeDerivatives(context).CopyToVector()
        )
    size_f = params.f_network.capacity * 3
    for start, stop in ((0, size_f), (size_f, None)):
        plain = derivatives[0][start:stop].reshape(-1, 3)
        scaled = derivatives[1][start:stop].reshape(-1, 3)
        assert np.any(plain != 0.0)
        np.testing.assert_allclose(
            scaled, plain * np.array([1.0, 0.25, 3.0]), rtol=1e-12
        )


@pytest.mark.parametrize(
    "scale, message",
    [([1.0, 2.0], "has 2 entries"), ([1.0, 0.0, 1.0], "must be positive")],
)
def test_bad_joint_learning_rate_scale_is_rejected(scale, message):
    params = load_controller_params()
    params.auxiliary.f_network.joint_learning_rate_scale = scale
    with pytest.raises(
        ValueError, match=f"f_network.joint_learning_rate_scale {message}"
    ):
        params.validate_tube_mpc(3)


def test_learned_inertia_is_what_the_law_multiplies_the_nominal_input_by():
    """With the arm on the nominal (x_e = 0, e_p = 0) and F̂ = 0, the torque
    is B̂(q) q̄̈: its change per unit q̄̈ reads B̂ off the compiled law."""
    controller, context, params = _controller("v2")
    context.SetTime(1.0)
    state = np.array([0.3, -0.4, 0.5, 0.2, -0.1, 0.15])
    weights = context.get_mutable_continuous_state_vector()
    f_size = params.f_network.capacity * 3
    b_values = np.random.default_rng(3).normal(0.0, 0.2, 2 * 9)
    for index, value in enumerate(b_values):  # the 2 active B̂ nodes
        weights.SetAtIndex(f_size + index, value)
    for joint in range(3):  # v̂ = q̇: e_p = 0
        weights.SetAtIndex(weights.size() - 3 + joint, state[3 + joint])

    def torque(nominal_input):
        _fix_inputs(controller, context, state, state, nominal_input)
        return controller.GetOutputPort("actuation").Eval(context).copy()

    at_rest = torque(np.zeros(3))
    np.testing.assert_allclose(at_rest, 0.0, atol=1e-12)
    columns = [(torque(0.5 * unit) - at_rest) / 0.5 for unit in np.eye(3)]
    learned = controller.learned_inertia(context)
    np.testing.assert_allclose(
        learned, np.column_stack(columns), rtol=1e-12, atol=1e-12
    )
    np.testing.assert_array_equal(controller.model_inertia(context), INERTIA)
    assert np.abs(learned - INERTIA).max() > 0.01  # the network's part


def test_growth_adds_a_node_where_the_input_is_not_covered():
    controller, context, params = _controller()
    far = np.array([1.4, 1.8, -1.8, 1.5, -1.5, 1.4])
    _fix_inputs(controller, context, far, far, np.zeros(3))
    assert controller.node_counts(context) == (8, 2)
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update)
    l_f, l_b = controller.node_counts(context)
    assert l_f == 9
    # The new F̂ center is (1 − o) X + o c̄, eq (45).
    network_input = np.concatenate([far, np.zeros(6), [3.5]])
    centers = np.asarray(context.get_discrete_state(0).value()).reshape(
        params.f_network.capacity, -1
    )
    initial = centers[:8]
    activations = gaussian_activations(network_input, initial, 25.0)
    assert activations.max() < params.f_network.growth_threshold
    np.testing.assert_allclose(
        centers[8],
        new_center(network_input, initial, activations, 6, 0.4),
    )
    # The new node's weights start at zero: the torque is continuous.
    f_weights, _ = controller.weights(context)
    np.testing.assert_array_equal(f_weights[8], 0.0)


def test_tube_exit_is_clipped_not_nan():
    controller, context, _ = _controller()
    context.SetTime(20.0)  # γ ≈ 0.5
    nominal = np.zeros(6)
    state = np.array([0.9, 0.0, 0.0, 0.0, 0.0, 0.0])  # x_e1 > γ
    _fix_inputs(controller, context, state, nominal, np.zeros(3))
    torque = controller.GetOutputPort("actuation").Eval(context)
    clipped = controller.GetOutputPort("tube_clipped").Eval(context)
    deviation = controller.GetOutputPort("deviation").Eval(context)
    radius = controller.GetOutputPort("tube_radius").Eval(context)
    assert np.all(np.isfinite(torque))
    assert np.all(np.abs(torque) <= EFFORT)
    assert clipped[0] == 1.0
    np.testing.assert_allclose(deviation, state - nominal)
    np.testing.assert_allclose(radius, [3.0 * np.exp(-0.4 * 20.0) + 0.5])


def test_capacity_below_initial_nodes_is_rejected():
    params = load_controller_params().auxiliary
    params.f_network.capacity = 4
    with pytest.raises(ValueError, match="capacity"):
        NodeAdaptiveAuxiliaryController(
            params, np.zeros(3), np.zeros(3), EFFORT, inertia_estimate=INERTIA
        )
