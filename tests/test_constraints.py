"""The constraint guarantee (docs/method.md §14.5): its premise (the
nominal stays feasible inside its tightened limits, the barriers and the
torque allocation do what they claim) and its conclusion (the real arm
keeps its limits), on short runs with a reference faster than the limits
and a payload; the policy for references outside the limits."""

from pathlib import Path

import numpy as np
import pytest

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import (
    PARAMS_DIRECTORY,
    controller_params_for,
    load_controller_params,
    load_scenario,
)
from drake_smpc.config.scenario import Sinusoid
from drake_smpc.errors import ConfigError
from drake_smpc.studies.sweep.run import _drawn_scenario
from drake_smpc.studies.sweep.specs import draw_runs
from drake_smpc.systems.auxiliary.law import (
    allocate_torque,
    barrier_bounds,
    scheduled_prediction_gain,
)

UNGUARDED = PARAMS_DIRECTORY / "v2-unguarded.yaml"
LOW_GAIN_LAYER = PARAMS_DIRECTORY / "v2-guarded-L300.yaml"
STUDY_SCENARIO = str(
    Path(__file__).parents[1] / "docs" / "experiments" / "constraint-study.yaml"
)
INERTIA = np.array(
    [[4.19, 1.779, 0.406], [1.779, 0.933, 0.236], [0.406, 0.236, 0.08]]
)


def test_velocity_barrier_brakes_past_its_limit():
    # At the barrier's limit the arm may not accelerate outwards; beyond it,
    # it must brake at κ_v times the excess.
    low, high = barrier_bounds(0.0, 1.45, -1.49, 1.49, 1.45, 30.0, 20.0)
    assert high == pytest.approx(0.0) and low == pytest.approx(-87.0)
    _, high = barrier_bounds(0.0, 1.55, -1.49, 1.49, 1.45, 30.0, 20.0)
    assert high == pytest.approx(-3.0)


def test_position_barrier_is_critically_damped_onto_the_limit():
    # a ≤ κ²(q̄ − q) − 2κ q̇ with κ = 20: at 0.1 rad from the limit and
    # 0.5 rad/s outwards the bound is 400·0.1 − 40·0.5 = 20 rad/s².
    _, high = barrier_bounds(1.39, 0.5, -1.49, 1.49, 10.0, 30.0, 20.0)
    assert high == pytest.approx(20.0)
    low, _ = barrier_bounds(-1.39, -0.5, -1.49, 1.49, 10.0, 30.0, 20.0)
    assert low == pytest.approx(-20.0)


def test_barriers_admit_every_nominal_motion():
    # The nominal (braking rows, approach rows, |τ̄| ≤ ū) never asks for
    # more than the barriers allow, so the layer does not bind while the
    # arm follows it (§14.5): sample the nominal's feasible set.
    params = load_controller_params()
    mpc, layer = params.mpc, params.auxiliary.constraint_layer
    q_nominal = 1.5 - mpc.position_margin_rad
    v_nominal = 1.5 - mpc.velocity_margin_rad_s
    q_bar = 1.5 - layer.position_margin_rad
    v_bar = 1.5 - layer.velocity_margin_rad_s
    slope = v_nominal / mpc.max_nominal_input
    generator = np.random.default_rng(0)
    for sample in range(2000):
        v = generator.uniform(-v_nominal, v_nominal)
        q = generator.uniform(-q_nominal, q_nominal - max(slope * v, 0.0))
        if sample % 2 and v > 0:  # on the braking boundary itself
            q = q_nominal - slope * v
        allowed = min(
            mpc.max_nominal_input,
            mpc.velocity_approach_rate * (v_nominal - v),
        )
        _, high = barrier_bounds(
            q, v, -q_bar, q_bar, v_bar, layer.velocity_rate,
            layer.position_rate,
        )
        # Inside, the nominal accelerates by at most min(ū, κ_n(q̄̇ − q̇));
        # on the braking boundary q + c q̇ = q̄ it brakes at −q̇/c.
        if v > 0 and q + slope * v >= q_nominal - 1e-6:
            allowed = -v / slope
        assert high >= allowed - 1e-9


def test_allocation_keeps_the_free_joints_acceleration():
    acceleration = np.array([40.0, 5.0, -3.0])  # the shoulder asks too much
    learned = np.array([10.0, 2.0, 0.5])
    lower, upper = -np.array([150.0, 80.0, 40.0]), np.array([150, 80, 40.0])
    torque = np.zeros(3)
    allocate_torque(acceleration, learned, INERTIA, lower, upper, torque)
    assert torque[0] == pytest.approx(150.0)
    realised = np.linalg.solve(INERTIA, torque - learned)
    np.testing.assert_allclose(realised[1:], acceleration[1:], atol=1e-9)
    # Clipping the shoulder alone would have driven the others.
    clipped = np.clip(learned + INERTIA @ acceleration, lower, upper)
    alone = np.linalg.solve(INERTIA, clipped - learned)
    assert np.max(np.abs(alone[1:] - acceleration[1:])) > 1.0
    # Inside the range nothing changes.
    allocate_torque(acceleration / 10, learned, INERTIA, lower, upper, torque)
    np.testing.assert_allclose(
        torque, learned + INERTIA @ (acceleration / 10), atol=1e-12
    )


def test_allocation_saturates_only_the_joint_that_cannot_follow():
    """Seed 13's draw 0 of the constraint study (masses ×1.22, 1.71 kg,
    gravity compensation 0.80) at t = 3.0 s: the shoulder cannot brake
    (its torque at the bound), and with its *commanded* acceleration the
    elbow's torque is also just out of range (63.6 > 63.5 N·m). Saturating
    both at once held the elbow at its bound, 17 N·m more than it needs
    once the shoulder's acceleration is the one it can make, and drove it
    to 6 rad/s past its limit. One joint at a time, the elbow keeps its
    commanded acceleration inside its range."""
    inertia = np.array(
        [[4.319, 1.788, 0.347], [1.788, 0.899, 0.217], [0.347, 0.217, 0.142]]
    )  # M̂ with the default 0.5 kg model payload at that q_d(0)
    acceleration = np.array([16.96, 5.7, 9.82])
    learned = np.array([54.12, 26.05, 8.25])
    lower = np.array([-201.07, -96.53, -42.4])
    upper = np.array([98.93, 63.47, 37.6])
    assert (learned + inertia @ acceleration)[1] > upper[1]
    torque = np.zeros(3)
    allocate_torque(acceleration, learned, inertia, lower, upper, torque)
    assert torque[0] == pytest.approx(upper[0])
    assert lower[1] < torque[1] < upper[1] - 10.0
    realised = np.linalg.solve(inertia, torque - learned)
    np.testing.assert_allclose(realised[1:], acceleration[1:], atol=1e-9)
    assert realised[0] < acceleration[0]


def _fast_scenario(speed_ratio: float = 1.3):
    """A reference faster than the velocity limits (the speed-ratio peak
    on every joint), a 1.5 kg payload, start offsets; 1 s at 1 ms logs."""
    scenario = load_scenario("nominal")
    scenario.duration_s = 1.0
    scenario.log_period_s = 0.001
    frequency = 0.37
    velocity = np.asarray(scenario.constraints.velocity_rad_s)
    amplitude = speed_ratio * velocity / (2 * np.pi * frequency)
    scenario.reference = Sinusoid(
        offset=[0.5, -0.13, -0.02],
        amplitude=amplitude.tolist(),
        frequency_hz=frequency,
        phase=[0.66, 1.11, 0.03],
    )
    scenario.initial_offset = [-0.14, -0.23, -0.05]
    scenario.plant.payload_kg = 1.5
    return scenario


def test_fast_reference_with_payload_keeps_the_limits():
    scenario = _fast_scenario()
    result = simulate(scenario)
    logs, metrics = result.logs, result.metrics
    qp = result.closed_loop.mpc.qp
    n = 3
    # Premise: the nominal never leaves its tightened limits.
    assert metrics["mpc_failures"] == 0
    tight = qp.tightened_state_range[1]
    assert np.all(np.abs(logs["v_nominal"]) <= tight[n:, None] + 1e-6)
    assert np.all(np.abs(logs["q_nominal"]) <= tight[:n, None] + 1e-6)
    # Conclusion: neither does the arm leave its own.
    assert metrics["max_velocity_violation_rad_s"] <= 1e-3
    assert metrics["max_position_violation_rad"] <= 1e-3
    assert metrics["reference_outside_limits_s"] > 0.5
    effort = result.closed_loop.limits.effort_nm[:, None]
    assert np.all(np.abs(logs["actuation"]) <= effort + 1e-9)


def test_the_same_run_without_the_guarantee_breaks_the_velocity_limit():
    scenario = _fast_scenario()
    result = simulate(
        scenario, params=controller_params_for(scenario, UNGUARDED)
    )
    assert result.metrics["max_velocity_violation_rad_s"] > 0.05


def test_reference_outside_the_limits_is_accepted_with_one_warning(
    package_warnings,
):
    scenario = load_scenario("nominal")
    scenario.reference.amplitude = [1.4, 0.5, 0.4]  # |q_d| up to 1.9 > 1.5
    scenario.duration_s = 0.3
    build_closed_loop(scenario, load_controller_params())
    warning = package_warnings()
    assert len(warning) == 1
    assert "leaves the constraints" in warning[0]
    assert warning[0].startswith("scenario 'nominal'")


def test_a_reference_beyond_only_the_tightened_limits_is_named_so(
    package_warnings,
):
    """Inside the constraints (peak |q̇_d| 0.628 < 0.66 rad/s) but beyond
    the MPC's tightened 0.51: the warning says so and names the margins;
    PD, which has no tightened limits, gets none."""
    scenario = load_scenario("nominal")
    scenario.constraints.velocity_rad_s = [0.66, 0.66, 0.66]
    scenario.duration_s = 2.0
    build_closed_loop(scenario, load_controller_params())
    (warning,) = package_warnings()
    assert "stays inside the constraints but leaves the MPC's tightened " in (
        warning
    )
    assert "mpc.velocity_margin_rad_s 0.15" in warning
    assert "against [0.51, 0.51, 0.51]" in warning
    build_closed_loop(scenario, load_controller_params(), controller="pd")
    assert package_warnings() == [warning]


def test_feasible_reference_gets_no_warning_and_zero_outside_time(
    package_warnings,
):
    result = simulate(load_scenario("nominal"), duration_s=0.2)
    assert package_warnings() == []
    assert result.metrics["reference_outside_limits_s"] == 0.0


def test_identifier_gain_rises_only_near_the_speed_limit():
    # v_b = 1.45, w = 0.2: L = 300 while every joint is below 1.05 rad/s,
    # 1000 once one of them reaches 1.25; one gain for all joints.
    bound = np.full(3, 1.45)

    def gain(*speeds):
        return scheduled_prediction_gain(
            np.array(speeds), bound, 300.0, 1000.0, 0.2
        )

    assert gain(0.6, 0.0, -1.0) == 300.0
    assert gain(0.6, -1.05, 0.0) == pytest.approx(300.0)
    assert gain(0.2, 1.15, -1.1) == pytest.approx(650.0)
    assert gain(-1.25, 0.0, 0.0) == pytest.approx(1000.0)
    assert gain(0.0, 0.0, 1.6) == 1000.0


def test_one_identifier_gain_is_stable_where_per_joint_gains_are_not():
    """ė_p = −M⁻¹M̂ L e_p (docs/method.md §14.5). With one L it is stable
    for every M, M̂ (V = e_pᵀM̂e_p); with per-joint gains diag(L) the
    product of three positive definite matrices may not be: on a payload
    arm of the sweep's class (wrist inertia up, coupling changed), L = 1000
    on the shoulder and wrist and 300 on the elbow gives a mode in the
    right half plane, the 65 Hz oscillation the constraint study's draw 89
    showed with the per-joint schedule."""
    # M̂ = M(q_d(0)) of the nominal arm and M(q) of draw 89's arm (payload
    # 1.81 kg) at t = 0.8 s, from the drawn plant (kg·m²).
    estimate = np.array(
        [
            [3.5311, 1.4124, 0.2198],
            [1.4124, 0.8583, 0.1986],
            [0.2198, 0.1986, 0.0798],
        ]
    )
    arm = np.array(
        [
            [5.4996, 2.8258, 1.0083],
            [2.8258, 1.6798, 0.6469],
            [1.0083, 0.6469, 0.2877],
        ]
    )
    ratio = np.linalg.solve(arm, estimate)
    one_gain = np.linalg.eigvals(-1000.0 * ratio)
    per_joint = np.linalg.eigvals(-ratio @ np.diag([1000.0, 300.0, 1000.0]))
    assert np.all(one_gain.real < 0.0)
    unstable = per_joint[per_joint.real > 0.0]
    assert unstable.size == 2
    assert np.abs(unstable.imag) / (2 * np.pi) == pytest.approx(58.0, abs=1.0)


def _study_draw(index: int, seed: int = 7):
    """Draw ``index`` of the constraint study (draw model ``reference``), as
    docs/experiments/constraint_study.py runs it."""
    from drake_smpc.studies.sweep.draws import load_draw_model

    specs = draw_runs(
        STUDY_SCENARIO,
        index + 1,
        seed,
        ["sm-atmpc"],
        load_draw_model("reference"),
    )
    return _drawn_scenario(specs[index])


def test_a_coupling_transient_keeps_the_limit_with_the_raised_gain():
    """The study's draw 74 (1.64 kg payload, masses ×0.73): at 3.65 s the
    shoulder brakes at ū while the wrist runs at its nominal speed limit;
    M ≠ M̂ couples the braking into the wrist. With L = 300 everywhere
    (params/v2-guarded-L300.yaml) the wrist ran 0.185 rad/s over its limit;
    with the identifier's gain raised near the limit it keeps it."""
    scenario = _study_draw(74)
    assert scenario.plant.payload_kg == pytest.approx(1.639, abs=1e-3)
    guarded = simulate(scenario)
    assert guarded.metrics["max_velocity_violation_rad_s"] <= 1e-3
    assert guarded.metrics["max_position_violation_rad"] <= 1e-3
    assert guarded.metrics["mpc_failures"] == 0
    low_gain = simulate(
        scenario,
        params=controller_params_for(scenario, LOW_GAIN_LAYER),
    )
    assert low_gain.metrics["max_velocity_violation_rad_s"] > 0.1


@pytest.mark.parametrize(
    "index, payload_kg, duration_s", [(89, 1.814, 1.0), (101, 1.91, 1.4)]
)
def test_the_heavy_payload_draws_keep_the_limits(index, payload_kg, duration_s):
    """The study's draws the design of ae533fe failed (docs/method.md
    §14.5). Draw 89: with per-joint identifier gains (1000 on the shoulder
    and wrist near their limits, 300 on the elbow) the arm oscillated at
    ~60 Hz, ±40 N·m, from 0.65 s and left the wrist's limit by 0.038 rad/s
    at 0.82 s. Draw 101: at 1.18 s the shoulder's nominal stepped 0 → ū
    while the wrist ran at its nominal limit, and the coupling took the
    wrist 0.012 rad/s past its limit even with one gain; the jerk rows,
    on near the limits, keep the step from happening."""
    scenario = _study_draw(index)
    assert scenario.plant.payload_kg == pytest.approx(payload_kg, abs=1e-2)
    result = simulate(scenario, duration_s=duration_s)
    assert result.metrics["max_velocity_violation_rad_s"] <= 1e-3
    assert result.metrics["max_position_violation_rad"] <= 1e-3
    # No oscillation: the joint speeds less their 21 ms moving average
    # (1 ms logs) stay below 0.1 rad/s (per-joint gains: 0.21 on draw 89).
    window = np.ones(21) / 21
    wobble = [
        speed - np.convolve(speed, window, mode="same")
        for speed in result.logs["v"]
    ]
    assert np.abs(np.array(wobble)[:, 21:-21]).max() < 0.1


def test_the_model_payload_keeps_the_limit_the_bare_model_breaks():
    """Seed 11's draw 60 (1.96 kg payload, masses ×1.15): at 0.05 s the
    nominal reverses shoulder and elbow from +ū to −ū, every nominal speed
    below 0.85 rad/s (jerk rows off), and M⁻¹M̂ − I couples the reversal
    into the wrist. With M̂ of the bare arm (params/no-payload-model.yaml)
    the wrist ran 0.23 rad/s past its limit at 0.08 s; with the default
    model payload of 0.5 kg (λ of M⁻¹M̂ doubled on the heavy arms) it
    stays 0.18 rad/s inside."""
    scenario = _study_draw(60, seed=11)
    assert scenario.plant.payload_kg == pytest.approx(1.96, abs=1e-2)
    modelled = simulate(scenario, duration_s=0.4)
    assert modelled.metrics["max_velocity_violation_rad_s"] <= 1e-3
    assert modelled.metrics["max_position_violation_rad"] <= 1e-3
    bare = simulate(
        scenario,
        duration_s=0.4,
        params=controller_params_for(
            scenario, PARAMS_DIRECTORY / "no-payload-model.yaml"
        ),
    )
    assert bare.metrics["max_velocity_violation_rad_s"] > 0.1


def test_the_model_payload_enters_the_inertia_estimate():
    """auxiliary.inertia_model_payload_kg: M̂ = M(q_d(0)) of the nominal arm
    with that point mass at the flange (0.5 kg by default), which the drawn arm
    with the same payload and nominal masses has exactly; 0
    (params/no-payload-model.yaml) leaves M̂ the bare arm's."""
    from drake_smpc.arm.plant import make_arm_plant, nominal_mass_matrix

    model = "xmate7pro_like_3dof"
    positions = np.array([0.3, 0.9, -0.4])
    arm = make_arm_plant(model, payload_kg=1.0)
    context = arm.CreateDefaultContext()
    arm.SetPositions(context, positions)
    with_payload = nominal_mass_matrix(model, positions, payload_kg=1.0)
    np.testing.assert_allclose(
        with_payload, arm.CalcMassMatrix(context), rtol=1e-12
    )
    bare = nominal_mass_matrix(model, positions)
    assert with_payload[2, 2] > bare[2, 2] > 0.0
    scenario = load_scenario("nominal")
    bare = PARAMS_DIRECTORY / "no-payload-model.yaml"
    for params, payload_kg in (
        (load_controller_params(), 0.5),
        (load_controller_params(bare), 0.0),
    ):
        assert params.auxiliary.inertia_model_payload_kg == payload_kg
        loop = build_closed_loop(scenario, params)
        q_d0 = loop.reference.value(0.0)[:3, 0]
        np.testing.assert_allclose(
            loop.auxiliary._constants.inertia,
            nominal_mass_matrix(model, q_d0, payload_kg=payload_kg),
            rtol=1e-12,
        )
    params = load_controller_params()
    params.auxiliary.inertia_estimate_kg_m2 = [1.0, 1.0, 1.0]
    with pytest.raises(ConfigError, match="would be ignored"):
        params.validate_tube_mpc(3)
    params.auxiliary.inertia_model_payload_kg = 0.0
    params.validate_tube_mpc(3)


def test_ill_posed_problems_are_still_rejected():
    scenario = load_scenario("nominal")
    scenario.initial_offset = [0.98, 0.0, 0.0]
    with pytest.raises(ConfigError, match="tightened limits"):
        build_closed_loop(scenario, load_controller_params())
    params = load_controller_params()
    params.mpc.velocity_margin_rad_s = 1.6
    with pytest.raises(ConfigError, match="leave no room inside the limits"):
        build_closed_loop(load_scenario("nominal"), params)


def test_constraint_layer_needs_the_acceleration_choices():
    params = load_controller_params()
    params.auxiliary.feedback_units = "torque"
    with pytest.raises(ConfigError, match="constraint_layer needs"):
        params.validate_tube_mpc(3)
    # Without the layer, torque units still need the tube error (v1).
    params.auxiliary.constraint_layer.enabled = False
    with pytest.raises(ConfigError, match="torque with auxiliary.adaptation"):
        params.validate_tube_mpc(3)
    params.auxiliary.adaptation_error = "tube"
    params.validate_tube_mpc(3)


@pytest.mark.parametrize(
    "section, field, value, message",
    [
        ("mpc", "velocity_approach_rate", 40.0, "< mpc.velocity_approach_rate"),
        ("layer", "velocity_margin_rad_s", 0.2, "> mpc.velocity_margin_rad_s"),
        ("layer", "position_rate", 10.0, "binds on the nominal's braking"),
        ("mpc", "position_margin_rad", 0.01, "binds on the nominal's braking"),
    ],
)
def test_a_layer_that_would_bind_on_nominal_motions_gets_a_warning(
    section, field, value, message, package_warnings
):
    """The non-interference rules of docs/method.md §14.5 (κ_p = 10 is the
    value the admit-every-nominal-motion test fails for): one warning line
    at build time; the limits still hold, so the loop is built."""
    assert load_controller_params().non_interference_warnings() == []
    params = load_controller_params()
    target = params.auxiliary.constraint_layer if section == "layer" else (
        params.mpc
    )
    setattr(target, field, value)
    (found,) = params.non_interference_warnings()
    assert message in found
    scenario = load_scenario("nominal")
    build_closed_loop(scenario, params)
    assert package_warnings() == [found]


def test_the_reference_warning_is_told_at_the_users_line():
    """DrakeSmpcWarning points at the first frame outside the package, so
    a user can filter it by module and Python's default filter shows it
    once per line of theirs."""
    import warnings

    from drake_smpc.errors import DrakeSmpcWarning

    scenario = load_scenario("nominal")
    scenario.reference.amplitude = [1.4, 0.5, 0.4]
    scenario.duration_s = 0.3
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        build_closed_loop(scenario, load_controller_params())
    (warning,) = [w for w in caught if w.category is DrakeSmpcWarning]
    assert warning.filename == __file__
