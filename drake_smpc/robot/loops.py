"""Running the two sides of ``robot/lcm_loop.py`` tick by tick.

- ``RobotLoop``: the simulated robot. It publishes its status at t_k and
  steps its plant to t_(k+1), then (unless in lockstep) waits for the wall
  clock to reach t_(k+1) before it publishes the next status. (Drake's
  ``Simulator.set_target_realtime_rate(1)`` paces before each step, so a
  status would leave a period early, at the start of the wait.) The
  command that answers status k is needed when it takes effect: at
  t_(k+1), when the latency block samples it (``servo.latency_s`` ≥ one
  period), or before the step itself at latency 0. In lockstep the robot
  waits for it; at real time one that has not come by then is counted
  late and the last one kept, as a robot does.
- ``ServedLoop``: the controller. Each status it receives is one servo
  tick at that status's time (the robot's clock drives it, as on
  hardware); the command goes out as soon as the tick has run. With
  ``servo.mpc_solve: between_ticks`` it then runs the controller's events
  between this tick and the next (the MPC's QP for the next tick, solved
  ahead), so the tick itself never waits for a solve. It records each
  tick's compute time and each between-ticks run's. Anything it cannot
  vouch for (a non-finite status or torque, a status not newer than the
  last, an exception in the tick) stops it with ``HeldArm`` after it has
  sent the hold command.

``run_lockstep`` runs both in one process over ``memq://``; ``serve`` and
``run_robot`` (``robot/processes.py``) each run one side as a process.
"""

from __future__ import annotations

import time as wall_clock
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import EventStatus

from drake_smpc.arm.plant import joint_limits, plant_constraints
from drake_smpc.closed_loop.divergence import DivergenceGuard
from drake_smpc.closed_loop.logs import logs_from_loggers
from drake_smpc.closed_loop.metrics import quantiles
from drake_smpc.errors import ConfigError
from drake_smpc.robot.interfaces import StatusSample
from drake_smpc.robot.lcm_loop import ServedController, SimulatedRobot

# A command that answers status k must reach a real-time robot before this
# share of the period has passed (the rest is the plant's step).
COMMAND_DEADLINE_SHARE = 0.9


class HeldArm(RuntimeError):
    """The served controller stopped and has sent the hold command; the
    message says why, in one line."""


def pump(lcm, timeout_s: float) -> None:
    """Handles every LCM message that arrived, waiting up to ``timeout_s``
    for the first. Drake's ``HandleSubscriptions`` handles one message per
    call and waits whole milliseconds: below one this polls, then sleeps
    50 µs (not to take a core from the other side).

    ``DrakeLcm`` queues one message per subscription and keeps the *first*:
    of the messages that arrive between two calls, the later ones are
    dropped (drake issue 15234; pydrake does not expose the queue's
    capacity). A tick longer than a period therefore loses the statuses
    that came during it, and the next tick answers the oldest of them
    (``missed_statuses`` counts the gap)."""
    if timeout_s >= 1e-3:
        handled = lcm.HandleSubscriptions(int(timeout_s * 1e3))
    else:
        handled = lcm.HandleSubscriptions(0)
        if handled == 0 and timeout_s > 0.0:
            wall_clock.sleep(min(timeout_s, 5e-5))
    while handled:
        handled = lcm.HandleSubscriptions(0)


def pump_until(lcm, done: Callable[[], bool], timeout_s: float) -> bool:
    """Pumps ``lcm`` until ``done()``: True when that came within
    ``timeout_s``."""
    end = wall_clock.perf_counter() + timeout_s
    pump(lcm, 0.0)
    while not done():
        left = end - wall_clock.perf_counter()
        if left <= 0.0:
            return False
        pump(lcm, left)
    return True


class RobotLoop:
    """The simulated robot, one servo period per ``step``."""

    def __init__(self, robot: SimulatedRobot, realtime: bool) -> None:
        scenario = robot.scenario
        self.robot = robot
        self.realtime = realtime
        self.period_s = scenario.servo.period_s
        self.simulator = Simulator(robot.diagram)
        self.context = self.simulator.get_mutable_context()
        robot.conditions.apply(robot.diagram, robot.plant, self.context)
        ApplySimulatorConfig(scenario.chosen_simulator_config(), self.simulator)
        self.constraints = plant_constraints(robot.plant, scenario.constraints)
        self.guard = DivergenceGuard(
            robot.plant,
            self.constraints,
            joint_limits(robot.plant),
            scenario.divergence,
        )
        self.simulator.set_monitor(self._monitor)
        self.tick = 0
        self.answered = -1  # the last status index a command answered
        self.commands_received = 0
        self.late_commands = 0
        self.wall_start_s = 0.0
        robot.lcm.Subscribe(robot.channels.command, self._on_command)

    def _on_command(self, data: bytes) -> None:
        message = self.robot.interface.command_type.decode(data)
        time_s = self.robot.interface.command_time_s(message)
        self.answered = max(self.answered, round(time_s / self.period_s))
        self.commands_received += 1

    def _monitor(self, context) -> EventStatus:
        self.guard.record(context)
        reason = self.guard.check(context)
        if reason is not None:
            return EventStatus.ReachedTermination(self.robot.diagram, reason)
        return EventStatus.Succeeded()

    def publish_status(self) -> None:
        publisher = self.robot.status_publisher
        publisher.ForcedPublish(publisher.GetMyContextFromRoot(self.context))

    def wait_for_answer(self, timeout_s: float) -> bool:
        """Waits for the command that answers the status of this tick: True
        when it came within ``timeout_s``."""
        return pump_until(
            self.robot.lcm, lambda: self.answered >= self.tick, timeout_s
        )

    def begin(self) -> None:
        """Starts the clock at t = 0 and publishes the first status. The
        events at t = 0 run first: the latency block's first sample is
        "no command yet", as on a robot, which applies nothing before its
        controller's first command takes effect."""
        self.simulator.Initialize()
        self.simulator.AdvancePendingEvents()
        self.wall_start_s = wall_clock.perf_counter()
        self.publish_status()

    def command_deadline_s(self) -> float:
        """At latency 0, how long the current tick's command may still take
        before the plant's step needs it [s]."""
        due = self.wall_start_s + (self.tick + COMMAND_DEADLINE_SHARE) * (
            self.period_s
        )
        return due - wall_clock.perf_counter()

    @property
    def latency_periods(self) -> int:
        return self.robot.scenario.servo.latency_periods

    def step(self) -> str | None:
        """Steps the plant to the next tick, runs that tick's events (the
        latency block samples the command received) and publishes the
        status; returns why the run diverged, or None. At real time the
        command of the last status counts late if it has not come when it
        takes effect: at latency 0 before the step (waited for until 90 %
        of the period), else when the latency block samples it."""
        if (
            self.realtime
            and self.latency_periods == 0
            and not self.wait_for_answer(self.command_deadline_s())
        ):
            self.late_commands += 1  # the step needs it now
        self.tick += 1
        status = self.simulator.AdvanceTo(self.tick * self.period_s)
        if status.reason() == status.ReturnReason.kReachedTerminationCondition:
            return status.message()
        if self.realtime:
            # Sleep (the other side may need the core), then take what came.
            due = self.wall_start_s + self.tick * self.period_s
            left = due - wall_clock.perf_counter()
            if left > 0.0:
                wall_clock.sleep(left)
            pump(self.robot.lcm, 0.0)
            if self.latency_periods > 0 and self.answered < self.tick - 1:
                self.late_commands += 1
        self.simulator.AdvancePendingEvents()
        self.publish_status()
        return None

    def hand_over_last_status(self, timeout_s: float) -> bool:
        """At the end of a run, re-publishes the last status every period
        until the command that answers it comes, as a robot keeps
        streaming its status: a controller whose ``DrakeLcm`` dropped that
        status (``pump``) would otherwise wait for one that never comes
        and hold. True when it was answered within ``timeout_s``."""
        end = wall_clock.perf_counter() + timeout_s
        while not self.wait_for_answer(self.period_s):
            if wall_clock.perf_counter() >= end:
                return False
            self.publish_status()
        return True

    def logs(self) -> dict[str, np.ndarray]:
        """The robot's logs (``time``, ``q``, ``v``, ``q_d``, ``v_d``,
        ``actuation``), as ``simulate`` logs them."""
        n = self.robot.plant.num_actuators()
        return logs_from_loggers(self.robot.loggers, self.context, n)


class ServedLoop:
    """The served controller, one servo tick per status."""

    def __init__(self, served: ServedController) -> None:
        self.served = served
        self.period_s = served.scenario.servo.period_s
        self.simulator = Simulator(served.diagram)
        ApplySimulatorConfig(
            served.scenario.chosen_simulator_config(), self.simulator
        )
        self.context = self.simulator.get_mutable_context()
        self.actuation = served.controller.GetOutputPort("actuation")
        self.pending: StatusSample | None = None
        self.received_at_s = 0.0
        self.first_time_s: float | None = None
        self.tick = -1
        self.last_positions: np.ndarray | None = None
        self.missed_statuses = 0
        self.repeated_statuses = 0
        self.first_tick_s = 0.0
        self.tick_times_s: list[float] = []
        self.compute_s: list[float] = []
        # Where the events between two ticks end (a share of the period),
        # or None: servo.mpc_solve at_tick puts none there.
        servo = served.scenario.servo
        self.between_ticks_share = (
            0.75 if servo.mpc_solve == "between_ticks" else None
        )
        self.between_s: list[float] = []
        self.statuses_behind_between = 0
        served.lcm.Subscribe(served.channels.status, self._on_status)

    def _on_status(self, data: bytes) -> None:
        self.pending = self.served.interface.decode_status(data)
        self.received_at_s = wall_clock.perf_counter()

    def _new_status_pending(self) -> bool:
        """Whether a status newer than the last tick's is pending; a repeat
        of the last one (a robot re-sending its first status until its
        controller answers) is dropped."""
        sample = self.pending
        if sample is None:
            return False
        if self.first_time_s is not None and self._index(sample) == self.tick:
            self.pending = None
            self.repeated_statuses += 1
            return False
        return True

    def _index(self, sample: StatusSample) -> int:
        """The tick of ``sample``: periods since the first status."""
        return round((sample.time_s - self.first_time_s) / self.period_s)

    @property
    def time_s(self) -> float:
        """The controller's time: the last tick's [s] (-T before any)."""
        return self.tick * self.period_s

    def wait_for_status(self, timeout_s: float) -> bool:
        """Waits for the next status: True when one came within
        ``timeout_s``."""
        return pump_until(self.served.lcm, self._new_status_pending, timeout_s)

    def run_tick(self) -> None:
        """The tick of the pending status: the controller at that status's
        time, then its command. Raises ``HeldArm`` (after the hold
        command) for what it must not answer."""
        sample, self.pending = self.pending, None
        try:
            self._tick(sample)
        except HeldArm as error:
            self.hold()
            raise error
        except Exception as error:
            raise self._held_after(
                error, f"the tick at t = {max(self.time_s, 0.0):.3f} s"
            ) from error
        compute = wall_clock.perf_counter() - self.received_at_s
        if self.tick == 0:
            self.first_tick_s = compute  # with the controller's initialization
        else:
            self.compute_s.append(compute)
            self.tick_times_s.append(self.time_s)
        if self.between_ticks_share is not None:
            self._run_between_ticks()

    def _held_after(self, error: Exception, where: str) -> HeldArm:
        """Sends the hold command; the ``HeldArm`` that says ``where``
        ``error`` was raised (its first line)."""
        self.hold()
        first = str(error).strip().splitlines()[0] if str(error) else ""
        return HeldArm(f"{where} raised {type(error).__name__}: {first}")

    def _run_between_ticks(self) -> None:
        """The controller's events in (t_k, t_k + share·T], after the
        command has left: the QP of the next tick when one is due. A status
        that came while they ran is counted (``statuses_behind_between``):
        its tick starts late by up to their time, which the tick's own
        compute time (from receipt) does not show."""
        start = wall_clock.perf_counter()
        try:
            self.simulator.AdvanceTo(
                self.time_s + self.between_ticks_share * self.period_s
            )
        except Exception as error:
            raise self._held_after(
                error,
                f"the controller's work after the tick at t = "
                f"{self.time_s:.3f} s",
            ) from error
        self.between_s.append(wall_clock.perf_counter() - start)
        pump(self.served.lcm, 0.0)
        if self._new_status_pending():
            self.statuses_behind_between += 1

    def _tick(self, sample: StatusSample) -> None:
        if not (
            np.isfinite(sample.positions).all()
            and np.isfinite(sample.velocities).all()
        ):
            raise HeldArm(
                f"the status at robot time {sample.time_s:.3f} s has a "
                "non-finite position or velocity"
            )
        n = self.actuation.size()
        if sample.positions.size != n or sample.velocities.size != n:
            # Checked here: Drake's status receivers abort the process.
            raise HeldArm(
                f"the status at robot time {sample.time_s:.3f} s has "
                f"{sample.positions.size} positions and "
                f"{sample.velocities.size} velocities; the controller drives "
                f"{n} joints"
            )
        self.last_positions = sample.positions  # where a hold holds
        if self.first_time_s is None:
            self._first_tick(sample)
        else:
            index = self._index(sample)
            if index <= self.tick:
                raise HeldArm(
                    f"stale status: robot time {sample.time_s:.4f} s is not "
                    f"newer than the last tick's ({self.time_s:.4f} s after "
                    "the first status)"
                )
            self.missed_statuses += index - self.tick - 1
            self.tick = index
            self.simulator.AdvanceTo(self.time_s)
            self.simulator.AdvancePendingEvents()  # the tick at t_k itself
        torque = self.actuation.Eval(
            self.served.controller.GetMyContextFromRoot(self.context)
        )
        if not np.isfinite(torque).all():
            raise HeldArm(
                f"the controller computed a non-finite torque at t = "
                f"{self.time_s:.3f} s"
            )
        publisher = self.served.command_publisher
        publisher.ForcedPublish(publisher.GetMyContextFromRoot(self.context))

    def _first_tick(self, sample: StatusSample) -> None:
        """Initialization twice: the status subscriber takes the first
        status in the first pass, the controller's own initialization
        (x̄(0) = x(0), v̂(0) = q̇(0)) reads it in the second."""
        self.first_time_s = sample.time_s
        self.tick = 0
        self.served.diagram.ExecuteInitializationEvents(self.context)
        self.simulator.Initialize()
        self.simulator.AdvancePendingEvents()  # the tick at t = 0

    def hold(self) -> None:
        """Sends the hold command (``RobotInterface.hold_command``) at the
        last finite measured position; nothing before a first status."""
        if self.last_positions is None:
            return
        served = self.served
        data = served.interface.hold_command(
            max(self.time_s, 0.0), self.last_positions
        )
        served.lcm.Publish(served.channels.command, data)

    def tick_statistics(self) -> dict[str, float | int]:
        """The per-tick compute time (status received → command sent) of
        the ticks after the first: p50 / p99 / max [ms], and the ticks that
        took longer than the period (``late_ticks``); the first tick's
        (it initializes the controller) apart."""
        compute = np.asarray(self.compute_s)
        if compute.size == 0:
            return {"ticks": 0 if self.tick < 0 else 1}
        period = self.period_s
        return {
            "ticks": int(compute.size) + 1,
            "first_tick_ms": self.first_tick_s * 1e3,
            "period_ms": period * 1e3,
            **_milliseconds("compute", compute),
            "late_ticks": int(np.count_nonzero(compute > period)),
            "missed_statuses": int(self.missed_statuses),
            "repeated_statuses": int(self.repeated_statuses),
            **self._between_statistics(),
        }

    def _between_statistics(self) -> dict[str, float | int]:
        """The work between ticks (``servo.mpc_solve: between_ticks``):
        p50 / p99 / max [ms] and the statuses that waited for it."""
        if not self.between_s:
            return {}
        return {
            **_milliseconds("between_ticks", self.between_s),
            "statuses_behind_between": int(self.statuses_behind_between),
        }


def _milliseconds(name: str, seconds) -> dict[str, float]:
    """``{name}_p50_ms``, ``_p99_ms``, ``_max_ms`` of wall times [s]."""
    return quantiles(
        np.asarray(seconds) * 1e3,
        {f"{name}_p50_ms": 50, f"{name}_p99_ms": 99, f"{name}_max_ms": 100},
    )


@dataclass
class LockstepRun:
    """What ``run_lockstep`` returns: the robot's logs (``time``, ``q``,
    ``v``, ``q_d``, ``v_d``, ``actuation``) and the served controller's
    ``tick_statistics`` (its compute per tick, no other process beside)."""

    logs: dict[str, np.ndarray]
    tick_statistics: dict[str, float | int]


def run_lockstep(
    robot: SimulatedRobot, served: ServedController, duration_s: float
) -> LockstepRun:
    """Both sides in this process over one ``memq://`` LCM, one tick per
    status. The same ``RobotLoop`` and ``ServedLoop`` run as two processes
    in ``robot/processes.py``."""
    url = robot.lcm.get_lcm_url()
    if served.lcm is not robot.lcm or not url.startswith("memq://"):
        raise ConfigError(
            "run_lockstep runs both sides on one memq:// LCM, got "
            f"{url!r}" + ("" if served.lcm is robot.lcm else " and another")
        )
    if served.models_gravity != robot.models_gravity:
        raise ConfigError(
            "the robot's firmware gravity feed-forward must be off exactly "
            "when the controller models gravity itself (models_gravity)"
        )
    robot_loop = RobotLoop(robot, realtime=False)
    served_loop = ServedLoop(served)

    def answer() -> None:
        if not served_loop.wait_for_status(0.0):
            raise RuntimeError("the status did not arrive over memq://")
        served_loop.run_tick()
        if not robot_loop.wait_for_answer(0.0):
            raise RuntimeError("the command did not arrive over memq://")

    robot_loop.begin()
    answer()
    for _ in range(int(round(duration_s / robot_loop.period_s))):
        if robot_loop.step() is not None:
            break
        answer()
    return LockstepRun(robot_loop.logs(), served_loop.tick_statistics())
