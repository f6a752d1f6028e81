"""The controller and a simulated robot over Drake's LCM messages
(``robot/lcm_loop.py``): in one process over ``memq://``, one tick per
status, the loop is the in-process sampled loop bit for bit."""

import copy
import dataclasses

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm

from drake_smpc.closed_loop.registry import find_controller
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import controller_params_for, load_scenario
from drake_smpc.config.scenario import ServoConfig
from drake_smpc.errors import ConfigError
from drake_smpc.reporting.drawing import diagram_dot
from drake_smpc.robot.lcm_loop import (
    build_served_controller,
    build_simulated_robot,
)
from drake_smpc.robot.loops import run_lockstep

DURATION_S = 0.3


def _lockstep(scenario, controller: str, mpc_solve: str = "at_tick") -> dict:
    """The lockstep loop, its controller's MPC solving at ``mpc_solve``."""
    lcm = DrakeLcm("memq://")
    gravity = find_controller(controller).models_gravity
    robot = build_simulated_robot(scenario, lcm, models_gravity=gravity)
    served_scenario = copy.deepcopy(scenario)
    served_scenario.servo = dataclasses.replace(
        scenario.servo, mpc_solve=mpc_solve
    )
    served = build_served_controller(
        served_scenario, controller_params_for(scenario), controller, lcm
    )
    assert "status_publisher" in diagram_dot(robot.diagram)
    assert "encoders" in diagram_dot(robot.diagram)
    assert "command_publisher" in diagram_dot(served.diagram)
    return run_lockstep(robot, served, DURATION_S).logs


@pytest.mark.parametrize(
    "name, controller, latency_s, mpc_solve",
    [
        ("nominal", "sm-atmpc", 0.001, "at_tick"),
        ("nominal", "sm-atmpc", 0.001, "between_ticks"),
        ("seven-joint", "sm-atmpc", 0.001, "between_ticks"),
        ("disturbance", "cmpc-3", 0.003, "between_ticks"),
        ("payload", "pd", 0.0, "at_tick"),
        ("seven-joint", "cmpc", 0.002, "at_tick"),
        ("nominal", "annc", 0.0, "at_tick"),
    ],
)
def test_the_lockstep_lcm_loop_is_the_in_process_sampled_loop(
    name, controller, latency_s, mpc_solve
):
    """The robot's encoders and latency and the served controller's
    tick (its MPC solved at the tick or half a period ahead) make the
    in-process sampled loop (the MPC at its ticks) bit for bit."""
    scenario = load_scenario(name)
    scenario.servo = ServoConfig(latency_s=latency_s)
    logs = _lockstep(scenario, controller, mpc_solve)
    reference = simulate(scenario, duration_s=DURATION_S, controller=controller)
    for key in ("time", "q", "v"):  # bit for bit (the issue asks 1e-9)
        np.testing.assert_array_equal(
            logs[key], reference.logs[key], err_msg=key
        )
    # At t = 0 the robot has no command yet (the in-process loop logs τ(s_0)
    # there for PD and for ANNC at latency 0); both apply τ(s_0) over
    # [0, T). (With a latency of a period or more, a controller whose torque
    # needs no tick differs in the first period: in process its τ(s_0) is
    # already sampled at t = 0; the robot applies nothing before its first
    # command. SM-ATMPC's and the CMPCs' torque before their first tick is
    # 0 in both.)
    assert np.all(logs["actuation"][:, 0] == 0.0)
    np.testing.assert_array_equal(
        logs["actuation"][:, 1:], reference.logs["actuation"][:, 1:]
    )
    assert np.any(logs["actuation"] != 0.0)


def test_a_served_controller_is_a_periodic_program():
    scenario = load_scenario("nominal")
    scenario.servo = ServoConfig(latency_s=0.002)
    with pytest.raises(ConfigError, match="keeps continuous state"):
        build_served_controller(
            scenario,
            controller_params_for(scenario),
            "computed-torque",
            DrakeLcm("memq://"),
        )


def test_a_robot_needs_the_servo_form():
    scenario = load_scenario("nominal")
    with pytest.raises(ConfigError, match="no servo: section"):
        build_simulated_robot(scenario, DrakeLcm("memq://"))


def test_the_lockstep_driver_refuses_what_it_cannot_keep_exact():
    scenario = load_scenario("nominal")
    scenario.servo = ServoConfig()
    lcm = DrakeLcm("memq://")
    robot = build_simulated_robot(scenario, lcm)
    served = build_served_controller(
        scenario, controller_params_for(scenario), "sm-atmpc", lcm
    )
    other = build_served_controller(
        scenario,
        controller_params_for(scenario),
        "sm-atmpc",
        DrakeLcm("memq://"),
    )
    with pytest.raises(ConfigError, match="one memq:// LCM"):
        run_lockstep(robot, other, 0.01)
    gravity_off = build_simulated_robot(scenario, lcm, models_gravity=True)
    with pytest.raises(ConfigError, match="models_gravity"):
        run_lockstep(gravity_off, served, 0.01)
    scenario.plant.time_step_s = 0.001
    with pytest.raises(ConfigError, match="time_step_s must be 0"):
        build_simulated_robot(scenario, lcm)


def test_a_robot_resends_its_last_status_until_it_is_answered():
    # DrakeLcm keeps the first of the messages queued between two pumps:
    # a controller busy when the last two statuses came gets the older one
    # only, and would wait for the last one for ever. The robot re-sends it.
    from drake_smpc.robot.loops import RobotLoop, pump

    scenario = load_scenario("nominal")
    scenario.servo = ServoConfig()
    lcm = DrakeLcm("memq://")
    robot = build_simulated_robot(scenario, lcm)
    received = []
    lcm.Subscribe(robot.channels.status, received.append)
    loop = RobotLoop(robot, realtime=True)
    loop.begin()
    for _ in range(3):
        loop.step()
    pump(lcm, 0.0)
    received.clear()
    assert not loop.hand_over_last_status(0.02)  # nobody answers
    pump(lcm, 0.0)
    assert len(received) >= 2  # a period apart: ~19 on an idle machine
    assert len(set(received)) == 1  # the same status again
    received.clear()
    loop.answered = loop.tick  # what the command for it records
    assert loop.hand_over_last_status(0.02)
    pump(lcm, 0.0)
    assert received == []
