"""Constraints as ranges [lower, upper] (config/joint_ranges.py): the YAML
forms, the MPC's rows, the barriers, the metrics and the draws on
one-sided ranges and on a joint without a range; the symmetric case is
the paper's box, bit for bit."""

import copy

import numpy as np
import pytest

from drake_smpc.closed_loop.metrics import compute_metrics
from drake_smpc.config.joint_ranges import PositionRanges, sampled_span
from drake_smpc.config.loading import (
    PARAMS_DIRECTORY,
    load_controller_params,
    load_scenario_file,
)
from drake_smpc.errors import ConfigError
from drake_smpc.studies.sweep.draws import ReferenceDraw, draw_reference
from drake_smpc.systems.auxiliary.law import barrier_bounds
from drake_smpc.systems.hofa_model import hofa_state_space
from drake_smpc.systems.mpc.formulations import ConstrainedMpcQp, SlidingModeQp
from drake_smpc.systems.mpc.preview import ReferencePreview

# Panda-like ranges: joint 4's and joint 6's are one-sided.
RANGES = PositionRanges(
    lower=np.array([-1.7628, -3.0718, -0.0175]),
    upper=np.array([1.7628, -0.0698, 3.7525]),
)
SPEEDS = np.array([2.175, 2.175, 2.61])
SLIDING_GAIN = np.array([8.0, 6.0, 10.0])


def _scenario_file(tmp_path, constraints: str):
    path = tmp_path / "scenario.yaml"
    path.write_text(f"name: ranges\nconstraints: {constraints}\n")
    return load_scenario_file(path)


def test_yaml_takes_a_limit_or_a_pair_per_joint(tmp_path):
    scenario = _scenario_file(
        tmp_path,
        "{position_rad: [1.5, [-3.07, -0.07], [-.inf, .inf]], "
        "velocity_rad_s: [1, 2, 3]}",
    )
    ranges = scenario.constraints.position_ranges()
    np.testing.assert_array_equal(ranges.lower, [-1.5, -3.07, -np.inf])
    np.testing.assert_array_equal(ranges.upper, [1.5, -0.07, np.inf])
    assert ranges.bounded.tolist() == [True, True, False]
    assert ranges.entries() == [1.5, [-3.07, -0.07], np.inf]


@pytest.mark.parametrize(
    "entry, message",
    [
        ("[1]", "'constraints.position_rad[1]' must be a limit or a pair"),
        ("[1, 2, 3]", "must be a limit or a pair [lower, upper] of numbers"),
        ("[2, 1]", "constraints.position_rad[1] must have lower < upper, "
         "got [2, 1]"),
        ("-1.5", "must have lower < upper, got [1.5, -1.5]"),
        ("x", "'constraints.position_rad[1]' must be a limit or a pair"),
    ],
)  # fmt: skip
def test_a_bad_range_is_one_line_naming_its_joint(tmp_path, entry, message):
    with pytest.raises(ConfigError) as error:
        scenario = _scenario_file(
            tmp_path, f"{{position_rad: [1.5, {entry}, 2.0]}}"
        )
        scenario.validate(3)
    assert message in str(error.value)
    assert "\n" not in str(error.value)


def test_the_symmetric_case_is_the_papers_box_bit_for_bit():
    """−(q − δ) and −q + δ are the same double, so tightened symmetric
    ranges are exactly the box the code wrote before ranges."""
    generator = np.random.default_rng(3)
    limits = generator.uniform(0.1, 4.0, 1000)
    margins = generator.uniform(0.0, 0.09, 1000)
    tightened = PositionRanges.symmetric(limits).tightened(margins)
    np.testing.assert_array_equal(tightened.upper, limits - margins)
    np.testing.assert_array_equal(tightened.lower, -(limits - margins))
    positions = generator.uniform(-5, 5, (1000, 7))
    excess = PositionRanges.symmetric(limits).excess(positions)
    np.testing.assert_array_equal(
        excess, np.maximum(np.abs(positions) - limits[:, None], 0.0)
    )


def _qps(ranges, params_file="controllers.yaml", cmpc=False, soft=False):
    """The QP on ``ranges`` and on the same ranges moved to be symmetric
    about zero. With a0 = 0 the nominal model does not see where q is, so
    the two are one problem in shifted coordinates."""
    params = load_controller_params(PARAMS_DIRECTORY / params_file)
    params.mpc.soft_constraints = soft
    a_bar, b_bar = hofa_state_space(np.zeros(3), np.full(3, 2.0))
    center = ranges.center
    centered = PositionRanges(ranges.lower - center, ranges.upper - center)

    def make(position_ranges):
        if cmpc:
            return ConstrainedMpcQp(
                a_bar, b_bar, copy.deepcopy(params.mpc), params.cmpc["cmpc"],
                position_ranges, SPEEDS,
            )  # fmt: skip
        return SlidingModeQp(
            a_bar, b_bar, copy.deepcopy(params.mpc), SLIDING_GAIN,
            position_ranges, SPEEDS,
        )  # fmt: skip

    return make(ranges), make(centered), center


@pytest.mark.parametrize(
    "params_file, cmpc, soft",
    [
        ("controllers.yaml", False, False),
        ("controllers.yaml", True, False),
        ("controllers.yaml", False, True),
        ("jerk-bound.yaml", False, False),
        ("reconstruction-v1.yaml", False, False),
        ("reconstruction-v1.yaml", True, False),
    ],
    ids=["sm-atmpc", "cmpc", "soft rows", "jerk rows", "v1 box", "v1 cmpc"],
)
def test_one_sided_ranges_are_the_box_moved_to_their_middle(
    params_file, cmpc, soft
):
    """The QP's box, braking, approach and jerk rows on one-sided ranges:
    the same inputs, jerk-row steps and constant-input box (the fallback's
    set) as the symmetric problem in shifted coordinates, and the
    predicted q̄ inside [lower + δ_q, upper − δ_q], at states pressed
    against either end of each range."""
    qp, centered, center = _qps(RANGES, params_file, cmpc, soft)
    lower, upper = qp.tightened_state_range
    generator = np.random.default_rng(5)
    for case in range(12):
        side = 1.0 if case % 2 else -1.0
        end = np.where(side > 0, upper[:3], lower[:3])
        distance = generator.uniform(0.05, 0.2, 3)
        q = end - side * distance
        # Inside the braking rows' set: q + c q̇ within the range.
        v = side * generator.uniform(0.0, 0.8, 3) * np.minimum(
            distance / qp.braking_coefficient, 0.6
        )
        state = np.concatenate([q, v])
        target = np.concatenate([q + side * 0.5, np.zeros(3)])
        shift = np.concatenate([center, np.zeros(3)])
        solutions = []
        for problem, offset in ((qp, np.zeros(6)), (centered, shift)):
            steps = problem.num_steps
            reference = ReferencePreview(
                states=np.tile(target - offset, (steps, 1)).T,
                feedforward=np.zeros((3, steps)),
                current_state=target - offset,
            )
            problem.update(state - offset, np.zeros(6), reference)
            solutions.append(problem.solve())
        assert solutions[0].success and solutions[1].success
        np.testing.assert_allclose(
            solutions[0].inputs, solutions[1].inputs, atol=2e-4
        )
        np.testing.assert_allclose(
            qp.rate_steps(state), centered.rate_steps(state - shift),
            rtol=1e-9, atol=1e-9,
        )  # fmt: skip
        np.testing.assert_allclose(
            qp.constant_input_bounds(state),
            centered.constant_input_bounds(state - shift),
            rtol=1e-9, atol=1e-9,
        )  # fmt: skip
        predicted = qp.predicted_states(state, solutions[0].inputs)
        assert np.all(predicted >= lower[:, None] - 1e-6)
        assert np.all(predicted <= upper[:, None] + 1e-6)


def test_a_joint_without_a_range_has_no_position_rows():
    """q̄ = 40 rad on a continuous joint is feasible and followed; the
    bounded joints keep their rows."""
    ranges = PositionRanges(
        np.array([-np.inf, -3.0718, -0.0175]),
        np.array([np.inf, -0.0698, 3.7525]),
    )
    qp, _, _ = _qps(ranges)
    lower, upper = qp.tightened_state_range
    assert lower[0] == -np.inf and upper[0] == np.inf
    state = np.array([40.0, -1.5, 1.5, 0.0, 0.0, 0.0])
    target = np.array([41.0, -1.5, 1.5, 0.0, 0.0, 0.0])
    reference = ReferencePreview(
        states=np.tile(target, (qp.num_steps, 1)).T,
        feedforward=np.zeros((3, qp.num_steps)),
        current_state=target,
    )
    qp.update(state, np.zeros(6), reference)
    solution = qp.solve()
    assert solution.success
    assert solution.inputs[0] > 1.0  # it accelerates towards 41 rad
    low, high = qp.constant_input_bounds(state)
    assert np.all(np.isfinite(low)) and np.all(np.isfinite(high))


def test_the_barriers_on_a_range_are_the_symmetric_ones_moved():
    """barrier_bounds on [lower, upper] at q equals barrier_bounds on the
    centered range at q − center; an unbounded side has no bound."""
    generator = np.random.default_rng(8)
    for _ in range(200):
        low_end, high_end = np.sort(generator.uniform(-3.5, 3.5, 2))
        center = 0.5 * (low_end + high_end)
        q, v = generator.uniform(-4.0, 4.0), generator.uniform(-2.0, 2.0)
        bounds = barrier_bounds(q, v, low_end, high_end, 2.0, 30.0, 20.0)
        half = high_end - center
        moved = barrier_bounds(q - center, v, -half, half, 2.0, 30.0, 20.0)
        np.testing.assert_allclose(bounds, moved, rtol=1e-9, atol=1e-8)
    low, high = barrier_bounds(0.3, 0.2, -np.inf, np.inf, 2.0, 30.0, 20.0)
    assert (low, high) == pytest.approx((-66.0, 54.0))


def test_metrics_measure_each_side_of_a_range():
    time = np.linspace(0.0, 1.0, 11)
    q = np.zeros((3, 11))
    q[0] = 0.0
    q[1] = -0.05  # 0.0198 beyond joint 4's upper end −0.0698
    q[2] = -0.03  # 0.0125 below joint 6's lower end −0.0175
    logs = {
        "time": time, "q": q, "v": np.zeros((3, 11)), "q_d": q * 0.0 - 1.0,
        "v_d": np.zeros((3, 11)), "actuation": np.zeros((3, 11)),
    }  # fmt: skip
    metrics = compute_metrics(logs, RANGES, SPEEDS, 1.0)
    assert metrics["max_position_violation_rad"] == pytest.approx(0.0198)
    # q_d = −1 lies outside joint 6's range [−0.0175, 3.7525] all along.
    assert metrics["reference_outside_limits_s"] == pytest.approx(1.1)


def test_drawn_references_sit_in_the_middle_of_one_sided_ranges():
    generator = np.random.default_rng(2)
    draw = ReferenceDraw()
    half = (RANGES.upper - RANGES.lower) / 2 - draw.position_margin_rad
    for _ in range(50):
        reference = draw_reference(draw, generator, RANGES, SPEEDS)
        offset = np.asarray(reference.offset)
        room = np.maximum(half - np.asarray(reference.amplitude), 0.0)
        assert np.all(np.abs(offset - RANGES.center) <= room + 1e-12)
    # Open sides: 2π beyond the finite end, ±π with no end at all.
    open_sides = PositionRanges(
        np.array([-np.inf, -np.inf, 0.5]), np.array([np.inf, -0.07, np.inf])
    )
    lower, upper = sampled_span(open_sides)
    np.testing.assert_allclose(lower, [-np.pi, -0.07 - 2 * np.pi, 0.5])
    np.testing.assert_allclose(upper, [np.pi, -0.07, 0.5 + 2 * np.pi])
    for _ in range(50):
        reference = draw_reference(draw, generator, open_sides, SPEEDS)
        offset = np.asarray(reference.offset)
        assert np.all((offset >= lower) & (offset <= upper))


CONTINUOUS_ARM = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0.2 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" iyy="0.03" izz="0.03" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
      <inertia ixx="0.005" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="turntable" type="continuous">
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit effort="40" {velocity}/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/><axis xyz="0 0 1"/>
    <origin xyz="0.4 0 0"/>
    <limit lower="-1.5" upper="1.5" effort="20" velocity="2.0"/>
  </joint>
</robot>
"""


def _continuous_scenario(tmp_path, velocity='velocity="2.0"'):
    (tmp_path / "two_link.urdf").write_text(
        CONTINUOUS_ARM.format(velocity=velocity)
    )
    (tmp_path / "scenario.yaml").write_text(
        "name: continuous\n"
        "duration_s: 6.0\n"
        "controller_params: any-arm.yaml\n"
        "plant: {arm: {model_file: two_link.urdf}, gravity_compensation: 1.0}\n"
        "reference: {offset: [5.0, 0.0], amplitude: [4.0, 0.5], "
        "frequency_hz: 0.05, phase: [0.0, 0.0]}\n"
        "initial_offset: [0.05, 0.05]\n"
    )
    return load_scenario_file(tmp_path / "scenario.yaml")


def test_a_continuous_joint_turns_past_a_full_turn(tmp_path):
    """A joint without a range follows q_d over [1, 9] rad (no position
    rows, no position barrier); its speed limit and the other joint's
    range still hold."""
    from drake_smpc.closed_loop.simulation import simulate

    result = simulate(_continuous_scenario(tmp_path))
    metrics, logs = result.metrics, result.logs
    ranges = result.closed_loop.constraints.position_ranges()
    assert ranges.bounded.tolist() == [False, True]
    assert metrics["status"] == "ok"
    assert logs["q"][0].max() > 2.0 * np.pi
    assert max(metrics["rmse_steady_rad"]) <= 1e-3
    assert metrics["max_position_violation_rad"] == 0.0
    assert metrics["max_velocity_violation_rad_s"] == 0.0
    assert metrics["tube_violation_fraction"] == 0.0


def test_a_joint_without_a_speed_limit_needs_one(tmp_path):
    from drake_smpc.closed_loop.simulation import simulate

    scenario = _continuous_scenario(tmp_path, velocity="")
    with pytest.raises(ConfigError) as error:
        simulate(scenario, duration_s=0.1)
    assert str(error.value) == (
        "joint(s) turntable have no velocity limit in the model; give "
        "constraints.velocity_rad_s"
    )
