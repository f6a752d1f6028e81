"""Every real arm: a Panda-like description as third parties publish one
(examples/panda_like_description: one-sided ranges on joints 4 and 6, a
mimic finger joint, safety_controller tags, package:// meshes with STL
collision meshes, a TCP frame), loaded unedited from YAML and from Python
and driven with the default parameters on joints 2, 4, 6 and on all 7."""

import dataclasses
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.arm.plant import joint_limits, make_arm_plant
from drake_smpc.closed_loop.constructors import make_controller
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.arm import ArmDescription
from drake_smpc.config.loading import controller_params_for, load_scenario_file
from drake_smpc.errors import ConfigError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PACKAGE = EXAMPLES / "panda_like_description"
URDF = PACKAGE / "urdf" / "panda_like.urdf"
MODEL_URL = "package://panda_like_description/urdf/panda_like.urdf"
SCENARIOS = {
    3: EXAMPLES / "panda_like_arm.yaml",
    7: EXAMPLES / "panda_like_arm_all_joints.yaml",
}
ARM_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]


def panda_arm(**changes) -> ArmDescription:
    arm = ArmDescription(
        model_file=MODEL_URL,
        package_xml=[str(PACKAGE / "package.xml")],
        driven_joints=list(ARM_JOINTS),
        tool_frame="panda_hand_tcp",
    )
    return dataclasses.replace(arm, **changes)


def test_the_models_one_sided_ranges_are_the_constraints():
    limits = joint_limits(make_arm_plant(panda_arm()))
    np.testing.assert_array_equal(
        limits.position.lower,
        [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    )
    np.testing.assert_array_equal(
        limits.position.upper,
        [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    )


@pytest.fixture(scope="module", params=[3, 7], ids=["joints 2, 4, 6", "7"])
def yaml_run(request):
    scenario = load_scenario_file(SCENARIOS[request.param])
    return request.param, simulate(scenario)


def test_the_panda_like_arm_tracks_inside_its_ranges(yaml_run):
    num_joints, result = yaml_run
    metrics, logs = result.metrics, result.logs
    assert result.closed_loop.plant.num_actuators() == num_joints
    assert metrics["status"] == "ok"
    assert max(metrics["settling_time_s"]) <= 1.0
    assert max(metrics["rmse_steady_rad"]) <= 1e-3
    assert metrics["max_position_violation_rad"] == 0.0
    assert metrics["max_velocity_violation_rad_s"] == 0.0
    assert metrics["tube_violation_fraction"] == 0.0
    ranges = result.closed_loop.constraints.position_ranges()
    np.testing.assert_array_equal(
        ranges.upper, result.closed_loop.limits.position.upper
    )
    assert np.all(logs["q"] >= ranges.lower[:, None])
    assert np.all(logs["q"] <= ranges.upper[:, None])


@pytest.mark.parametrize("controller", ["sm-atmpc", "cmpc"])
def test_a_reference_through_a_one_sided_end_is_held_inside(controller):
    """Joint 4's reference swings through its upper end −0.07 rad (to
    +0.26) and joint 6's through its lower end −0.0175 (to −0.33): the
    arm stays inside both, and tracks where the reference is inside."""
    scenario = load_scenario_file(SCENARIOS[3])
    scenario.reference.offset = [0.0, -0.5, 0.5]
    scenario.reference.amplitude = [0.3, 0.76, 0.83]
    scenario.reference.phase = [0.0, 0.0, 3.1416]
    scenario.initial_offset = [0.0, -0.1, 0.1]
    result = simulate(scenario, controller=controller, duration_s=4.0)
    metrics, logs = result.metrics, result.logs
    assert metrics["status"] == "ok"
    assert metrics["reference_outside_limits_s"] > 1.0
    assert metrics["max_position_violation_rad"] <= 1e-3
    assert metrics["max_velocity_violation_rad_s"] <= 1e-3
    assert metrics["tube_violation_fraction"] == 0.0
    assert logs["q_d"][1].max() > 0.2 and logs["q"][1].max() < -0.0698
    assert logs["q_d"][2].min() < -0.3 and logs["q"][2].min() > -0.0175 - 1e-3


def test_make_controller_takes_the_ranges_from_the_robot():
    robot = make_arm_plant(panda_arm())
    controller = make_controller(robot, "sm-atmpc")
    qp = controller.mpc.qp
    margin = qp.params.position_margin_rad
    np.testing.assert_allclose(
        qp.tightened_position_ranges.upper[3], -0.0698 - margin
    )
    np.testing.assert_allclose(
        qp.tightened_position_ranges.lower[5], -0.0175 + margin
    )


def test_a_coupled_pair_is_locked_together_or_refused_by_name():
    plant = make_arm_plant(
        panda_arm(
            merge_welded_links=False,
            locked_positions={"panda_finger_joint1": 0.03},
        )
    )
    assert plant.num_constraints() == 0
    context = plant.CreateDefaultContext()
    hand = plant.GetBodyByName("panda_hand").EvalPoseInWorld(context)
    gap = [
        hand.inverse() @ plant.GetBodyByName(name).EvalPoseInWorld(context)
        for name in ("panda_leftfinger", "panda_rightfinger")
    ]
    np.testing.assert_allclose(gap[0].translation()[1], 0.03, atol=1e-12)
    np.testing.assert_allclose(gap[1].translation()[1], -0.03, atol=1e-12)
    for changes, message in (
        (
            {"driven_joints": []},
            "joint 'panda_finger_joint2' mimics 'panda_finger_joint1' (a "
            "coupled pair); coupled joints cannot be driven",
        ),
        (
            {"driven_joints": [*ARM_JOINTS, "panda_finger_joint1"]},
            "joint 'panda_finger_joint2' mimics 'panda_finger_joint1'",
        ),
        (
            {
                "locked_positions": {
                    "panda_finger_joint1": 0.01,
                    "panda_finger_joint2": 0.02,
                }
            },
            "plant.arm.locked_positions: joint 'panda_finger_joint2' mimics "
            "'panda_finger_joint1', so it is locked at 0.01, not 0.02",
        ),
    ):
        with pytest.raises(ConfigError) as error:
            make_arm_plant(panda_arm(**changes))
        assert message in str(error.value)


def _safety_controller_lines() -> list[int]:
    lines = enumerate(URDF.read_text().splitlines(), start=1)
    return [number for number, text in lines if "<safety_controller" in text]


@pytest.mark.parametrize("mass_scale", [1.0, 1.3], ids=["as is", "rewritten"])
def test_parser_warnings_name_the_users_file_and_lines_once(
    tmp_path, package_warnings, mass_scale
):
    """From the file or from the loader's rewritten text (meshes dropped,
    masses scaled): one line per kind of warning, with the user's path and
    the lines of the user's file."""
    copied = tmp_path / "panda_like_description"
    shutil.copytree(PACKAGE, copied)
    arm = panda_arm(package_xml=[str(copied / "package.xml")])
    make_arm_plant(arm, mass_scale=mass_scale)
    make_arm_plant(arm, mass_scale=mass_scale)
    lines = package_warnings()
    safety = [line for line in lines if "'safety_controller'" in line]
    assert len(safety) == 1, lines
    path = copied / "urdf" / "panda_like.urdf"
    numbers = ", ".join(map(str, _safety_controller_lines()))
    assert safety[0].startswith(f"{path} (7 lines: {numbers}): ")
    assert not any("<literal-string>" in line for line in lines)


def test_a_package_name_that_does_not_match_lists_the_names_given(tmp_path):
    copied = tmp_path / "franka_description"
    shutil.copytree(PACKAGE, copied)
    xml = copied / "package.xml"
    renamed = "<name>franka_description</name>"
    xml.write_text(re.sub(r"<name>.*</name>", renamed, xml.read_text()))
    with pytest.raises(ConfigError) as error:
        make_arm_plant(panda_arm(package_xml=[str(xml)]))
    assert "unknown package 'panda_like_description'" in str(error.value)
    assert "(the packages given are named: franka_description)" in str(
        error.value
    )


def test_a_margin_that_leaves_no_room_names_the_joints(tmp_path):
    path = tmp_path / "narrow.yaml"
    text = SCENARIOS[3].read_text().replace(
        "initial_offset: [0.1, -0.1, 0.1]",
        "initial_offset: [0.1, 0.0, 0.1]\n"
        "constraints: {position_rad: [1.5, [-0.15, -0.07], [0.0, 3.0]]}",
    )
    text = text.replace("offset: [0.0, -1.9, 1.9]", "offset: [0.0, -0.11, 1.9]")
    package = PACKAGE / "package.xml"
    path.write_text(
        text.replace("[panda_like_description/package.xml]", f"[{package}]")
    )
    scenario = load_scenario_file(path)
    with pytest.raises(ConfigError) as error:
        simulate(scenario, duration_s=0.1)
    message = str(error.value)
    assert "leave no room inside the limits of panda_joint4 (range " in message
    assert "panda_joint2" not in message and "panda_joint6" not in message


def _stretched_shoulder_scenario():
    """A drawn case of the constraint study (seed 7, draw 157): the
    shoulder swings down through its limit with the arm stretched and a
    1.66 kg payload, 6 % heavier than the model, gravity compensated at
    83 %; braking there takes most of joint 2's 87 N·m against gravity."""
    scenario = load_scenario_file(SCENARIOS[3])
    scenario.reference.offset = [0.0, -1.5708, 1.8675]
    scenario.reference.amplitude = [2.2206, 1.6586, 2.5846]
    scenario.reference.frequency_hz = 0.18849
    scenario.reference.phase = [1.1671, 4.1220, 5.6209]
    scenario.initial_offset = [-0.3493, 0.01295, 0.1282]
    scenario.plant.payload_kg = 1.66
    scenario.plant.mass_scale = 1.058
    scenario.plant.damping_scale = 1.4
    scenario.plant.gravity_compensation = 0.8314
    return scenario


def test_a_nominal_input_sized_over_the_ranges_brakes_a_weak_shoulder():
    """ū sized at q_d(0) (8.4 rad/s²) asks the stretched shoulder for more
    deceleration than its effort leaves after gravity: it runs 0.47 rad
    past its range. Sized over the ranges after gravity
    (``joint_ranges``: 2.0 rad/s²) the nominal brakes earlier and the arm
    keeps the range."""
    scenario = _stretched_shoulder_scenario()
    params = controller_params_for(scenario)
    before = simulate(scenario, params, duration_s=4.0)
    assert before.metrics["max_position_violation_rad"] > 0.1
    params.mpc.max_nominal_input_configurations = "joint_ranges"
    after = simulate(scenario, params, duration_s=4.0)
    u_bars = [
        run.closed_loop.mpc.qp.params.max_nominal_input
        for run in (before, after)
    ]
    assert u_bars[1] < 0.3 * u_bars[0]
    assert after.metrics["max_position_violation_rad"] <= 1e-3
    assert after.metrics["max_velocity_violation_rad_s"] <= 1e-3
    assert after.metrics["tube_violation_fraction"] == 0.0


def test_a_model_with_constraints_other_than_mimics_is_refused():
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import SpatialInertia

    from drake_smpc.arm.couplers import release_couplings

    plant = MultibodyPlant(time_step=0.0)
    bodies = [
        plant.AddRigidBody(name, SpatialInertia.SolidSphereWithMass(1, 0.1))
        for name in ("a", "b")
    ]
    plant.AddDistanceConstraint(bodies[0], [0, 0, 0], bodies[1], [0, 0, 0], 1)
    with pytest.raises(ConfigError) as error:
        release_couplings(plant, [], URDF)
    assert str(error.value) == (
        f"{URDF}: the model has 1 constraint(s) but 0 mimic joint(s); a "
        "driven arm keeps no constraints other than coupled (mimic) joints"
    )


def test_the_descriptions_position_limits_take_ranges_too():
    arm = panda_arm(
        driven_joints=["panda_joint2", "panda_joint4", "panda_joint6"],
        position_limit_rad=[1.5, [-2.5, -0.5], [0.5, 3.0]],
    )
    limits = joint_limits(make_arm_plant(arm)).position
    np.testing.assert_array_equal(limits.lower, [-1.5, -2.5, 0.5])
    np.testing.assert_array_equal(limits.upper, [1.5, -0.5, 3.0])
    with pytest.raises(ConfigError) as error:
        make_arm_plant(
            dataclasses.replace(arm, position_limit_rad=[1.5, [1, 0], 2])
        )
    assert str(error.value) == (
        "plant.arm.position_limit_rad[1] must have lower < upper, got [1, 0]"
    )


def test_a_chain_of_mimics_is_locked_leaders_first():
    from drake_smpc.arm.couplers import Coupling, locked_coupled_positions

    chain = [Coupling("j3", "j2", 2.0, 0.0), Coupling("j2", "j1", 1.0, 0.5)]
    positions = locked_coupled_positions(chain, set(), {"j1": 0.1}, URDF)
    assert positions == pytest.approx({"j1": 0.1, "j2": 0.6, "j3": 1.2})
    cycle = [Coupling("a", "b"), Coupling("b", "a")]
    with pytest.raises(ConfigError, match="mimic joints form a cycle: a, b"):
        locked_coupled_positions(cycle, set(), {}, URDF)


def test_model_text_edits_keep_every_line_and_every_tag_whole():
    from drake_smpc.arm.model_text import edited, elements, start_tag

    data = (
        b'<robot name="r>x">\n  <link name="a"/>\n  <link\n    name="b">'
        b'\n    <visual>\n      <mesh filename="m &amp; n.obj"/>\n'
        b"    </visual>\n  </link>\n</robot>\n"
    )
    found = {
        (e.tag, e.attributes.get("name")): e for e in elements(data, URDF)
    }
    robot, first = found[("robot", "r>x")], found[("link", "a")]
    assert data[robot.start : robot.start_tag_end] == b'<robot name="r>x">'
    assert data[first.start : first.end] == b'<link name="a"/>'
    second = found[("link", "b")]
    assert data[second.start : second.start_tag_end] == b'<link\n    name="b">'
    assert data[second.end - 7 : second.end] == b"</link>"
    visual = found[("visual", None)]
    mesh = found[("mesh", None)]
    assert mesh.attributes["filename"] == "m & n.obj"
    text = edited(
        data,
        [
            (visual.start, visual.end, b""),
            (
                second.start,
                second.start_tag_end,
                start_tag(second, data, {"name": "c"}),
            ),
        ],
    )
    assert text.count(b"\n") == data.count(b"\n")
    assert b"visual" not in text and b'<link name="c">' in text
    lines = text.decode().splitlines()
    assert lines[-2:] == ["  </link>", "</robot>"]


def test_the_model_payloads_gravity_is_a_payload_bodys():
    from drake_smpc.arm.model_loading import tool_body
    from drake_smpc.systems.auxiliary.inertia import ConfigurationInertia

    arm = panda_arm()
    bare, loaded = make_arm_plant(arm), make_arm_plant(arm, payload_kg=1.5)
    model = ConfigurationInertia(bare, 7, tool_body(bare, arm.tool_frame), 1.5)
    context = loaded.CreateDefaultContext()
    limits = joint_limits(bare).position
    for positions in np.random.default_rng(4).uniform(
        limits.lower, limits.upper, (5, 7)
    ):
        loaded.SetPositions(context, positions)
        np.testing.assert_allclose(
            model.gravity_at(positions),
            loaded.CalcGravityGeneralizedForces(context),
            atol=1e-9,
        )
