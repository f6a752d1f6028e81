"""``drake-smpc serve`` and ``drake-smpc robot-sim`` as two processes over
``udpm://`` on the loopback (ttl=0: nothing leaves this machine): in
lockstep they are the in-process sampled loop; at real time they keep the
limits and write their tick statistics; and the served controller's
safety paths (stale status, a non-finite status, an exception in the tick,
Ctrl-C) each send the hold command and exit with one clear line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario
from drake_smpc.config.scenario import ServoConfig

CLI = [sys.executable, "-m", "drake_smpc"]


def read_log(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as data:
        return dict(data)


def _url(offset: int) -> str:
    """A multicast port of this test run's own (tests may run at once)."""
    port = 7800 + (os.getpid() * 7 + offset) % 900
    return f"udpm://239.255.76.67:{port}?ttl=0"


def _side(
    command: str, url: str, out: Path, *extra: str, env=None
) -> subprocess.Popen:
    return subprocess.Popen(
        [*CLI, command, "--scenario", "nominal", "--servo", "--lcm", url,
         "--out", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )  # fmt: skip


def _both(tmp_path: Path, url: str, duration: str, *robot_extra: str):
    robot = _side(
        "robot-sim", url, tmp_path / "robot", "--duration", duration,
        *robot_extra,
    )  # fmt: skip
    served = _side(
        "serve", url, tmp_path / "ctl", "--duration", duration,
        "--stale-periods", "200",
    )  # fmt: skip
    served_out = served.communicate(timeout=120)
    robot_out = robot.communicate(timeout=120)
    assert served.returncode == 0, served_out
    assert robot.returncode == 0, robot_out
    return (
        json.loads((tmp_path / "robot" / "metrics.json").read_text()),
        json.loads((tmp_path / "ctl" / "metrics.json").read_text()),
    )


def test_two_processes_in_lockstep_are_the_in_process_sampled_loop(tmp_path):
    robot, served = _both(tmp_path, _url(0), "0.3", "--lockstep")
    assert robot["status"] == served["status"] == "ok"
    assert robot["late_commands"] == 0
    logs = read_log(tmp_path / "robot" / "log.npz")
    scenario = load_scenario("nominal")
    scenario.servo = ServoConfig()
    reference = simulate(scenario, duration_s=0.3).logs
    for key in ("time", "q", "v", "actuation"):
        np.testing.assert_allclose(
            logs[key], reference[key], rtol=0, atol=1e-9, err_msg=key
        )
    assert served["tick_statistics"]["ticks"] == 301
    assert (tmp_path / "ctl" / "served_controller.dot").exists()


def test_two_processes_at_real_time_keep_the_limits_and_time_each_tick(
    tmp_path,
):
    robot, served = _both(tmp_path, _url(1), "5")
    assert robot["max_position_violation_rad"] <= 1e-3
    assert robot["max_velocity_violation_rad_s"] <= 1e-3
    assert max(robot["max_abs_error_steady_rad"]) <= 1e-2  # after 2 s
    assert 0.9 < robot["realtime_factor"] < 1.1  # paced, not free-running
    statistics = served["tick_statistics"]
    assert statistics["ticks"] > 4500
    for key in ("compute_p50_ms", "compute_p99_ms", "compute_max_ms"):
        assert 0.0 < statistics[key] < 1e3
    assert statistics["compute_p50_ms"] <= statistics["compute_p99_ms"]
    # serve's default: the MPC solves between the ticks, timed apart.
    for key in ("between_ticks_p50_ms", "between_ticks_p99_ms"):
        assert 0.0 < statistics[key] <= statistics["between_ticks_max_ms"]
    assert statistics["statuses_behind_between"] >= 0
    ticks = read_log(tmp_path / "ctl" / "ticks.npz")
    assert ticks["compute_s"].size == statistics["ticks"] - 1


class HandRobot:
    """The test as a robot: it publishes statuses at rest at the
    reference's start and records the commands it gets back."""

    def __init__(self, url: str) -> None:
        self.lcm = DrakeLcm(url)
        self.commands: list = []
        self.lcm.Subscribe(
            "PANDA_COMMAND",
            lambda data: self.commands.append(lcmt_panda_command.decode(data)),
        )
        self.positions = [0.0, 0.0, 0.0]

    def status(self, tick: int, positions=None, velocities=None) -> None:
        message = lcmt_panda_status()
        message.utime = tick * 1000
        message.num_joints = len(positions or self.positions)
        message.joint_position = list(positions or self.positions)
        message.joint_velocity = list(velocities or [0.0] * 3)
        unreported = (
            "joint_position_desired", "joint_velocity_desired",
            "joint_acceleration_desired", "joint_torque",
            "joint_torque_desired", "joint_torque_external",
        )  # fmt: skip
        for name in unreported:
            setattr(message, name, [0.0] * message.num_joints)
        message.control_mode = lcmt_panda_status.CONTROL_MODE_TORQUE
        self.lcm.Publish("PANDA_STATUS", message.encode())

    def answer(self, count: int, timeout_s: float = 30.0) -> None:
        end = time.monotonic() + timeout_s
        while len(self.commands) < count and time.monotonic() < end:
            self.lcm.HandleSubscriptions(10)
        assert len(self.commands) >= count, "no answer from serve"

    def drain(self, timeout_s: float) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.lcm.HandleSubscriptions(10)


FAILING_PLUGIN = """
import numpy as np
from pydrake.systems.framework import LeafSystem
from drake_smpc import register_controller


class FailsAtTheFifthTick(LeafSystem):
    def __init__(self, n):
        super().__init__()
        self.DeclareVectorInputPort("estimated_state", 2 * n)
        index = self.DeclareDiscreteState(n)
        self.DeclarePeriodicDiscreteUpdateEvent(0.001, 0.0, self._update)
        self.DeclareStateOutputPort("actuation", index)

    def _update(self, context, state):
        if context.get_time() > 0.0045:
            raise RuntimeError("a bug in the law")


register_controller(
    "fails-at-tick-5", lambda setting: FailsAtTheFifthTick(setting.num_joints)
)
"""


def _serve(url: str, out: Path, fault: str) -> subprocess.Popen:
    # 200 periods: this test's own loop is no real-time robot.
    extra = ["--duration", "10", "--stale-periods", "200"]
    if fault == "exception":
        (out / "failing_plugin.py").write_text(FAILING_PLUGIN)
        extra += ["--plugin", "failing_plugin", "--controller",
                  "fails-at-tick-5"]  # fmt: skip
    environment = os.environ | {"PYTHONPATH": str(out)}
    return _side("serve", url, out, *extra, env=environment)


@pytest.mark.parametrize(
    "fault, line",
    [
        ("stale", "held: stale status: none for 200 ms (200 periods)"),
        ("non-finite", "has a non-finite position or velocity"),
        ("exception", "raised RuntimeError: a bug in the law"),
        ("joints", "has 7 positions and 7 velocities; the controller drives"),
        ("ctrl-c", "interrupted (Ctrl-C)"),
    ],
)
def test_each_safety_path_sends_the_hold_command_and_exits_clearly(
    tmp_path, fault, line
):
    url = _url(10 + len(fault))
    served = _serve(url, tmp_path, fault)
    robot = HandRobot(url)
    robot.status(0)  # serve may not listen yet: resend until it answers
    end = time.monotonic() + 60
    while time.monotonic() < end:
        robot.lcm.HandleSubscriptions(100)
        if robot.commands:
            break
        robot.status(0)
    robot.answer(1)
    for tick in range(1, 5):
        robot.status(tick)
        robot.answer(tick + 1)
    answered = len(robot.commands)
    if fault == "non-finite":
        robot.status(5, velocities=[0.0, float("nan"), 0.0])
    elif fault == "joints":  # a status of 7 joints to a 3-joint arm
        robot.status(5, positions=[0.0] * 7, velocities=[0.0] * 7)
    elif fault == "exception":  # the plugin's law fails at t = 5 ms
        robot.status(5)
    elif fault == "ctrl-c":
        served.send_signal(signal.SIGINT)
    # "stale": no further status.
    stdout, stderr = served.communicate(timeout=60)
    robot.drain(0.3)
    expected = 130 if fault == "ctrl-c" else 4
    assert served.returncode == expected, (stdout, stderr)
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("drake-smpc: serve "), stderr
    assert line in last, stderr
    assert "Traceback" not in stderr
    hold = robot.commands[-1]
    assert len(robot.commands) == answered + 1  # the hold, nothing else
    assert hold.num_joint_torque == 3 and list(hold.joint_torque) == [0.0] * 3
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == ("interrupted" if fault == "ctrl-c" else "held")
