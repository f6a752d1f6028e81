"""Property-based tests: valid random configurations build and run; one
corrupted field is rejected naming that field; random inputs to the
systems give finite results or a clear error, never a crash or a NaN."""

import copy

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydrake.common.value import AbstractValue

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_controller_params, load_scenario
from drake_smpc.errors import ConfigError

PARAMS = load_controller_params()
# Derandomized: CI sees the same examples on every run (a failure is
# reproducible from the clone alone).
SETTINGS = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
anything = st.one_of(finite, st.just(np.nan), st.just(np.inf))


def vectors(size, elements=finite):
    return st.lists(elements, min_size=size, max_size=size).map(np.array)


@st.composite
def valid_scenarios(draw):
    """Scenarios inside every rule: 3 joints, the reference and q(0) well
    inside the (tightened) limits, positive periods and rates."""
    scenario = load_scenario("nominal")
    joint = st.floats(-0.5, 0.5)
    scenario.reference.offset = draw(st.lists(joint, min_size=3, max_size=3))
    scenario.reference.amplitude = draw(
        st.lists(st.floats(0.0, 0.5), min_size=3, max_size=3)
    )
    scenario.reference.frequency_hz = draw(st.floats(0.05, 1.0))
    scenario.initial_offset = draw(
        st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3)
    )
    scenario.constraints.velocity_rad_s = draw(
        st.lists(st.floats(1.0, 3.0), min_size=3, max_size=3)
    )
    scenario.plant.gravity_compensation = draw(st.floats(0.0, 1.0))
    scenario.plant.payload_kg = draw(st.floats(0.0, 2.0))
    scenario.plant.mass_scale = draw(st.floats(0.7, 1.3))
    scenario.seed = draw(st.integers(0, 2**31))
    return scenario


@st.composite
def valid_params(draw):
    params = copy.deepcopy(PARAMS)
    params.mpc.period_s, params.mpc.horizon_s = draw(
        st.sampled_from([(0.01, 0.05), (0.01, 0.03), (0.02, 0.04)])
    )
    params.mpc.position_margin_rad = draw(st.floats(0.0, 0.3))
    params.auxiliary.k2 = draw(
        st.lists(st.floats(1.0, 30.0), min_size=3, max_size=3)
    )
    params.auxiliary.f_network.capacity = draw(st.integers(8, 50))
    params.auxiliary.b_network.growth_threshold = draw(st.floats(0.1, 0.95))
    params.pd.kp = draw(st.lists(st.floats(1.0, 40.0), min_size=3, max_size=3))
    return params


CONTROLLERS = st.sampled_from(["sm-atmpc", "pd", "annc", "cmpc-3"])


@SETTINGS
@given(
    scenario=valid_scenarios(), params=valid_params(), controller=CONTROLLERS
)
def test_valid_configurations_build_and_run(scenario, params, controller):
    """A valid configuration always gives a result: a completed run whose
    logs reach its end, or (a weak controller on an arm without gravity
    compensation, say) a run stopped as diverged with its reason, its
    time, and logs that end there. (The logs are finite by construction:
    a non-finite sample makes the run diverged and the logs are cut.)"""
    duration = 0.05
    result = simulate(
        scenario, params, duration_s=duration, controller=controller
    )
    metrics = result.metrics
    time = result.logs["time"]
    assert metrics["status"] in ("ok", "diverged"), metrics
    if metrics["status"] == "ok":
        assert time[-1] == pytest.approx(duration, abs=1e-9), metrics
    else:
        assert metrics["divergence_reason"], metrics
        assert 0.0 <= metrics["diverged_at_s"] <= duration + 1e-9, metrics
        assert time.size == 0 or time[-1] <= metrics["diverged_at_s"] + 1e-9


# (what to corrupt, the bad value, the field the message must name, the
# controller whose parameters are checked)
CORRUPTIONS = [
    ("reference.frequency_hz", -0.1, "reference.frequency_hz", "pd"),
    ("reference.offset", [0.1, 0.2], "reference.offset", "pd"),
    ("initial_offset", [0.1, 0.2, 0.3, 0.4], "initial_offset", "pd"),
    (
        "constraints.velocity_rad_s",
        [-1.0, 1.0, 1.0],
        "constraints.velocity_rad_s",
        "pd",
    ),
    ("plant.gravity_compensation", 1.5, "plant.gravity_compensation", "pd"),
    ("plant.payload_kg", -1.0, "plant.payload_kg", "pd"),
    ("plant.mass_scale", 0.0, "plant.mass_scale", "pd"),
    ("duration_s", -1.0, "duration_s", "pd"),
    ("seed", -1, "seed", "pd"),
    ("mpc.period_s", 0.0, "mpc.period_s", "sm-atmpc"),
    ("mpc.horizon_s", 0.055, "mpc.horizon_s", "sm-atmpc"),
    ("auxiliary.k2", [25.0, 6.0], "auxiliary.k2", "sm-atmpc"),
    (
        "auxiliary.f_network.capacity",
        3,
        "auxiliary.f_network.capacity",
        "cmpc-3",
    ),
    (
        "auxiliary.b_network.growth_threshold",
        1.5,
        "auxiliary.b_network.growth_threshold",
        "sm-atmpc",
    ),
    ("pd.kp", [25.0, 10.0], "pd.kp", "pd"),
    ("annc.variance", -1.0, "annc.variance", "annc"),
]


def _set(config, dotted: str, value) -> None:
    *path, name = dotted.split(".")
    for part in path:
        config = getattr(config, part)
    setattr(config, name, value)


@SETTINGS
@given(
    scenario=valid_scenarios(),
    params=valid_params(),
    corruption=st.sampled_from(CORRUPTIONS),
)
def test_one_corrupted_field_is_rejected_by_name(scenario, params, corruption):
    dotted, value, field, controller = corruption
    target = scenario if dotted.split(".")[0] in vars(scenario) else params
    _set(target, dotted, value)
    with pytest.raises(ConfigError) as raised:
        build_closed_loop(scenario, params, controller=controller)
    message = str(raised.value)
    assert field in message, message
    assert "\n" not in message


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
@given(nominal_input=vectors(3), state=vectors(6))
def test_hofa_model_derivatives_are_its_state_space_model(nominal_input, state):
    """The HOFA model is Drake's LinearSystem, which checks nothing: a
    non-finite x̄ or τ̄ is refused by the systems that read them (the
    auxiliary controller and the MPC, tests above)."""
    system = CLOSED_LOOP.hofa_model
    context = system.CreateDefaultContext()
    system.set_initial_state(context, state)
    system.get_input_port().FixValue(context, nominal_input)
    derivatives = system.EvalTimeDerivatives(context).CopyToVector()
    a_bar, b_bar = system.state_space()
    np.testing.assert_allclose(
        derivatives, a_bar @ state + b_bar @ nominal_input, rtol=1e-12,
        atol=1e-9,
    )  # fmt: skip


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
