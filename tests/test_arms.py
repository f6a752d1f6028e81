"""Bring your own arm: a description written the way third-party ones are
(examples/six_joint_description: a world joint, massless frames,
package:// meshes with STL collision geometry, no transmissions), loaded
from YAML and from Python, driven on 3 joints and on all 6 with one
parameter file (params/any-arm.yaml)."""

import copy
import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    MultibodyPlant,
)
from pydrake.multibody.tree import BodyIndex, RevoluteJoint, SpatialInertia
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder

from drake_smpc.arm.model_loading import tool_body
from drake_smpc.arm.paper_arm import MODELS_DIRECTORY
from drake_smpc.arm.plant import (
    add_firmware_gravity_compensation,
    joint_limits,
    make_arm_plant,
    populate_arm,
)
from drake_smpc.closed_loop.constructors import make_controller
from drake_smpc.closed_loop.logs import (
    add_loggers,
    logs_from_loggers,
    metrics_from_loggers,
)
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.arm import ArmDescription
from drake_smpc.config.loading import (
    controller_params_for,
    load_controller_params,
    load_scenario_file,
)
from drake_smpc.errors import ConfigError
from drake_smpc.reporting.drawing import diagram_dot
from drake_smpc.systems.auxiliary.inertia import ConfigurationInertia
from drake_smpc.systems.reference import make_reference
from drake_smpc.systems.sources import DesiredTrajectory

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PACKAGE = EXAMPLES / "six_joint_description"
URDF = PACKAGE / "urdf" / "six_joint_arm.urdf"
PITCH_JOINTS = ["shoulder_lift_joint", "elbow_joint", "wrist_1_joint"]
LOCKED = {
    "shoulder_pan_joint": 0.3,
    "wrist_2_joint": 0.5,
    "wrist_3_joint": -0.2,
}
SCENARIOS = {
    3: EXAMPLES / "six_joint_arm.yaml",
    6: EXAMPLES / "six_joint_arm_all_joints.yaml",
}
# The Panda-like arm (tests/test_panda_like.py), for the hand-built loop.
PANDA_SCENARIOS = {
    3: EXAMPLES / "panda_like_arm.yaml",
    7: EXAMPLES / "panda_like_arm_all_joints.yaml",
}


def third_party_arm(**changes) -> ArmDescription:
    arm = ArmDescription(
        model_file="package://six_joint_description/urdf/six_joint_arm.urdf",
        package_xml=[str(PACKAGE / "package.xml")],
        tool_frame="tool0",
    )
    for name, value in changes.items():
        setattr(arm, name, value)
    return arm


def test_a_third_party_description_loads_as_it_comes():
    # World joint, massless base_link/flange/tool0, no <transmission>.
    plant = make_arm_plant(third_party_arm())
    assert plant.num_positions() == plant.num_actuators() == 6
    limits = joint_limits(plant)
    np.testing.assert_array_equal(limits.effort_nm, [150] * 3 + [28] * 3)
    np.testing.assert_array_equal(limits.velocity_rad_s, [3.15] * 6)
    # One actuator per joint, in the velocities' order: B = I.
    np.testing.assert_array_equal(plant.MakeActuationMatrix(), np.eye(6))


def test_unusable_meshes_are_dropped_with_one_warning(
    tmp_path, package_warnings
):
    copied = tmp_path / "six_joint_description"
    shutil.copytree(PACKAGE, copied)
    arm = third_party_arm(package_xml=[str(copied / "package.xml")])
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    populate_arm(plant, arm)
    make_arm_plant(arm)
    lines = package_warnings()
    assert len(lines) == 1, lines
    assert "dropped meshes Drake cannot use: 7 collision (.stl)" in lines[0]
    # The visual meshes (OBJ) stay: the arm is drawn (the base's on the
    # world body, which its welded link merged into).
    bodies = [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())]
    assert sum(len(plant.GetVisualGeometriesForBody(b)) for b in bodies) == 7
    assert plant.num_collision_geometries() == 0


def _kinematics(plant, positions):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, positions)
    tool = plant.GetBodyByName("tool0").EvalPoseInWorld(context)
    return (
        tool.GetAsMatrix4(),
        plant.CalcMassMatrix(context),
        plant.CalcGravityGeneralizedForces(context),
    )


def test_locked_joints_are_welded_at_their_positions():
    full = make_arm_plant(third_party_arm())
    locked = make_arm_plant(
        third_party_arm(driven_joints=PITCH_JOINTS, locked_positions=LOCKED)
    )
    assert locked.num_positions() == 3
    driven = [1, 2, 3]
    for seed in range(5):
        pitch = np.random.default_rng(seed).uniform(-1.5, 1.5, 3)
        all_positions = np.array([0.3, *pitch, 0.5, -0.2])
        pose6, mass6, gravity6 = _kinematics(full, all_positions)
        pose3, mass3, gravity3 = _kinematics(locked, pitch)
        np.testing.assert_allclose(pose3, pose6, atol=1e-12)
        np.testing.assert_allclose(
            mass3, mass6[np.ix_(driven, driven)], atol=1e-12
        )
        np.testing.assert_allclose(gravity3, gravity6[driven], atol=1e-12)


MERGE_CASES = {
    "paper arm, 3 of 7": ArmDescription(
        model_file=str(MODELS_DIRECTORY / "xmate7pro_like_3dof.urdf")
    ),
    "third-party arm, 3 of 6": third_party_arm(
        driven_joints=PITCH_JOINTS, locked_positions=LOCKED
    ),
    "third-party arm, 6 of 6": third_party_arm(),
}


def _drawn_arm(arm: ArmDescription):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    populate_arm(plant, arm)
    diagram = builder.Build()
    return diagram, plant, scene_graph


def _geometry_poses(diagram, plant, scene_graph, positions) -> np.ndarray:
    """Every illustration geometry's world position and rotation, sorted."""
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyContextFromRoot(context), positions)
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    inspector = query.inspector()
    rows = []
    for geometry in inspector.GetAllGeometryIds(Role.kIllustration):
        pose = query.GetPoseInWorld(geometry)
        rotation = pose.rotation().matrix().ravel()
        rows.append(np.concatenate([pose.translation(), rotation]))
    return np.array(sorted(rows, key=lambda row: tuple(np.round(row, 9))))


def _joint_and_actuator_properties(plant) -> dict:
    properties = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() == 0:
            continue
        properties[joint.name()] = [
            joint.default_damping_vector(),
            joint.position_lower_limits(),
            joint.position_upper_limits(),
            joint.velocity_upper_limits(),
            joint.acceleration_upper_limits(),
            joint.default_positions(),
        ]
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        properties[actuator.name()] = [
            actuator.effort_limit(),
            actuator.default_rotor_inertia(),
            actuator.default_gear_ratio(),
        ]
    return properties


def test_a_merged_arm_keeps_rotor_inertia_and_gear_ratio(tmp_path):
    text = (MODELS_DIRECTORY / "xmate7pro_like_3dof.urdf").read_text()
    text = text.replace(
        "<mechanicalReduction>1</mechanicalReduction>",
        '<drake:rotor_inertia value="0.05"/><drake:gear_ratio value="10"/>',
    ).replace("<robot ", '<robot xmlns:drake="http://drake.mit.edu" ', 1)
    (tmp_path / "geared.urdf").write_text(text)
    arm = ArmDescription(model_file=str(tmp_path / "geared.urdf"))
    plant = _check_merge(arm)
    actuator = plant.get_joint_actuator(plant.GetJointActuatorIndices()[0])
    assert actuator.default_gear_ratio() == 10.0
    # Effort limits of one's own replace the actuators, not their gearing.
    limited = make_arm_plant(
        dataclasses.replace(arm, effort_limit_nm=[100.0, 60.0, 30.0])
    )
    rows = [
        properties
        for name, properties in _joint_and_actuator_properties(
            limited
        ).items()
        if name.endswith("_actuator")
    ]
    assert [row[0] for row in rows] == [100.0, 60.0, 30.0]
    assert all(row[1:] == [0.05, 10.0] for row in rows)
    # ... nor their PD gains (drake:controller_gains).
    (tmp_path / "pd.urdf").write_text(
        text.replace(
            '<drake:gear_ratio value="10"/>',
            '<drake:gear_ratio value="10"/>'
            '<drake:controller_gains p="100" d="10"/>',
        )
    )
    pd_arm = ArmDescription(
        model_file=str(tmp_path / "pd.urdf"),
        effort_limit_nm=[100.0, 60.0, 30.0],
    )
    pd_plant = make_arm_plant(pd_arm)
    for index in pd_plant.GetJointActuatorIndices():
        actuator = pd_plant.get_joint_actuator(index)
        assert actuator.name().endswith("_actuator")
        gains = actuator.get_controller_gains()
        assert (gains.p, gains.d) == (100.0, 10.0)


@pytest.mark.parametrize("arm", MERGE_CASES.values(), ids=MERGE_CASES.keys())
def test_welded_links_merge_into_one_body_with_the_same_dynamics(arm):
    _check_merge(arm)


def _check_merge(arm: ArmDescription):
    """The merged arm against the same arm unmerged: fewer bodies, the same
    M, C q̇, G, link frames, geometry, joints and actuators."""
    merged_parts = _drawn_arm(arm)
    unmerged = dataclasses.replace(arm, merge_welded_links=False)
    separate_parts = _drawn_arm(unmerged)
    merged, separate = merged_parts[1], separate_parts[1]
    assert merged.num_bodies() < separate.num_bodies()
    assert merged.num_positions() == separate.num_positions()
    contexts = merged.CreateDefaultContext(), separate.CreateDefaultContext()
    generator = np.random.default_rng(7)
    links = [body.name() for body in _all_bodies(separate)]
    for _ in range(5):
        positions = generator.uniform(-1.5, 1.5, merged.num_positions())
        velocities = generator.uniform(-2.0, 2.0, merged.num_velocities())
        terms = []
        for plant, context in zip((merged, separate), contexts, strict=True):
            plant.SetPositions(context, positions)
            plant.SetVelocities(context, velocities)
            terms.append(
                [
                    plant.CalcMassMatrix(context),
                    plant.CalcBiasTerm(context),  # C(q, q̇) q̇
                    plant.CalcGravityGeneralizedForces(context),
                    *[  # every link's frame, merged away or not
                        plant.GetFrameByName(name).CalcPoseInWorld(context)
                        .GetAsMatrix4()
                        for name in links
                    ],
                ]
            )  # fmt: skip
        for ours, theirs in zip(*terms, strict=True):
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
        # the rendered arm: every geometry where it was
        np.testing.assert_allclose(
            _geometry_poses(*merged_parts, positions),
            _geometry_poses(*separate_parts, positions),
            rtol=0,
            atol=1e-12,
        )
    ours = _joint_and_actuator_properties(merged)
    theirs = _joint_and_actuator_properties(separate)
    assert ours.keys() == theirs.keys()
    for name, values in ours.items():
        for value, expected in zip(values, theirs[name], strict=True):
            np.testing.assert_array_equal(value, expected, err_msg=name)
    return merged


def _all_bodies(plant):
    return [plant.get_body(BodyIndex(i)) for i in range(1, plant.num_bodies())]


def test_the_model_payload_through_the_tool_jacobian_is_a_payload_body():
    arm = third_party_arm(driven_joints=PITCH_JOINTS, locked_positions=LOCKED)
    robot = make_arm_plant(arm)
    with_body = make_arm_plant(arm, payload_kg=0.5)
    model = ConfigurationInertia(robot, 3, tool_body(robot, "tool0"), 0.5)
    context = with_body.CreateDefaultContext()
    for positions in ([0.0, 0.0, 0.0], [-0.5, 0.8, 0.3], [1.0, -1.2, 0.7]):
        with_body.SetPositions(context, positions)
        np.testing.assert_allclose(
            model.matrix_at(np.array(positions)),
            with_body.CalcMassMatrix(context),
            atol=1e-12,
        )


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"driven_joints": ["nope"]}, "has no movable joint 'nope'"),
        (
            {"driven_joints": ["elbow_joint", "shoulder_lift_joint"]},
            "list them in the model's order (its velocities'): "
            "shoulder_lift_joint, elbow_joint",
        ),
        (
            {
                "driven_joints": ["elbow_joint"],
                "locked_positions": {"elbow_joint": 0.0},
            },
            "both in driven_joints and in locked_positions",
        ),
        (
            {"locked_positions": {"nope": 0.0}, "driven_joints": PITCH_JOINTS},
            "has no movable joint 'nope'",
        ),
        (
            {
                "driven_joints": ["shoulder_lift_joint"],
                "locked_positions": {"elbow_joint": 5.0},
            },
            "locked_positions.elbow_joint = 5 is outside the joint's limits",
        ),
        ({"package_xml": []}, "unknown package 'six_joint_description'"),
        ({"base_frame": "nope"}, "base_frame: "),
        ({"tool_frame": "nope"}, "tool_frame: "),
        ({"effort_limit_nm": [1.0]}, "effort_limit_nm has 1 entries for 6"),
        ({"model_file": "arm.stl"}, "must be a .urdf, .sdf, .xml file"),
    ],
)
def test_a_bad_description_is_one_line_naming_it(changes, message):
    arm = third_party_arm(**changes)
    with pytest.raises(ConfigError) as error:
        arm.validate()
        make_arm_plant(arm)
    assert message in str(error.value)
    assert "\n" not in str(error.value)


def test_a_joint_that_moves_no_mass_is_named(tmp_path):
    copied = tmp_path / "six_joint_description"
    shutil.copytree(PACKAGE, copied)
    urdf = copied / "urdf" / "six_joint_arm.urdf"
    text = urdf.read_text()
    start = text.index('<link name="wrist_3_link">')
    end = text.index("</inertial>", start) + len("</inertial>")
    urdf.write_text(text[:start] + '<link name="wrist_3_link">' + text[end:])
    arm = third_party_arm(package_xml=[str(copied / "package.xml")])
    with pytest.raises(
        ConfigError, match="joint 'wrist_3_joint' moves no mass"
    ):
        make_arm_plant(arm)


def test_a_scenario_gives_model_or_arm_not_both(tmp_path):
    (tmp_path / "s.yaml").write_text(
        "plant: {model: xmate7pro_like, arm: {model_file: a.urdf}}\n"
    )
    with pytest.raises(ConfigError, match="both 'model' and 'arm'"):
        load_scenario_file(tmp_path / "s.yaml")


def _check_tracking(metrics, num_joints):
    assert len(metrics["settling_time_s"]) == num_joints
    assert max(metrics["settling_time_s"]) <= 1.0
    assert max(metrics["rmse_steady_rad"]) <= 1e-3
    assert metrics["max_position_violation_rad"] == 0.0
    assert metrics["max_velocity_violation_rad_s"] == 0.0
    assert metrics["tube_violation_fraction"] == 0.0


@pytest.fixture(
    scope="module",
    params=[(SCENARIOS, 3), (SCENARIOS, 6), (PANDA_SCENARIOS, 3),
            (PANDA_SCENARIOS, 7)],
    ids=["3 of 6 joints", "6 joints", "Panda-like, 3", "Panda-like, 7"],
)  # fmt: skip
def yaml_run(request):
    files, joints = request.param
    scenario = load_scenario_file(files[joints])
    return joints, scenario, simulate(scenario)


def test_the_arm_tracks_from_yaml(yaml_run):
    num_joints, scenario, result = yaml_run
    assert result.closed_loop.plant.num_actuators() == num_joints
    _check_tracking(result.metrics, num_joints)


def _hand_built(scenario):
    """The user's way: plant, firmware gravity, controller from its own
    model of the arm, reference, loggers, all by hand."""
    arm = scenario.plant.arm
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    populate_arm(plant, arm)
    reference = make_reference(scenario.reference)
    start = reference.value(0.0)[:, 0]
    controller = builder.AddSystem(
        make_controller(
            make_arm_plant(arm),
            "sm-atmpc",
            controller_params_for(scenario),
            scenario.constraints,
            initial_positions=start,
        )
    )
    desired = builder.AddNamedSystem(
        "desired_trajectory", DesiredTrajectory(reference)
    )
    builder.Connect(
        desired.GetOutputPort("reference_trajectory"),
        controller.GetInputPort("reference_trajectory"),
    )
    builder.Connect(
        plant.get_state_output_port(),
        controller.GetInputPort("estimated_state"),
    )
    gravity = add_firmware_gravity_compensation(
        builder,
        arm,
        scenario.plant.gravity_compensation,
        plant.get_state_output_port(),
    )
    total = builder.AddSystem(Adder(2, plant.num_actuators()))
    builder.Connect(
        controller.GetOutputPort("actuation"), total.get_input_port(0)
    )
    builder.Connect(gravity, total.get_input_port(1))
    builder.Connect(gravity, controller.GetInputPort("feedforward_torque"))
    builder.Connect(total.get_output_port(), plant.get_actuation_input_port())
    loggers = add_loggers(
        builder,
        {
            "state": plant.get_state_output_port(),
            "desired_state": desired.GetOutputPort("desired_state"),
            "actuation": controller.GetOutputPort("actuation"),
            "deviation": controller.GetOutputPort("deviation"),
            "tube_radius": controller.GetOutputPort("tube_radius"),
            "tube_clipped": controller.GetOutputPort("tube_clipped"),
        },
        scenario.log_period_s,
    )
    plant.SetDefaultPositions(start + np.asarray(scenario.initial_offset))
    return builder.Build(), controller, loggers


HAND_BUILT_DURATION_S = 0.5


def test_a_hand_built_diagram_runs_in_a_plain_simulator_as_simulate_does(
    yaml_run,
):
    """Its logs (``add_loggers``) equal ``simulate``'s, and its metrics
    (``metrics_from_loggers``) ``simulate``'s from the same samples."""
    num_joints, scenario, _ = yaml_run
    short = copy.deepcopy(scenario)
    short.duration_s = HAND_BUILT_DURATION_S
    diagram, controller, loggers = _hand_built(copy.deepcopy(short))
    assert controller.get_name() == "sm_atmpc"
    assert "sm_atmpc" in diagram_dot(diagram)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(short.chosen_simulator_config(), simulator)
    simulator.AdvanceTo(short.duration_s)
    context = simulator.get_context()
    logs = logs_from_loggers(loggers, context, num_joints)
    result = simulate(short)
    assert set(logs) < set(result.logs)
    for key, values in logs.items():
        np.testing.assert_allclose(
            values, result.logs[key], rtol=0, atol=1e-9, err_msg=key
        )
    constraints = result.closed_loop.constraints  # the model's if not given
    metrics = metrics_from_loggers(
        loggers, context, constraints, short.duration_s
    )
    signal_metrics = ("settling_time_s", "rmse_rad", "max_abs_torque_nm")
    for key in (*signal_metrics, "iae_rad_s"):
        np.testing.assert_allclose(
            metrics[key], result.metrics[key], rtol=0, atol=1e-9, err_msg=key
        )


def test_the_nominal_input_bound_follows_from_a_weak_arm(package_warnings):
    # ū = 10 rad/s² through M̂ needs 45 N·m at the shoulder lift here: with
    # a 5 N·m motor any-arm.yaml takes ū from the arm (half the effort
    # limit); a fixed ū (controllers.yaml) is warned about.
    arm = third_party_arm(
        driven_joints=PITCH_JOINTS,
        locked_positions=LOCKED,
        effort_limit_nm=[5.0, 150.0, 28.0],
    )
    robot = make_arm_plant(arm)
    start = np.array([-0.5, 0.8, 0.3])
    before = len(package_warnings())
    derived = make_controller(robot, initial_positions=start)
    inertia = ConfigurationInertia(robot, 3, tool_body(robot, "tool0"), 0.5)
    row_sum = np.abs(inertia.matrix_at(start)).sum(axis=1)[0]
    assert derived.mpc.qp.params.max_nominal_input == pytest.approx(
        0.5 * 5.0 / row_sum, rel=1e-12
    )
    assert len(package_warnings()) == before
    fixed = make_controller(
        robot,
        params=load_controller_params(),
        initial_positions=start,
    )
    assert fixed.mpc.qp.params.max_nominal_input == 10.0
    (err,) = package_warnings()[before:]
    assert "needs more than the effort limit of driven joint(s) 1 (" in err
    strong = make_controller(
        make_arm_plant(third_party_arm(driven_joints=PITCH_JOINTS)),
        initial_positions=start,
    )
    assert strong.mpc.qp.params.max_nominal_input == 10.0  # capped
    assert len(package_warnings()) == before + 1


def _link(name, mass=1.0, inertia=True):
    tensor = (
        '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>'
        if inertia
        else ""
    )
    # The centre of mass 0.3 m out: a point mass still has inertia about
    # the joint.
    return (
        f'<link name="{name}"><inertial><origin xyz="0 0 0.3"/>'
        f'<mass value="{mass}"/>{tensor}</inertial></link>'
    )


def _joint(name, parent, child, effort):
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
        f'<child link="{child}"/><axis xyz="0 1 0"/><origin xyz="0 0 0.5"/>'
        f'<limit lower="-2" upper="2" effort="{effort}" velocity="1"/></joint>'
    )


def test_a_branched_arm_gets_its_actuators_in_the_velocities_order(tmp_path):
    # Two branches off the base: Drake orders the velocities depth first
    # (a1, a2, b1, b2), not by depth (a1, b1, a2, b2); B must be I and
    # each joint keep its own effort limit.
    urdf = tmp_path / "branched.urdf"
    urdf.write_text(
        '<robot name="branched">'
        + "".join(_link(n) for n in ("base", "a1", "a2", "b1", "b2"))
        + _joint("ja1", "base", "a1", 10)
        + _joint("ja2", "a1", "a2", 11)
        + _joint("jb1", "base", "b1", 20)
        + _joint("jb2", "b1", "b2", 21)
        + "</robot>"
    )
    plant = make_arm_plant(str(urdf))
    np.testing.assert_array_equal(plant.MakeActuationMatrix(), np.eye(4))
    effort = {
        plant.get_joint_actuator(i).joint().name(): (
            plant.get_joint_actuator(i).effort_limit()
        )
        for i in plant.GetJointActuatorIndices()
    }
    assert effort == {"ja1": 10, "ja2": 11, "jb1": 20, "jb2": 21}
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        assert actuator.input_start() == actuator.joint().velocity_start()


def test_a_robot_model_with_actuators_out_of_order_is_refused():
    # A user's own plant whose actuators are not in the velocities' order
    # (B ≠ I): the controller's τ, in joint order, would drive the wrong
    # joints.
    robot = MultibodyPlant(time_step=0.0)
    instance = robot.AddModelInstance("branched")
    parent = robot.world_body()
    joints = []
    for name in ("a1", "a2"):
        body = robot.AddRigidBody(
            name, instance, SpatialInertia.SolidSphereWithMass(1.0, 0.1)
        )
        joints.append(
            robot.AddJoint(
                RevoluteJoint(
                    f"j{name}",
                    parent.body_frame(),
                    body.body_frame(),
                    [0.0, 1.0, 0.0],
                )
            )
        )
        parent = body
    for joint in reversed(joints):
        robot.AddJointActuator(f"{joint.name()}_motor", joint, 10.0)
    robot.Finalize()
    with pytest.raises(ConfigError, match="not one per joint in the velo"):
        make_controller(robot, constraints=None, initial_positions=[0, 0])


def test_a_link_with_a_mass_and_no_inertia_tensor_runs(tmp_path):
    # Drake takes <inertial><mass/></inertial> as a point mass; the
    # uncertainty per Context and the scaled model must too.
    urdf = tmp_path / "point.urdf"
    urdf.write_text(
        '<robot name="point">'
        + _link("base")
        + _link("upper")
        + _link("lower", inertia=False)
        + _joint("j1", "base", "upper", 40)
        + _joint("j2", "upper", "lower", 20)
        + "</robot>"
    )
    scenario = load_scenario_file(SCENARIOS[3])
    scenario.plant = type(scenario.plant)(model=str(urdf), mass_scale=1.2)
    scenario.reference.offset = [0.2, 0.3]
    scenario.reference.amplitude = [0.2, 0.2]
    scenario.reference.phase = [0.0, 0.0]
    scenario.initial_offset = [0.0, 0.0]
    scenario.constraints.position_rad = [1.5, 1.5]
    scenario.constraints.velocity_rad_s = [1.0, 1.0]
    result = simulate(scenario, duration_s=0.3)
    assert result.metrics["status"] == "ok"
    assert make_arm_plant(str(urdf), mass_scale=0.8).num_actuators() == 2


def test_a_link_not_on_the_base_tree_is_named(tmp_path):
    urdf = tmp_path / "two_trees.urdf"
    urdf.write_text(
        '<robot name="two">'
        + "".join(_link(n) for n in ("base", "a1", "loose", "b1"))
        + _joint("ja1", "base", "a1", 10)
        + _joint("jb1", "loose", "b1", 10)
        + "</robot>"
    )
    with pytest.raises(ConfigError, match="2 root links"):
        make_arm_plant(str(urdf))
    arm = ArmDescription(model_file=str(urdf), base_frame="base")
    with pytest.raises(ConfigError, match="link.s. loose would float free"):
        make_arm_plant(arm)


def _sdf_link(name: str, height: float, mass: float, visual: str = "") -> str:
    return (
        f'<link name="{name}"><pose>0 0 {height} 0 0 0</pose><inertial>'
        f"<pose>0 0 0.2 0 0 0</pose><mass>{mass}</mass><inertia><ixx>0.01"
        "</ixx><iyy>0.01</iyy><izz>0.01</izz></inertia></inertial>"
        f"{visual}</link>"
    )


def _sdf_joint(name: str, parent: str, child: str, effort: float) -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent>{parent}</parent>'
        f"<child>{child}</child><axis><xyz>0 1 0</xyz><limit><lower>-2"
        f"</lower><upper>2</upper><effort>{effort}</effort><velocity>2"
        "</velocity></limit></axis></joint>"
    )


MISSING_VISUAL = (
    '<visual name="v"><geometry><mesh><uri>model://nothing/here.obj</uri>'
    "</mesh></geometry></visual>"
)
SDF_ARM = (
    '<?xml version="1.0"?><sdf version="1.9"><model name="sdf_arm">'
    + _sdf_link("base", 0.0, 2.0)
    + _sdf_link("l1", 0.5, 1.0, MISSING_VISUAL)
    + _sdf_link("l2", 1.0, 1.0)
    + _sdf_joint("j1", "base", "l1", 30)
    + _sdf_joint("j2", "l1", "l2", 15)
    + '<frame name="tool_tip" attached_to="l2"><pose>0 0 0.2 0 0 0</pose>'
    "</frame></model></sdf>"
)


def test_an_sdformat_arm_with_a_model_uri_loads(
    tmp_path, package_warnings
):
    (tmp_path / "arm.sdf").write_text(SDF_ARM)
    arm = ArmDescription(
        model_file=str(tmp_path / "arm.sdf"),
        package_paths={"nothing": str(tmp_path)},
    )
    plant = make_arm_plant(arm)
    np.testing.assert_array_equal(joint_limits(plant).effort_nm, [30, 15])
    # The model:// visual mesh is not there: dropped, with one warning.
    assert any("1 visual (missing)" in line for line in package_warnings())
    # The base merged into the world; the model's own frame is kept.
    assert plant.num_bodies() == 3
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [0.4, -0.3])
    tip = plant.GetFrameByName("tool_tip").CalcPoseInWorld(context)
    l2 = plant.GetFrameByName("l2").CalcPoseInWorld(context)
    np.testing.assert_allclose(
        tip.translation(), l2.multiply([0.0, 0.0, 0.2]), atol=1e-12
    )


def test_metrics_from_loggers_names_the_loggers_it_lacks():
    with pytest.raises(ValueError, match="needs loggers named actuation"):
        metrics_from_loggers({"state": None, "desired_state": None}, None,
                             None, 1.0)  # fmt: skip
    with pytest.raises(ValueError, match="tube_clipped, tube_radius"):
        metrics_from_loggers(
            dict.fromkeys(["state", "desired_state", "actuation", "deviation"]),
            None, None, 1.0,
        )  # fmt: skip


def test_make_arm_plant_refuses_to_drop_a_plant_options_payload():
    """A PlantOptions names the arm; its payload, masses and damping are
    the simulated arm's and would not be built in: refused with the way
    to give them, and the arguments build them in."""
    from drake_smpc.config.scenario import PlantOptions

    options = PlantOptions(payload_kg=1.2, mass_scale=1.1)
    with pytest.raises(
        ConfigError, match=r"payload_kg = 1.2, mass_scale = 1.1: pass them"
    ):
        make_arm_plant(options)
    bare = make_arm_plant(PlantOptions())
    loaded = make_arm_plant(PlantOptions(), payload_kg=1.2)
    assert loaded.CalcTotalMass(loaded.CreateDefaultContext()) == (
        pytest.approx(bare.CalcTotalMass(bare.CreateDefaultContext()) + 1.2)
    )
