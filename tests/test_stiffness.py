"""The closed-loop linearisation behind the benchmark's step-size floor."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LinearSystem

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.config.loading import load_scenario, scenario_controller_params
from drake_smpc.studies.stiffness import (
    ACCEPTANCE_BAND_RAD_S,
    continuous_state_names,
    jacobian,
    limiting_modes,
    modes_along_run,
    modes_of,
    rk3_stability_bound,
)
from drake_smpc.systems.hofa_model import HofaNominalModel

# Where |1 + z + z²/2 + z³/6| = 1 on the negative real axis.
RK3_REAL_AXIS_LIMIT = 2.5127453266


def _rk3_growth(z: complex) -> float:
    return abs(1 + z + z**2 / 2 + z**3 / 6)


def test_rk3_bound_on_the_axes():
    assert rk3_stability_bound(-2.0) == pytest.approx(
        RK3_REAL_AXIS_LIMIT / 2.0, rel=1e-3
    )
    # Just left of the imaginary axis: √3/|λ|.
    assert rk3_stability_bound(-1e-9 + 5j) == pytest.approx(
        math.sqrt(3.0) / 5.0, rel=1e-3
    )
    assert rk3_stability_bound(0.3 + 1j) == math.inf


def test_rk3_bound_is_where_the_stability_function_leaves_the_disc():
    generator = np.random.default_rng(3)
    for _ in range(20):
        angle = generator.uniform(0.5 * np.pi + 0.05, 1.5 * np.pi - 0.05)
        eigenvalue = generator.uniform(10, 5000) * np.exp(1j * angle)
        bound = rk3_stability_bound(eigenvalue)
        assert _rk3_growth(0.998 * bound * eigenvalue) <= 1.0
        assert _rk3_growth(1.002 * bound * eigenvalue) > 1.0


def test_jacobian_of_the_hofa_model_is_its_state_matrix():
    a0, a1 = np.array([4.0, 9.0]), np.array([0.5, 1.5])
    builder = DiagramBuilder()
    model = builder.AddSystem(HofaNominalModel(a0, a1))
    source = builder.AddSystem(ConstantVectorSource(np.array([0.3, -0.2])))
    builder.Connect(source.get_output_port(), model.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetContinuousState(np.array([0.1, -0.4, 0.7, 0.2]))
    a_bar, _ = model.state_space()
    np.testing.assert_allclose(
        jacobian(diagram, context), a_bar, atol=1e-7, rtol=1e-7
    )


@pytest.fixture(scope="module")
def nominal_closed_loop():
    scenario = load_scenario("nominal")
    return build_closed_loop(scenario, scenario_controller_params(scenario))


def test_every_continuous_state_has_a_name(nominal_closed_loop):
    names = continuous_state_names(nominal_closed_loop)
    assert len(names) == nominal_closed_loop.diagram.num_continuous_states()
    assert len(set(names)) == len(names)
    assert "auxiliary_controller: W_f[node 0, joint 6]" in names
    assert "hofa_nominal_model: q̄̇ of joint 4" in names


def test_limiting_modes_come_slowest_step_first(nominal_closed_loop):
    context = nominal_closed_loop.create_context()
    modes = limiting_modes(nominal_closed_loop, context, count=4)
    bounds = [mode.rk3_step_bound_s for mode in modes]
    assert len(modes) == 4 and bounds == sorted(bounds)
    assert all(mode.eigenvalue.imag >= 0 for mode in modes)
    matrix = jacobian(nominal_closed_loop.diagram, context)
    eigenvalues = np.linalg.eigvals(matrix)
    for mode in modes:
        assert np.min(np.abs(eigenvalues - mode.eigenvalue)) < 1e-6 * max(
            1.0, abs(mode.eigenvalue)
        )


def test_modes_of_a_linear_system_are_its_eigenvalues():
    # λ = −1 ± 2j (ω_n = √5, ζ = 1/√5, 2/(2π) Hz), −5, and one static state.
    a = np.array(
        [
            [-1.0, 2.0, 0.0, 0.0],
            [-2.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, -5.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ]
    )
    system = LinearSystem(a, np.zeros((4, 1)), np.zeros((1, 4)), np.zeros(1))
    builder = DiagramBuilder()
    builder.AddSystem(system)
    source = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(source.get_output_port(), system.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    names = ["x", "y", "fast", "static"]
    modes = modes_of(diagram, context, names, states_per_mode=2)
    assert len(modes) == 2  # the pair once, the static mode left out
    fast, pair = modes
    assert fast.eigenvalue == pytest.approx(-5.0, abs=1e-6)
    assert not fast.oscillatory and fast.damping_ratio == pytest.approx(1.0)
    assert fast.states[0] == "fast"
    assert pair.oscillatory
    assert pair.magnitude == pytest.approx(math.sqrt(5.0), rel=1e-6)
    assert pair.damping_ratio == pytest.approx(1.0 / math.sqrt(5.0), rel=1e-6)
    assert pair.frequency_hz == pytest.approx(2.0 / (2.0 * math.pi), rel=1e-6)
    assert set(pair.states) == {"x", "y"}
    with pytest.raises(ValueError, match="3 state names for 4"):
        modes_of(diagram, context, names[:3])


@pytest.mark.parametrize(
    "name, times",
    [
        ("nominal", [0.3, 1.0, 3.0, 9.5]),
        # With a constant M̂ (params/controllers_7dof.yaml) the 7-joint loop
        # had a 1404 1/s mode and ζ = 0.22 at t = 2 s, 2706 1/s at 3 s.
        ("seven-joint", [0.3, 1.0, 2.0, 3.0]),
    ],
)
def test_the_tube_loop_is_well_damped_and_not_stiff(name, times):
    # Issue acceptance: every oscillatory mode below 100 rad/s has ζ ≥ 0.4,
    # and no mode is faster than 500 1/s.
    scenario = load_scenario(name)
    report = modes_along_run(
        scenario, scenario_controller_params(scenario), times
    )
    for entry in report:
        modes = entry["modes"]
        slow = [
            mode
            for mode in modes
            if mode["oscillatory"] and mode["magnitude"] < ACCEPTANCE_BAND_RAD_S
        ]
        assert slow, entry["time_s"]
        assert min(m["damping_ratio"] for m in slow) >= 0.4, entry["time_s"]
        assert max(m["magnitude"] for m in modes) < 500.0, entry["time_s"]
