"""The two sides of the LCM loop as processes: ``serve`` (the controller,
``drake-smpc serve``) and ``run_robot`` (the simulated robot,
``drake-smpc robot-sim``). Each returns its report; the command line
writes it (metrics.json, and the ticks or the log).

While ``serve`` runs, Python's garbage collector is frozen and disabled
(the objects built before the first tick are moved out of its reach; a
tick allocates little and frees it by reference counting), so no
collection pauses a tick.
"""

from __future__ import annotations

import gc
import time as wall_clock
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drake_smpc.arm.plant import driven_joint_labels
from drake_smpc.closed_loop.metrics import compute_metrics
from drake_smpc.config.scenario import STALE_PERIODS
from drake_smpc.robot.lcm_loop import ServedController, SimulatedRobot
from drake_smpc.robot.loops import HeldArm, RobotLoop, ServedLoop

# How long each side waits for the other to start [s].
CONNECT_TIMEOUT_S = 30.0
# In lockstep, how long the robot waits for the command of one status [s].
LOCKSTEP_COMMAND_TIMEOUT_S = 5.0
# How long the robot re-sends its last status for its command after the
# run (``RobotLoop.hand_over_last_status``) [s].
FINAL_STATUS_TIMEOUT_S = 0.2


@dataclass
class ProcessReport:
    """What one side's run leaves: ``metrics`` (metrics.json), ``arrays``
    (its .npz: the ticks or the log), ``status`` (``ok``, ``held``,
    ``stopped``, ``diverged`` or ``interrupted``) and, unless ``ok``,
    ``reason``, one line."""

    metrics: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def status(self) -> str:
        return self.metrics["status"]

    @property
    def reason(self) -> str | None:
        return self.metrics.get("reason")


def serve(
    served: ServedController,
    duration_s: float,
    stale_periods: int = STALE_PERIODS,
    connect_timeout_s: float = CONNECT_TIMEOUT_S,
) -> ProcessReport:
    """Serves ``served`` until the status at ``duration_s`` (the robot's
    time since its first status) has been answered. A status older than
    ``stale_periods`` periods, a non-finite value, or an exception in a tick
    sends the hold command and ends the run ``held``; Ctrl-C sends it too
    and ends it ``interrupted``."""
    loop = ServedLoop(served)
    period = loop.period_s
    ticks = int(round(duration_s / period))
    status, reason = "ok", None
    gc.collect()
    gc.freeze()
    gc.disable()
    start = wall_clock.perf_counter()
    try:
        if not loop.wait_for_status(connect_timeout_s):
            raise HeldArm(
                f"no status on {served.channels.status} within "
                f"{connect_timeout_s:g} s (is the robot's driver or "
                "`drake-smpc robot-sim` running on the same --lcm?)"
            )
        loop.run_tick()
        while loop.tick < ticks:
            if not loop.wait_for_status(stale_periods * period):
                loop.hold()
                raise HeldArm(
                    f"stale status: none for {stale_periods * period * 1e3:g}"
                    f" ms ({stale_periods} periods) after t = "
                    f"{loop.time_s:.3f} s"
                )
            loop.run_tick()
    except HeldArm as error:
        status, reason = "held", str(error)
    except KeyboardInterrupt:
        loop.hold()
        status, reason = "interrupted", "interrupted (Ctrl-C)"
    finally:
        gc.enable()
        gc.unfreeze()
    wall_time = wall_clock.perf_counter() - start
    metrics: dict[str, Any] = {
        "side": "controller",
        "controller": served.name,
        "scenario": served.scenario.name,
        "robot": served.interface.name,
        "lcm_url": served.lcm.get_lcm_url(),
        "status_channel": served.channels.status,
        "command_channel": served.channels.command,
        "status": status,
        "duration_s": duration_s,
        "served_until_s": max(loop.time_s, 0.0),
        "wall_time_s": wall_time,
        "tick_statistics": loop.tick_statistics(),
    }
    if reason is not None:
        metrics["reason"] = reason
    arrays = {
        "time": np.asarray(loop.tick_times_s),
        "compute_s": np.asarray(loop.compute_s),
    }
    return ProcessReport(metrics, arrays)


def run_robot(
    robot: SimulatedRobot,
    duration_s: float,
    lockstep: bool = False,
    connect_timeout_s: float = CONNECT_TIMEOUT_S,
) -> ProcessReport:
    """Runs the simulated ``robot`` for ``duration_s``: at real time, a
    command that has not come when it is to take effect (``RobotLoop``) is
    counted late and the last one kept (as a robot does); with
    ``lockstep`` each status waits for its command. It waits
    ``connect_timeout_s`` for the first command, publishing its first
    status every 0.1 s meanwhile."""
    loop = RobotLoop(robot, realtime=not lockstep)
    status, reason = "ok", None
    loop.begin()
    waited = 0.0
    while not loop.wait_for_answer(0.1):
        waited += 0.1
        if waited >= connect_timeout_s:
            status = "stopped"
            reason = (
                f"no command on {robot.channels.command} within "
                f"{connect_timeout_s:g} s (is `drake-smpc serve` running on "
                "the same --lcm?)"
            )
            break
        loop.publish_status()
    loop.wall_start_s = wall_clock.perf_counter()
    ticks = int(round(duration_s / loop.period_s)) if status == "ok" else 0
    try:
        while loop.tick < ticks:
            if lockstep and not loop.wait_for_answer(
                LOCKSTEP_COMMAND_TIMEOUT_S
            ):
                status = "stopped"
                reason = (
                    f"no command for the status at t = "
                    f"{loop.tick * loop.period_s:.3f} s within "
                    f"{LOCKSTEP_COMMAND_TIMEOUT_S:g} s (lockstep)"
                )
                break
            divergence = loop.step()
            if divergence is not None:
                status, reason = "diverged", divergence
                break
        wall_time = wall_clock.perf_counter() - loop.wall_start_s
        last_answered = status == "ok" and loop.hand_over_last_status(
            FINAL_STATUS_TIMEOUT_S
        )
    except KeyboardInterrupt:
        status, reason = "interrupted", "interrupted (Ctrl-C)"
        wall_time = wall_clock.perf_counter() - loop.wall_start_s
        last_answered = False
    logs = loop.logs()
    stopped_at = loop.context.get_time()
    metrics = _robot_metrics(loop, logs, duration_s, lockstep)
    metrics |= {
        "status": status,
        "stopped_at_s": stopped_at,
        "wall_time_s": wall_time,
        "realtime_factor": stopped_at / wall_time if wall_time > 0 else None,
        # whether the robot saw the command for its last status (its
        # DrakeLcm may drop it as it drops any command that queues)
        "last_status_answered": last_answered,
    }
    if status != "ok":
        metrics["reason"] = reason
        metrics["settling_time_s"] = None  # it stopped; nothing settled
    return ProcessReport(metrics, logs)


def _robot_metrics(
    loop: RobotLoop,
    logs: dict[str, np.ndarray],
    duration_s: float,
    lockstep: bool,
) -> dict[str, Any]:
    """metrics.json's signal fields (as ``simulate``'s, limit violations at
    every integrator step) and the robot's link statistics."""
    robot = loop.robot
    constraints = loop.constraints
    metrics: dict[str, Any] = {
        "side": "robot",
        "scenario": robot.scenario.name,
        "robot": robot.interface.name,
        "lcm_url": robot.lcm.get_lcm_url(),
        "lockstep": lockstep,
        "duration_s": duration_s,
        "joints": driven_joint_labels(robot.plant),
        "servo_period_s": loop.period_s,
        "servo_latency_s": robot.scenario.servo.latency_s,
    }
    metrics |= compute_metrics(
        logs,
        constraints.position_ranges(),
        constraints.velocity_limits(),
        duration_s,
    )
    (
        metrics["max_position_violation_rad"],
        metrics["max_velocity_violation_rad_s"],
    ) = loop.guard.worst_violations()
    metrics["commands_received"] = loop.commands_received
    metrics["late_commands"] = loop.late_commands
    return metrics
