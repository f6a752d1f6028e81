"""Property-based tests: random configurations and random inputs give
finite results or a clear ValueError, never a crash or a NaN."""

import copy

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydrake.common.value import AbstractValue

from drake_smpc.config import load_controller_params, load_scenario
from drake_smpc.diagram import build_closed_loop

PARAMS = load_controller_params()
SETTINGS = settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
anything = st.one_of(finite, st.just(np.nan), st.just(np.inf))


def vectors(size, elements=finite):
    return st.lists(elements, min_size=size, max_size=size).map(np.array)


@st.composite
def scenarios(draw):
    scenario = load_scenario("nominal")
    size = draw(st.sampled_from([3, 3, 3, 2, 4]))
    small = st.floats(-3.0, 3.0, allow_nan=False)
    scenario.reference.offset = draw(
        st.lists(small, min_size=size, max_size=size)
    )
    scenario.reference.amplitude = draw(
        st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3)
    )
    scenario.reference.frequency_hz = draw(st.floats(-0.5, 2.0))
    scenario.initial_offset = draw(st.lists(small, min_size=3, max_size=3))
    scenario.constraints.velocity_rad_s = draw(
        st.lists(st.floats(-1.0, 3.0), min_size=3, max_size=3)
    )
    scenario.plant.gravity_compensation = draw(st.floats(-0.5, 1.5))
    scenario.plant.payload_kg = draw(st.floats(-1.0, 3.0))
    scenario.duration_s = draw(st.floats(-1.0, 10.0))
    return scenario


@st.composite
def controller_params(draw):
    params = copy.deepcopy(PARAMS)
    params.mpc.period_s = draw(st.sampled_from([0.01, 0.02, 0.0, -0.01]))
    params.mpc.horizon_s = draw(st.sampled_from([0.05, 0.04, 0.055, 0.1]))
    params.mpc.position_margin_rad = draw(st.floats(-0.1, 2.5))
    params.auxiliary.k2 = draw(
        st.lists(st.floats(-5.0, 30.0), min_size=2, max_size=4)
    )
    params.auxiliary.f_network.capacity = draw(st.integers(0, 50))
    params.auxiliary.b_network.growth_threshold = draw(st.floats(-0.5, 1.5))
    return params


@SETTINGS
@given(
    scenario=scenarios(),
    params=controller_params(),
    controller=st.sampled_from(["sm-atmpc", "pd", "annc", "cmpc-3"]),
)
def test_random_configurations_build_or_raise_value_error(
    scenario, params, controller
):
    try:
        closed_loop = build_closed_loop(scenario, params, controller=controller)
    except ValueError as error:
        message = str(error)
        assert message and "\n" not in message
        return
    context = closed_loop.create_context()
    state = closed_loop.plant.GetPositionsAndVelocities(
        closed_loop.plant.GetMyContextFromRoot(context)
    )
    assert np.all(np.isfinite(state))


def _systems():
    closed_loop = build_closed_loop(load_scenario("nominal"), PARAMS)
    return closed_loop


CLOSED_LOOP = _systems()
PD_LOOP = build_closed_loop(load_scenario("nominal"), PARAMS, controller="pd")
ANNC_LOOP = build_closed_loop(
    load_scenario("nominal"), PARAMS, controller="annc"
)


def _outputs_or_value_error(evaluate):
    try:
        values = evaluate()
    except ValueError as error:
        assert "not finite" in str(error)
        return None
    for value in values:
        assert np.all(np.isfinite(value))
    return values


@SETTINGS
@given(
    state=vectors(6, anything),
    nominal=vectors(6, anything),
    nominal_input=vectors(3, anything),
    time=st.floats(0.0, 100.0),
)
def test_auxiliary_controller_outputs_are_finite(
    state, nominal, nominal_input, time
):
    system = CLOSED_LOOP.auxiliary
    context = system.CreateDefaultContext()
    context.SetTime(time)
    system.GetInputPort("estimated_state").FixValue(context, state)
    system.GetInputPort("nominal_state").FixValue(context, nominal)
    system.GetInputPort("nominal_input").FixValue(context, nominal_input)
    values = _outputs_or_value_error(
        lambda: (
            system.GetOutputPort("actuation").Eval(context),
            system.GetOutputPort("deviation").Eval(context),
            system.GetOutputPort("tube_clipped").Eval(context),
            system.EvalTimeDerivatives(context).CopyToVector(),
            system.EvalUniquePeriodicDiscreteUpdate(context)
            .get_vector(0)
            .CopyToVector(),
        )
    )
    every = np.concatenate([state, nominal, nominal_input])
    assert (values is None) == (not np.all(np.isfinite(every)))


@SETTINGS
@given(nominal=vectors(6, anything), time=st.floats(0.0, 100.0))
def test_mpc_update_is_finite(nominal, time):
    system = CLOSED_LOOP.mpc
    context = system.CreateDefaultContext()
    context.SetTime(time)
    system.GetInputPort("nominal_state").FixValue(context, nominal)
    system.GetInputPort("reference_trajectory").FixValue(
        context, AbstractValue.Make(CLOSED_LOOP.reference)
    )

    def update():
        values = system.EvalUniquePeriodicDiscreteUpdate(context)
        return [
            values.get_vector(i).CopyToVector()
            for i in range(values.num_groups())
        ]

    values = _outputs_or_value_error(update)
    assert (values is None) == (not np.all(np.isfinite(nominal)))


@SETTINGS
@given(nominal_input=vectors(3, anything), state=vectors(6))
def test_hofa_model_derivatives_are_finite(nominal_input, state):
    system = CLOSED_LOOP.hofa_model
    context = system.CreateDefaultContext()
    system.set_initial_state(context, state)
    system.GetInputPort("nominal_input").FixValue(context, nominal_input)
    values = _outputs_or_value_error(
        lambda: (system.EvalTimeDerivatives(context).CopyToVector(),)
    )
    assert (values is None) == (not np.all(np.isfinite(nominal_input)))


@pytest.mark.parametrize("loop", [PD_LOOP, ANNC_LOOP], ids=["pd", "annc"])
@SETTINGS
@given(
    state=vectors(6, anything),
    desired=vectors(6, anything),
    acceleration=vectors(3, anything),
)
def test_baseline_torques_are_finite(loop, state, desired, acceleration):
    system = loop.controller_system
    context = system.CreateDefaultContext()
    system.GetInputPort("estimated_state").FixValue(context, state)
    system.GetInputPort("desired_state").FixValue(context, desired)
    inputs = [state, desired]
    if system.num_input_ports() == 3:
        system.GetInputPort("desired_acceleration").FixValue(
            context, acceleration
        )
        inputs.append(acceleration)

    def evaluate():
        outputs = [system.GetOutputPort("actuation").Eval(context)]
        if system.num_continuous_states():
            outputs.append(system.EvalTimeDerivatives(context).CopyToVector())
        return outputs

    values = _outputs_or_value_error(evaluate)
    assert (values is None) == (not np.all(np.isfinite(np.concatenate(inputs))))
