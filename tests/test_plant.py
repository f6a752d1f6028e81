"""The arm models: committed URDFs, dynamics terms, options."""

import tomllib
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

import drake_smpc
from drake_smpc.arm.paper_arm import MODELS_DIRECTORY, model_file_texts
from drake_smpc.arm.plant import (
    add_arm,
    joint_limits,
    make_arm_plant,
    urdf_path,
)
from drake_smpc.arm.uncertainty import apply_plant_options
from drake_smpc.config.loading import load_scenario_file
from drake_smpc.config.scenario import PlantOptions

GRAVITY = 9.81


def test_committed_urdfs_match_the_generator():
    for name, text in model_file_texts().items():
        assert (MODELS_DIRECTORY / name).read_text() == text, (
            f"models/{name} is stale: run python -m drake_smpc.arm.paper_arm"
        )


def test_the_models_ship_inside_the_package():
    # A wheel carries only package data: the URDFs must live in the package
    # and be matched by pyproject's package-data globs.
    package = Path(drake_smpc.__file__).resolve().parent
    assert MODELS_DIRECTORY.parent == package
    root = package.parent
    config = tomllib.loads((root / "pyproject.toml").read_text())
    globs = config["tool"]["setuptools"]["package-data"]["drake_smpc"]
    shipped = {path for glob in globs for path in package.glob(glob)}
    for name in model_file_texts():
        assert MODELS_DIRECTORY / name in shipped
        # The top-level models/ of the repository shows the same files.
        assert (root / "models" / name).read_text() == (
            MODELS_DIRECTORY / name
        ).read_text()


@pytest.mark.parametrize(
    "model, joints", [("xmate7pro_like_3dof", 3), ("xmate7pro_like", 7)]
)
def test_mass_matrix_is_symmetric_positive_definite(model, joints):
    plant = make_arm_plant(model)
    assert plant.num_positions() == joints
    assert plant.num_actuators() == joints
    context = plant.CreateDefaultContext()
    generator = np.random.default_rng(1)
    limits = joint_limits(plant).position
    for _ in range(20):
        plant.SetPositions(
            context, generator.uniform(limits.lower, limits.upper)
        )
        mass_matrix = plant.CalcMassMatrix(context)
        np.testing.assert_allclose(mass_matrix, mass_matrix.T, atol=1e-12)
        assert np.linalg.eigvalsh(mass_matrix).min() > 1e-4


def test_gravity_pulls_a_tilted_arm_further_down():
    plant = make_arm_plant("xmate7pro_like_3dof")
    context = plant.CreateDefaultContext()
    # Upright arm: no gravity torque.
    np.testing.assert_allclose(
        plant.CalcGravityGeneralizedForces(context), 0.0, atol=1e-9
    )
    # Tilted forward about +y: gravity's generalized force is positive on
    # every joint (it tips the arm further), so the holding torque
    # G = −τ_g is negative.
    plant.SetPositions(context, [0.5, 0.3, 0.2])
    assert np.all(plant.CalcGravityGeneralizedForces(context) > 0.0)
    # At the horizontal, the shoulder carries the whole arm's moment.
    plant.SetPositions(context, [np.pi / 2, 0.0, 0.0])
    shoulder = plant.CalcGravityGeneralizedForces(context)[0]
    assert 60.0 < shoulder < 100.0


def _planar_groups(urdf_file):
    """Lumped planar bodies between active joints, read from the URDF XML.

    Returns (height of the first active joint, [(mass, com_x, com_z, I_yy,
    length to the next active joint)]) in each group's frame.
    """
    root = ElementTree.parse(urdf_file).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    joints = root.findall("joint")  # in chain order, as generated
    groups = []
    current = None
    height_first = 0.0
    offset = 0.0
    for joint in joints:
        xyz = [float(v) for v in joint.find("origin").get("xyz").split()]
        assert xyz[0] == 0.0 and xyz[1] == 0.0
        assert joint.find("origin").get("rpy") == "0 0 0"
        if joint.get("type") == "revolute":
            axis = joint.find("axis").get("xyz")
            assert axis == "0 1 0", "the 3-joint arm is planar about y"
            if current is None:
                height_first += xyz[2]
            else:
                current["length"] = offset + xyz[2]
                groups.append(current)
            current = {"parts": [], "length": 0.0}
            offset = 0.0
        elif current is None:
            height_first += xyz[2]
            continue
        else:
            offset += xyz[2]
        link = links[joint.find("child").get("link")]
        inertial = link.find("inertial")
        if inertial is None:
            continue
        com = [float(v) for v in inertial.find("origin").get("xyz").split()]
        mass = float(inertial.find("mass").get("value"))
        iyy = float(inertial.find("inertia").get("iyy"))
        current["parts"].append((mass, com[0], offset + com[2], iyy))
    groups.append(current)
    lumped = []
    for group in groups:
        parts = np.array(group["parts"])
        mass = parts[:, 0].sum()
        com_x = (parts[:, 0] * parts[:, 1]).sum() / mass
        com_z = (parts[:, 0] * parts[:, 2]).sum() / mass
        inertia = (
            parts[:, 3]
            + parts[:, 0]
            * ((parts[:, 1] - com_x) ** 2 + (parts[:, 2] - com_z) ** 2)
        ).sum()
        lumped.append((mass, com_x, com_z, inertia, group["length"]))
    return height_first, lumped


def _planar_lagrangian(q, height_first, groups):
    """M(q), G(q) of a planar serial arm rotating about y (textbook)."""

    def rotate(angle, point):
        x, z = point
        return np.array(
            [
                x * np.cos(angle) + z * np.sin(angle),
                -x * np.sin(angle) + z * np.cos(angle),
            ]
        )

    n = len(groups)
    origins = [np.array([0.0, height_first])]
    angles = np.cumsum(q)
    for g in range(n - 1):
        origins.append(origins[g] + rotate(angles[g], (0.0, groups[g][4])))
    mass_matrix = np.zeros((n, n))
    gravity = np.zeros(n)
    for g, (mass, com_x, com_z, inertia, _) in enumerate(groups):
        com = origins[g] + rotate(angles[g], (com_x, com_z))
        jacobian = np.zeros((2, n))
        for i in range(g + 1):
            lever = com - origins[i]
            jacobian[:, i] = (lever[1], -lever[0])
        rotation = np.zeros(n)
        rotation[: g + 1] = 1.0
        mass_matrix += mass * jacobian.T @ jacobian
        mass_matrix += inertia * np.outer(rotation, rotation)
        gravity += mass * GRAVITY * jacobian[1]
    return mass_matrix, gravity


def test_three_joint_dynamics_match_an_independent_planar_lagrangian():
    plant = make_arm_plant("xmate7pro_like_3dof")
    context = plant.CreateDefaultContext()
    height, groups = _planar_groups(urdf_path("xmate7pro_like_3dof"))
    assert len(groups) == 3
    generator = np.random.default_rng(7)
    for _ in range(25):
        q = generator.uniform(-2.0, 2.0, 3)
        plant.SetPositions(context, q)
        mass_matrix, gravity = _planar_lagrangian(q, height, groups)
        np.testing.assert_allclose(
            plant.CalcMassMatrix(context), mass_matrix, rtol=1e-9, atol=1e-9
        )
        gravity_drake = -plant.CalcGravityGeneralizedForces(context)
        np.testing.assert_allclose(gravity_drake, gravity, rtol=1e-6, atol=1e-6)


def test_payload_and_mass_scale_change_the_gravity_load():
    q = [0.6, 0.4, 0.2]
    loads = {}
    for label, kwargs in {
        "plain": {},
        "payload": {"payload_kg": 1.5},
        "heavier": {"mass_scale": 1.3},
    }.items():
        plant = make_arm_plant("xmate7pro_like_3dof", **kwargs)
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q)
        loads[label] = plant.CalcGravityGeneralizedForces(context)
    assert np.all(loads["payload"] > loads["plain"] + 1.0)
    np.testing.assert_allclose(loads["heavier"], 1.3 * loads["plain"])


def test_unknown_model_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown arm model 'ur5'"):
        make_arm_plant("ur5")


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _example_arm(scenario: str, **changes) -> PlantOptions:
    """The plant options of an example scenario (its arm's massless flange
    merges into the last wrist link) with ``changes``."""
    options = load_scenario_file(EXAMPLES / scenario).plant
    for name, value in changes.items():
        setattr(options, name, value)
    return options


@pytest.mark.parametrize(
    "options",
    [
        PlantOptions(),
        PlantOptions(mass_scale=1.2345678, payload_kg=1.3, damping_scale=0.6),
        PlantOptions(mass_scale=0.7123, damping_scale=1.41),
        _example_arm(
            "six_joint_arm.yaml",
            mass_scale=1.2345678,
            payload_kg=1.3,
            damping_scale=0.6,
        ),
        _example_arm("six_joint_arm_all_joints.yaml", mass_scale=0.7123),
    ],
    ids=["nominal", "heavy-payload", "light", "example-3", "example-6"],
)
def test_per_context_uncertainty_is_the_rebuilt_arm_bit_for_bit(options):
    """One diagram, many draws: the Context's masses, payload and damping
    give exactly the arm a rewritten URDF would."""
    builder = DiagramBuilder()
    plant = add_arm(builder, options)
    diagram = builder.Build()
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    apply_plant_options(plant, context, options)
    rebuilt = make_arm_plant(
        options,
        options.payload_kg,
        options.mass_scale,
        options.damping_scale,
    )
    rebuilt_context = rebuilt.CreateDefaultContext()
    generator = np.random.default_rng(3)
    for _ in range(5):
        state = generator.uniform(-1.0, 1.0, plant.num_multibody_states())
        plant.SetPositionsAndVelocities(context, state)
        rebuilt.SetPositionsAndVelocities(rebuilt_context, state)
        np.testing.assert_array_equal(
            plant.CalcMassMatrix(context),
            rebuilt.CalcMassMatrix(rebuilt_context),
        )
        np.testing.assert_array_equal(
            plant.CalcGravityGeneralizedForces(context),
            rebuilt.CalcGravityGeneralizedForces(rebuilt_context),
        )
        np.testing.assert_array_equal(
            plant.EvalTimeDerivatives(context).CopyToVector(),
            rebuilt.EvalTimeDerivatives(rebuilt_context).CopyToVector(),
        )
