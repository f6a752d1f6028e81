"""The commands that run a side of the LCM loop: ``serve`` (the
controller, for a robot's driver or ``robot-sim``) and ``robot-sim`` (the
scenario's arm as a simulated robot)."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from drake_smpc.cli.arguments import (
    EXIT_DIVERGED,
    EXIT_HELD,
    EXIT_INTERRUPTED,
    output_folder,
    params_for,
    scenario_from,
)
from drake_smpc.config.loading import selected_controller
from drake_smpc.errors import ConfigError
from drake_smpc.io.files import write_json, write_log, write_text

# Drake's default LCM: UDP multicast, not leaving this machine (ttl=0).
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
EXIT_CODES = {
    "ok": 0,
    "held": EXIT_HELD,
    "stopped": EXIT_HELD,
    "diverged": EXIT_DIVERGED,
    "interrupted": EXIT_INTERRUPTED,
}


def _lcm(arguments: argparse.Namespace):
    from pydrake.lcm import DrakeLcm

    url = arguments.lcm
    if url.startswith("memq://"):
        raise ConfigError(
            "--lcm memq:// lives inside one process; two processes talk over "
            f"udpm:// (e.g. {DEFAULT_LCM_URL})"
        )
    if not url.startswith("udpm://"):
        raise ConfigError(f"--lcm {url!r}: give a udpm:// URL")
    try:
        return DrakeLcm(url)
    except RuntimeError as error:
        raise ConfigError(f"--lcm {url!r}: {error}") from None


def _side(arguments: argparse.Namespace):
    """The scenario (with a servo: section), the robot's interface, the
    channels, the duration and the controller."""
    from drake_smpc.robot.interfaces import robot_interface
    from drake_smpc.robot.lcm_loop import Channels

    scenario = scenario_from(arguments)
    if scenario.servo is None:
        raise ConfigError(
            f"scenario '{scenario.name}' has no servo: section; give one or "
            "--servo (a robot runs the controller as a periodic program)"
        )
    interface = robot_interface(arguments.robot)
    channels = Channels.of(
        interface, arguments.status_channel, arguments.command_channel
    )
    duration = arguments.duration or scenario.duration_s
    controller = arguments.controller or selected_controller(scenario)
    return scenario, interface, channels, duration, controller


def _finish(report, out, what: str) -> int:
    write_json(out / "metrics.json", report.metrics)
    if report.status != "ok":
        line = f"drake-smpc: {what} {report.status}: {report.reason}"
        print(line, file=sys.stderr)
    return EXIT_CODES[report.status]


def run_serve(arguments: argparse.Namespace) -> int:
    from drake_smpc.closed_loop.registry import find_controller
    from drake_smpc.reporting.drawing import diagram_dot
    from drake_smpc.robot.lcm_loop import build_served_controller
    from drake_smpc.robot.processes import serve

    scenario, interface, channels, duration, controller = _side(arguments)
    scenario.servo = dataclasses.replace(
        scenario.servo, mpc_solve=arguments.mpc_solve
    )
    if find_controller(controller).models_gravity:
        raise ConfigError(
            f"controller '{controller}' models gravity itself; a Panda's and "
            "an iiwa's firmware compensate it already"
        )
    out = output_folder(arguments.out)
    served = build_served_controller(
        scenario,
        params_for(arguments, scenario),
        controller,
        _lcm(arguments),
        interface,
        channels,
    )
    write_text(out / "served_controller.dot", diagram_dot(served.diagram))
    print(
        f"serving {controller} for scenario '{scenario.name}' to a "
        f"{interface.name} on {served.lcm.get_lcm_url()} "
        f"({channels.status} → {channels.command})",
        file=sys.stderr,
    )
    report = serve(served, duration, stale_periods=arguments.stale_periods)
    write_log(out / "ticks.npz", report.arrays)
    statistics = report.metrics["tick_statistics"]
    if statistics.get("ticks", 0) > 1:
        print(
            "ticks {ticks}: compute p50 {compute_p50_ms:.3f} ms, p99 "
            "{compute_p99_ms:.3f} ms, max {compute_max_ms:.3f} ms; "
            "{late_ticks} longer than the period".format(**statistics)
        )
    if "between_ticks_p50_ms" in statistics:
        print(
            "between ticks (the MPC's solve ahead): p50 "
            "{between_ticks_p50_ms:.3f} ms, p99 {between_ticks_p99_ms:.3f} "
            "ms, max {between_ticks_max_ms:.3f} ms; "
            "{statuses_behind_between} statuses waited for it".format(
                **statistics
            )
        )
    print(f"wrote {out}/metrics.json, ticks.npz, served_controller.dot")
    return _finish(report, out, "serve")


def run_robot_sim(arguments: argparse.Namespace) -> int:
    from drake_smpc.closed_loop.registry import find_controller
    from drake_smpc.reporting.drawing import diagram_dot
    from drake_smpc.reporting.tables import run_summary_lines
    from drake_smpc.robot.lcm_loop import build_simulated_robot
    from drake_smpc.robot.processes import run_robot

    scenario, interface, channels, duration, controller = _side(arguments)
    out = output_folder(arguments.out)
    if arguments.seed is not None:
        scenario.seed = arguments.seed
    robot = build_simulated_robot(
        scenario,
        _lcm(arguments),
        find_controller(controller).models_gravity,
        interface,
        channels,
    )
    write_text(out / "simulated_robot.dot", diagram_dot(robot.diagram))
    print(
        f"simulated {interface.name} for scenario '{scenario.name}' on "
        f"{robot.lcm.get_lcm_url()} ({channels.command} → "
        f"{channels.status}), "
        + ("lockstep" if arguments.lockstep else "real time"),
        file=sys.stderr,
    )
    report = run_robot(robot, duration, lockstep=arguments.lockstep)
    write_log(out / "log.npz", report.arrays)
    metrics = report.metrics
    metrics["controller"] = controller  # the one the robot was set up for
    if metrics["status"] == "ok":
        print("\n".join(run_summary_lines(metrics)))
    print(
        f"commands {metrics['commands_received']}, late "
        f"{metrics['late_commands']}; real-time factor "
        f"{metrics['realtime_factor'] or 0.0:.2f}"
    )
    print(f"wrote {out}/metrics.json, log.npz, simulated_robot.dot")
    return _finish(report, out, "robot-sim")
