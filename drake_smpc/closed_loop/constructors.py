"""Controllers for a user's own diagram, built the way Drake builds its
own: from the controller's model of the arm, like
``InverseDynamicsController(robot, kp, ki, kd, ...)``.

    controller = builder.AddSystem(
        make_controller(robot, "sm-atmpc", params, constraints)
    )

The result is a Diagram (or LeafSystem) with the port contract of
``systems/contract.py`` and a name (``sm_atmpc``, ``pd``, ...); it starts
from the measured state by its own initialization events, so a plain
``Simulator(diagram)`` runs it with no extra call.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import System
from pydrake.trajectories import PiecewisePolynomial

from drake_smpc.arm.actuation import check_one_actuator_per_velocity
from drake_smpc.arm.model_loading import tool_body
from drake_smpc.arm.plant import (
    driven_joint_labels,
    joint_limits,
    plant_constraints,
)
from drake_smpc.closed_loop.registry import find_controller
from drake_smpc.config.loading import PARAMS_DIRECTORY, load_controller_params
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import JointConstraints, Scenario, ServoConfig
from drake_smpc.errors import ConfigError
from drake_smpc.systems.contract import ControllerSetting, check_port_contract
from drake_smpc.systems.servo import sampled_form
from drake_smpc.systems.servo_design import servo_setting

# The parameter file that serves any arm (params/any-arm.yaml).
ANY_ARM_PARAMS = PARAMS_DIRECTORY / "any-arm.yaml"


def _check_robot(robot: MultibodyPlant) -> int:
    if not robot.is_finalized():
        raise ConfigError("the robot model must be finalized (Finalize())")
    n = robot.num_actuators()
    if n == 0 or robot.num_positions() != n or robot.num_velocities() != n:
        raise ConfigError(
            f"the robot model has {robot.num_positions()} positions, "
            f"{robot.num_velocities()} velocities and {n} actuators; the "
            "controller needs one actuator per driven joint and every other "
            "joint welded (ArmDescription.driven_joints / locked_positions)"
        )
    check_one_actuator_per_velocity(robot, "the robot model")
    return n


def make_controller(
    robot: MultibodyPlant,
    controller: str = "sm-atmpc",
    params: ControllerParams | None = None,
    constraints: JointConstraints | None = None,
    initial_positions: np.ndarray | None = None,
    tool_frame: str = "",
    servo: ServoConfig | None = None,
    served: bool = False,
) -> System:
    """A built-in or registered controller for ``robot``.

    Args:
        robot: the controller's own model of the arm (it may differ from
            the simulated one): a finalized MultibodyPlant with one
            actuator per joint (``make_arm_plant(ArmDescription(...))``
            welds the others).
        controller: ``sm-atmpc``, ``pd``, ``annc``, a CMPC variant,
            ``computed-torque`` (on ``robot`` as it is) or a registered one.
        params: the parameter table (default: ``params/any-arm.yaml``,
            which serves any arm).
        constraints: the joint constraints the MPCs keep (default: the
            model's position and velocity limits).
        initial_positions: where the arm starts [rad] (default: the
            model's default positions), for what a controller fixes at
            build time (a constant M̂); the running state comes through
            ``estimated_state``.
        tool_frame: the link that carries the model payload
            (``auxiliary.inertia_model_payload_kg``, default 0.5 kg; default
            link: ``flange``, else the last link). A ``robot`` that already
            carries a payload body gets it on top: give a bare model, or set
            that field to 0.
        servo: run the controller as a periodic program (``ServoConfig``:
            period, latency, encoder resolution, velocity estimate;
            docs/method.md §15): a ``SampledController`` with the same
            ports. None: the continuous-time design.
        served: with ``servo``, the robot's firmware senses and delays
            (a served controller, ``robot/lcm_loop.py``): the controller
            takes the status's q and q̇ as they come and its torque leaves
            at its tick, for the robot to apply ``servo.latency_s`` later;
            the gains are designed for the full ``servo`` either way.

    Raises ConfigError for a robot without one actuator per joint, an
    unknown controller, or parameters or constraints of the wrong size.
    """
    n = _check_robot(robot)
    params = params or load_controller_params(ANY_ARM_PARAMS)
    if constraints is not None:
        constraints.validate(n)
    constraints = plant_constraints(robot, constraints or JointConstraints())
    entry = find_controller(controller)
    entry.check(params, n, constraints, driven_joint_labels(robot))
    start = (
        robot.GetDefaultPositions()
        if initial_positions is None
        else np.asarray(initial_positions, dtype=float)
    )
    if start.shape != (n,):
        raise ConfigError(
            f"initial_positions has shape {start.shape}; the robot has {n} "
            "joints"
        )
    setting = ControllerSetting(
        scenario=Scenario(constraints=constraints),
        params=params,
        reference=PiecewisePolynomial(start.reshape(-1, 1)),
        limits=joint_limits(robot),
        num_joints=n,
        robot=robot,
        tool_body=tool_body(robot, tool_frame),
        servo=servo,
    )
    if servo is not None:
        servo.validate()
    setting = servo_setting(setting)
    system = sampled_form(
        entry.build(setting), controller, servo, n, served
    )
    check_port_contract(system, controller, n)
    system.set_name(controller.replace("-", "_"))
    return system
