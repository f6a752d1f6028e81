"""The sampled-data (servo) form: the sensor's sampling, quantisation and
velocity estimate, the latency, the ZOH nominal model, the identifier
gains' design against an analytic bound, and the closed loop at 1 kHz
with 1 ms latency (docs/method.md §15)."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    LogVectorOutput,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import (
    controller_params_for,
    load_controller_params,
    load_scenario,
    load_scenario_file,
)
from drake_smpc.config.scenario import ServoConfig
from drake_smpc.errors import ConfigError
from drake_smpc.systems.hofa_model import (
    HofaNominalModel,
    SampledHofaModel,
)
from drake_smpc.systems.mpc.system import NominalMpc
from drake_smpc.systems.servo import (
    SampledController,
    ServoSensor,
    velocity_filter_pole,
)
from drake_smpc.systems.servo_design import (
    identifier_loop_damping,
    largest_loop_gain,
    servo_controller_params,
    servo_prediction_gain_limits,
    servo_speed_margin,
)

PERIOD = 0.001


def _positions(t):
    """A smooth joint motion for two joints [rad]."""
    return np.array([0.3 * math.sin(3.0 * t), 0.2 * t * t])


def _state_source(builder, duration=0.05):
    times = np.linspace(0.0, duration, 2001)
    positions = np.column_stack([_positions(t) for t in times])
    trajectory = PiecewisePolynomial.CubicShapePreserving(
        times, positions, zero_end_point_derivatives=False
    )
    state = np.vstack(
        [positions, trajectory.derivative(1).vector_values(times)]
    )
    source = PiecewisePolynomial.FirstOrderHold(times, state)
    return builder.AddSystem(TrajectorySource(source)), trajectory


def test_config_errors_name_the_field():
    for servo, words in (
        (ServoConfig(latency_s=0.0015), "whole number of servo.period_s"),
        (ServoConfig(velocity="observer"), "servo.velocity 'observer'"),
        (ServoConfig(velocity_filter_hz=600.0), "Nyquist"),
        (ServoConfig(period_s=0.0), "servo.period_s must be positive"),
        (ServoConfig(position_resolution_rad=-1.0), "must be ≥ 0"),
    ):
        with pytest.raises(ConfigError, match=words):
            servo.validate()
    assert ServoConfig(period_s=0.002, latency_s=0.006).latency_periods == 3


def test_a_scenario_file_reads_its_servo_section(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text(
        "servo: {period_s: 0.002, latency_s: 0.004, "
        "position_resolution_rad: 1.0e-5, velocity: measured}\n"
    )
    scenario = load_scenario_file(path)
    assert scenario.servo == ServoConfig(
        period_s=0.002,
        latency_s=0.004,
        position_resolution_rad=1e-5,
        velocity="measured",
    )
    assert load_scenario("nominal").servo is None


def test_sensor_quantises_differentiates_and_holds():
    # Every output between two ticks is the sample of the last tick:
    # q_k = r round(q(t_k)/r), v_k = α v_(k−1) + (1 − α)(q_k − q_(k−1))/T,
    # computed here independently from the same trajectory.
    servo = ServoConfig(position_resolution_rad=1e-3, velocity_filter_hz=100.0)
    builder = DiagramBuilder()
    source, trajectory = _state_source(builder)
    sensor = builder.AddSystem(ServoSensor(2, servo))
    builder.Connect(source.get_output_port(), sensor.GetInputPort("state"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = sensor.GetMyContextFromRoot(simulator.get_mutable_context())
    alpha = velocity_filter_pole(servo)
    assert alpha == pytest.approx(math.exp(-2 * math.pi * 100.0 * PERIOD))
    last_q = 1e-3 * np.round(_positions(0.0) / 1e-3)
    velocity = trajectory.derivative(1).value(0.0)[:, 0]  # at t = 0
    simulator.AdvanceTo(0.6 * PERIOD)
    measured = sensor.GetOutputPort("measured_state").Eval(context)
    np.testing.assert_allclose(measured, np.r_[last_q, velocity], atol=1e-12)
    for k in range(1, 30):
        q_k = 1e-3 * np.round(trajectory.value(k * PERIOD)[:, 0] / 1e-3)
        velocity = alpha * velocity + (1 - alpha) * (q_k - last_q) / PERIOD
        last_q = q_k
        simulator.AdvanceTo((k + 0.6) * PERIOD)  # inside the period
        measured = sensor.GetOutputPort("measured_state").Eval(context)
        np.testing.assert_allclose(measured[:2], q_k, atol=1e-12)
        np.testing.assert_allclose(measured[2:], velocity, atol=1e-9)


def test_the_measured_velocity_is_the_sampled_one():
    builder = DiagramBuilder()
    source, trajectory = _state_source(builder)
    exact = ServoConfig(velocity="measured", position_resolution_rad=0.0)
    sensor = builder.AddSystem(ServoSensor(2, exact))
    builder.Connect(source.get_output_port(), sensor.GetInputPort("state"))
    simulator = Simulator(builder.Build())
    context = sensor.GetMyContextFromRoot(simulator.get_mutable_context())
    simulator.AdvanceTo(0.0125)
    measured = sensor.GetOutputPort("measured_state").Eval(context)
    state = source.get_output_port().Eval(
        source.GetMyContextFromRoot(simulator.get_context())
    )
    velocity = trajectory.derivative(1)
    np.testing.assert_allclose(measured[2:], velocity.value(0.012)[:, 0],
                               rtol=1e-3)  # fmt: skip
    assert not np.allclose(measured[2:], state[2:], rtol=1e-6)  # 0.5 ms old
    np.testing.assert_allclose(measured[:2], trajectory.value(0.012)[:, 0],
                               atol=1e-12)  # fmt: skip


class _PositionEcho(LeafSystem):
    """A controller whose torque is the measured q (to read the latency)."""

    def __init__(self, n):
        super().__init__()
        self.DeclareVectorInputPort("estimated_state", 2 * n)
        self.DeclareVectorOutputPort(
            "actuation",
            n,
            lambda context, out: out.SetFromVector(
                self.get_input_port().Eval(context)[:n]
            ),
        )


@pytest.mark.parametrize("latency_periods", [0, 1, 3])
def test_the_torque_acts_one_latency_after_its_sample(latency_periods):
    servo = ServoConfig(
        latency_s=latency_periods * PERIOD,
        velocity="measured",
        position_resolution_rad=0.0,
    )
    builder = DiagramBuilder()
    source, trajectory = _state_source(builder)
    controller = builder.AddSystem(
        SampledController(_PositionEcho(2), servo, 2, discrete=True)
    )
    builder.Connect(
        source.get_output_port(), controller.GetInputPort("estimated_state")
    )
    logger = LogVectorOutput(controller.GetOutputPort("actuation"), builder)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    for k in range(latency_periods + 1, 40):
        simulator.AdvanceTo((k + 0.5) * PERIOD)
        torque = controller.GetOutputPort("actuation").Eval(
            controller.GetMyContextFromRoot(simulator.get_context())
        )
        sampled = trajectory.value((k - latency_periods) * PERIOD)[:, 0]
        np.testing.assert_allclose(torque, sampled, atol=1e-12)
    assert logger.FindLog(simulator.get_context()).num_samples() > 0


def test_a_controller_with_continuous_state_needs_a_latency():
    with pytest.raises(ConfigError, match="latency of at least one"):

        class _Continuous(_PositionEcho):
            def __init__(self, n):
                super().__init__(n)
                self.DeclareContinuousState(1)

        SampledController(
            _Continuous(2), ServoConfig(latency_s=0.0), 2, discrete=False
        )


def test_sampled_hofa_model_is_the_continuous_one_at_the_ticks():
    # A τ̄ held over each period (a ZOH of a smooth signal) drives both
    # models; at every tick the sampled one equals the integrated one.
    a0, a1 = np.array([4.0, 9.0]), np.array([4.0, 6.0])
    builder = DiagramBuilder()
    times = np.linspace(0.0, 0.05, 51)
    signal = builder.AddSystem(
        TrajectorySource(
            PiecewisePolynomial.FirstOrderHold(
                times, np.vstack([np.sin(40 * times), np.cos(25 * times)])
            )
        )
    )
    hold = builder.AddSystem(ZeroOrderHold(PERIOD, 2))
    continuous = builder.AddSystem(HofaNominalModel(a0, a1))
    sampled = builder.AddSystem(SampledHofaModel(a0, a1, PERIOD))
    builder.Connect(signal.get_output_port(), hold.get_input_port())
    for model in (continuous, sampled):
        builder.Connect(hold.get_output_port(), model.get_input_port(0))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    start = np.array([0.1, -0.2, 0.3, 0.0])
    root = simulator.get_mutable_context()
    for model in (continuous, sampled):
        model.set_initial_state(model.GetMyMutableContextFromRoot(root), start)
    for k in range(1, 40):
        simulator.AdvanceTo((k + 0.5) * PERIOD)
        context = simulator.get_context()
        expected = continuous.get_output_port().Eval(
            continuous.GetMyContextFromRoot(context)
        )
        # x̄(t_k), held since t_k; the continuous model has moved on by
        # half a period, so compare with a fresh integration to t_k.
        held = sampled.get_output_port().Eval(
            sampled.GetMyContextFromRoot(context)
        )
        a_bar, b_bar = continuous.state_space()
        derivative = a_bar @ expected + b_bar @ hold.get_output_port().Eval(
            hold.GetMyContextFromRoot(context)
        )
        assert np.abs(held - expected).max() < np.abs(derivative).max() * PERIOD
    # At a tick exactly (the next update not yet applied), they agree.
    simulator.AdvanceTo(0.04)
    context = simulator.get_context()
    np.testing.assert_allclose(
        sampled.GetOutputPort("state_at_tick").Eval(
            sampled.GetMyContextFromRoot(context)
        ),
        continuous.get_output_port().Eval(
            continuous.GetMyContextFromRoot(context)
        ),
        atol=1e-9,
    )


def test_identifier_loop_meets_the_analytic_bound():
    # Velocity sampled, torque one period late: the loop is
    # e_(k+1) = e_k − g e_(k−1), z² − z + g = 0, stable iff g < 1.
    servo = ServoConfig(latency_s=PERIOD, velocity="measured")
    assert identifier_loop_damping(0.98, servo) >= 0.0
    assert identifier_loop_damping(1.02, servo) < 0.0
    # No latency, sampled velocity: e_(k+1) = (1 − g) e_k, stable iff g < 2.
    servo = ServoConfig(latency_s=0.0, velocity="measured")
    assert identifier_loop_damping(1.98, servo) >= 0.0
    assert identifier_loop_damping(2.02, servo) < 0.0


def test_servo_gains_follow_the_delay():
    params = load_controller_params()
    auxiliary = params.auxiliary
    robot = ServoConfig()
    limit, limit_near = servo_prediction_gain_limits(auxiliary, robot)
    # λLT away from the limits, λ(L_c + max(κ_v, 2κ_p))T near them: the
    # largest loop gain with ζ ≥ 0.45.
    layer = auxiliary.constraint_layer
    layer_rate = max(layer.velocity_rate, 2 * layer.position_rate)
    assert layer_rate == 40.0
    assert limit_near == pytest.approx(limit - layer_rate)
    loop_gain = auxiliary.inertia_ratio_max * limit * PERIOD
    assert loop_gain == pytest.approx(largest_loop_gain(robot, 0.45))
    assert identifier_loop_damping(loop_gain, robot) == pytest.approx(
        0.45, abs=1e-6
    )
    longer, _ = servo_prediction_gain_limits(
        auxiliary, dataclasses.replace(robot, latency_s=0.003)
    )
    assert 0.0 < longer < limit < auxiliary.prediction_gain
    tuned = servo_controller_params(params, robot)
    assert tuned.auxiliary.prediction_gain == pytest.approx(limit)
    layer = tuned.auxiliary.constraint_layer
    assert layer.prediction_gain == pytest.approx(limit_near)
    # The identifier pair keeps ζ = L√λ_min/(2ω) ≥ 0.3 (here it already
    # does with the table's ω = 100 rad/s).
    omega = math.sqrt(tuned.auxiliary.f_network.learning_rate)
    assert limit * math.sqrt(0.37) / (2 * omega) >= 0.3
    slow = servo_controller_params(
        params, dataclasses.replace(robot, latency_s=0.003)
    ).auxiliary
    omega = math.sqrt(slow.f_network.learning_rate)
    assert slow.prediction_gain * math.sqrt(0.37) / (2 * omega) == (
        pytest.approx(0.3)
    )
    # The speed margin: the arm runs ahead by d/(λ_min (L_c + 2κ_p)).
    margin = 14.0 / (0.37 * (limit_near + layer_rate))
    assert tuned.mpc.velocity_margin_rad_s == pytest.approx(margin)
    assert layer.velocity_margin_rad_s == pytest.approx(margin)
    assert servo_speed_margin(tuned.auxiliary, 0.0) == pytest.approx(margin)
    assert params.auxiliary.constraint_layer.velocity_margin_rad_s == 0.05
    assert servo_controller_params(params, None) is params


def test_barriers_too_fast_for_the_delay_are_scaled_down():
    # At 3 ms latency the barriers' 2κ_p = 40 1/s would leave L_c 14 of
    # the 54 1/s the loop allows: κ_v and κ_p are scaled to 0.4 of it.
    params = load_controller_params()
    servo = ServoConfig(latency_s=0.003)
    tuned = servo_controller_params(params, servo)
    budget, _ = servo_prediction_gain_limits(params.auxiliary, servo)
    layer = tuned.auxiliary.constraint_layer
    assert 2 * layer.position_rate == pytest.approx(0.4 * budget)
    assert layer.velocity_rate / layer.position_rate == pytest.approx(1.5)
    assert layer.prediction_gain == pytest.approx(0.6 * budget)
    # At 1 ms they fit (40 ≤ 0.4 × 103) and stay as the table has them.
    robot = servo_controller_params(params, ServoConfig()).auxiliary
    assert robot.constraint_layer.velocity_rate == 30.0
    assert robot.constraint_layer.position_rate == 20.0


def test_periods_the_servo_does_not_divide_are_refused():
    params = load_controller_params()
    with pytest.raises(ConfigError, match="mpc.period_s .* servo.period_s"):
        servo_controller_params(params, ServoConfig(period_s=0.004))
    params.auxiliary.node_growth_period_s = 0.0105
    with pytest.raises(ConfigError, match="node_growth_period_s"):
        servo_controller_params(params, ServoConfig())


# A torque-controlled arm: 1 kHz, 1 ms latency, 6e-6 rad encoders, the
# velocity differentiated and low-passed at 200 Hz (the defaults).
ROBOT = ServoConfig()


@pytest.mark.slow
def test_sm_atmpc_tracks_at_1_khz_with_1_ms_latency():
    scenario = load_scenario("nominal")
    scenario.servo = ROBOT
    result = simulate(scenario, duration_s=3.0)
    metrics = result.metrics
    assert metrics["status"] == "ok"
    assert max(metrics["settling_time_s"]) <= 0.5
    assert max(metrics["rmse_steady_rad"]) <= 1e-3
    assert metrics["max_velocity_violation_rad_s"] == 0.0
    assert metrics["max_position_violation_rad"] == 0.0
    assert metrics["tube_violation_fraction"] == 0.0
    # The torque is constant over each period (the logs every 10 ms are
    # at ticks, so check in the diagram): one run reused is the same run.
    again = simulate(scenario, duration_s=3.0)
    np.testing.assert_array_equal(
        result.logs["actuation"], again.logs["actuation"]
    )


@pytest.mark.slow
def test_the_continuous_gains_are_unstable_with_the_latency(monkeypatch):
    # The design matters: with 2 ms latency the continuous form's L
    # (scheduled up to L_c = 1000 1/s near the limits) breaks the speed
    # limit (0.62 rad/s over on joint 6 in 10 s); the servo gains keep it.
    import drake_smpc.systems.servo_design as servo_design

    scenario = load_scenario("nominal")
    scenario.servo = dataclasses.replace(ROBOT, latency_s=0.002)
    designed = simulate(scenario, duration_s=3.0).metrics
    monkeypatch.setattr(
        servo_design, "servo_controller_params", lambda params, _: params
    )
    naive = simulate(scenario, duration_s=3.0).metrics
    assert designed["status"] == "ok"
    assert designed["max_velocity_violation_rad_s"] == 0.0
    broken = naive["max_velocity_violation_rad_s"]
    assert naive["status"] != "ok" or broken > 0.1


@pytest.mark.slow
def test_the_sampled_loop_is_stable_and_damped_at_1_khz():
    # The one-period map of nominal at 1 kHz with 1 ms latency (delay and
    # sensor states included): every root inside the unit circle, every
    # mode below 100 rad/s with ζ ≥ 0.4 (the acceptance).
    from drake_smpc.studies.sampled_modes import sampled_modes_along_run

    scenario = load_scenario("nominal")
    scenario.servo = ROBOT
    (entry,) = sampled_modes_along_run(
        scenario, load_controller_params(), [1.0], "sm-atmpc"
    )
    assert entry["time_s"] == pytest.approx(1.0005)
    modes = entry["modes"]
    assert len(modes) > 10
    assert max(mode["root_magnitude"] for mode in modes) < 1.0
    slow = [m for m in modes if m["oscillatory"] and m["magnitude"] < 100]
    assert slow and min(m["damping_ratio"] for m in slow) >= 0.4
    # The latency buffer's states are in the map.
    assert any("actuation_latency" in " ".join(m["states"]) for m in modes)


def test_a_discrete_plant_converges_to_the_continuous_one_at_first_order():
    """``plant.time_step_s`` makes the arm a discrete MultibodyPlant (the
    other way to simulate the plant between ticks, docs/method.md §15):
    on the servo loop its q differs from the continuous plant's by O(h),
    ~1e-3 rad at the servo period and a quarter of that at a quarter of
    it, which is why the continuous plant is the default."""
    scenario = load_scenario("nominal")
    scenario.servo = ServoConfig()
    runs = {}
    for step in (0.0, 0.00025, 0.001):
        plant = dataclasses.replace(scenario.plant, time_step_s=step)
        result = simulate(
            dataclasses.replace(scenario, plant=plant), duration_s=1.0
        )
        assert result.closed_loop.plant.time_step() == step
        runs[step] = result.logs["q"]
    fine, coarse = (
        np.abs(runs[step] - runs[0.0]).max() for step in (0.00025, 0.001)
    )
    assert fine < 5e-4
    assert 3.0 < coarse / fine < 5.0


def test_a_discrete_plant_step_must_divide_the_servo_period():
    scenario = load_scenario("nominal")
    scenario.servo = ServoConfig()
    scenario.plant.time_step_s = 0.0015
    with pytest.raises(ConfigError, match=r"plant.time_step_s \(0.0015\) must"):
        scenario.validate(3)
    scenario.plant.time_step_s = math.inf
    with pytest.raises(ConfigError, match="finite"):
        scenario.plant.validate()  # before the plant is built


def test_modes_refuse_a_discrete_plant():
    from drake_smpc.config.loading import load_controller_params
    from drake_smpc.studies.sampled_modes import sampled_modes_along_run

    scenario = load_scenario("nominal")
    scenario.servo = ServoConfig()
    scenario.plant.time_step_s = 0.0005
    with pytest.raises(ConfigError, match="modes need the continuous plant"):
        sampled_modes_along_run(
            scenario, load_controller_params(), [0.1], "sm-atmpc"
        )


def test_annc_in_the_servo_form_is_discrete_forward_euler():
    """ANNC's sampled form holds Ŵ as discrete state: at each tick after
    t = 0, Ŵ_(k+1) = Ŵ_k + T Ŵ̇_k with the continuous form's Ŵ̇ on the held
    inputs (so a latency of 0 is allowed for it)."""
    from drake_smpc.config.loading import load_controller_params
    from drake_smpc.systems.baselines.annc import AdaptiveNnController

    params, effort = load_controller_params().annc, np.array([150, 80, 40.0])
    period = 0.001
    sampled = AdaptiveNnController(params, effort, sample_period_s=period)
    continuous = AdaptiveNnController(params, effort)
    assert sampled.num_continuous_states() == 0
    inputs = {
        "estimated_state": np.array([0.4, 0.1, -0.3, 0.2, -0.1, 0.05]),
        "desired_state": np.array([0.5, 0.0, -0.2, 0.1, 0.1, 0.0]),
        "desired_acceleration": np.array([0.3, -0.2, 0.1]),
    }
    contexts = {}
    for name, system in (("sampled", sampled), ("continuous", continuous)):
        context = system.CreateDefaultContext()
        for port, value in inputs.items():
            system.GetInputPort(port).FixValue(context, value)
        contexts[name] = context
    rates = continuous.EvalTimeDerivatives(contexts["continuous"])
    simulator = Simulator(sampled, contexts["sampled"])
    simulator.AdvanceTo(1.5 * period)  # t = 0 skipped, one step at T
    weights = contexts["sampled"].get_discrete_state(0).CopyToVector()
    np.testing.assert_allclose(
        weights, period * rates.CopyToVector(), rtol=1e-15, atol=0.0
    )
    assert np.any(weights != 0.0)
    # The torque is the continuous form's at the same weights.
    contexts["continuous"].SetContinuousState(weights)
    np.testing.assert_allclose(
        sampled.GetOutputPort("actuation").Eval(contexts["sampled"]),
        continuous.GetOutputPort("actuation").Eval(contexts["continuous"]),
        rtol=1e-15,
        atol=0.0,
    )


def test_the_mpc_solved_between_ticks_is_the_mpc_solved_at_them():
    """``servo.mpc_solve: between_ticks``: each QP is solved half a period
    before its tick from the nominal model's x̄ there, and its τ̄ takes
    effect at the tick. The nominal model does not see the plant, so the
    nominal input and state are the at-tick ones bit for bit, though the
    plant's integrator now also stops between ticks."""
    runs = {}
    for when in ("at_tick", "between_ticks"):
        scenario = load_scenario("nominal")
        scenario.servo = dataclasses.replace(ROBOT, mpc_solve=when)
        runs[when] = simulate(scenario, duration_s=0.3)
    at_tick, between = runs["at_tick"], runs["between_ticks"]
    for key in ("nominal_input", "q_nominal", "v_nominal"):
        np.testing.assert_array_equal(
            between.logs[key], at_tick.logs[key], err_msg=key
        )
    # Solved ahead, the QP of t = 0.3 s is already solved when the run ends.
    solved = between.logs["mpc_solve_at_s"]
    np.testing.assert_array_equal(solved[:-1], at_tick.logs["mpc_solve_at_s"])
    assert solved[-1] == pytest.approx(0.3)
    mpc = between.closed_loop.mpc
    assert mpc.solve_ahead_s == 0.5 * ROBOT.period_s
    np.testing.assert_allclose(
        between.logs["q"], at_tick.logs["q"], rtol=0, atol=1e-6
    )


def test_a_solve_ahead_takes_effect_at_its_tick():
    """Half a period before the MPC's tick Δt the solution waits in the
    pending state; the output switches to it at Δt, not before."""
    scenario = load_scenario("nominal")
    scenario.servo = dataclasses.replace(ROBOT, mpc_solve="between_ticks")
    closed_loop = build_closed_loop(scenario, controller_params_for(scenario))
    mpc = closed_loop.mpc
    simulator = Simulator(closed_loop.diagram)
    simulator.Initialize()
    context = mpc.GetMyContextFromRoot(simulator.get_context())
    period = mpc.qp.period_s
    simulator.AdvanceTo(0.25 * ROBOT.period_s)  # past the solve of t = 0
    first = mpc.GetOutputPort("nominal_input").Eval(context).copy()
    simulator.AdvanceTo(period - 0.25 * ROBOT.period_s)
    np.testing.assert_array_equal(
        mpc.GetOutputPort("nominal_input").Eval(context), first
    )
    pending = context.get_discrete_state(mpc.num_discrete_state_groups() - 1)
    waiting = pending.value()[: mpc.qp.num_joints].copy()
    assert not np.array_equal(waiting, first)
    simulator.AdvanceTo(period + 0.25 * ROBOT.period_s)
    np.testing.assert_array_equal(
        mpc.GetOutputPort("nominal_input").Eval(context), waiting
    )
    with pytest.raises(ConfigError, match="solve_ahead_s"):
        NominalMpc(mpc.qp, np.ones(3), np.ones(3), solve_ahead_s=period)
    with pytest.raises(ConfigError, match="servo.mpc_solve 'sometimes'"):
        ServoConfig(mpc_solve="sometimes").validate()
