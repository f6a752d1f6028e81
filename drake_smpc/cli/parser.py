"""The command line's parser: every command and its options."""

from __future__ import annotations

import argparse

from drake_smpc.cli.commands import (
    run_bench,
    run_compare,
    run_controllers,
    run_diagram,
    run_modes,
    run_results,
    run_simulate,
    run_sweep_command,
)
from drake_smpc.config.loading import (
    scenario_names,
)


def _add_scenario_source(
    command: argparse.ArgumentParser, extra: str = ""
) -> None:
    """--scenario NAME | --config FILE (read by ``scenario_from``)."""
    source = command.add_mutually_exclusive_group()
    source.add_argument(
        "--scenario",
        default="nominal",
        help=f"named scenario{extra}: {', '.join(scenario_names())}",
    )
    source.add_argument(
        "--config",
        metavar="FILE.yaml",
        help="your own scenario file (named after its stem unless it says "
        "name:)",
    )


CONTROLLER_NAMES_HELP = (
    "sm-atmpc, pd, annc, cmpc, cmpc-2, cmpc-3, computed-torque, or one "
    "registered by a --plugin (`drake-smpc controllers` lists them)"
)
CONTROLLER_HELP = (
    CONTROLLER_NAMES_HELP
    + "; default: the scenario's controller: choice, else sm-atmpc"
)


def _add_servo(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--servo",
        action="store_true",
        help="run the controller as a torque-controlled arm runs it: the "
        "servo: defaults (1 kHz, 1 ms latency, 6e-6 rad encoders, velocity "
        "differentiated and low-passed at 200 Hz) unless the scenario has a "
        "servo: section",
    )


def _add_common(command: argparse.ArgumentParser, params: bool = True) -> None:
    """--params and --plugin, which every command that builds a loop takes
    (``controllers`` only --plugin)."""
    if params:
        command.add_argument(
            "--params",
            metavar="FILE.yaml",
            help="controller parameter YAML (default: the one the scenario "
            "names, else the paper's table)",
        )
    command.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import MODULE first (it registers controllers with "
        "drake_smpc.register_controller); repeatable",
    )


class HelpFormatter(argparse.HelpFormatter):
    """Adds "(default: X)" where an option has a real default and its help
    does not already say what the default is."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "default" not in text
            and not (default is None or default is False or default == [])
            and default is not argparse.SUPPRESS
            and action.option_strings
        ):
            text += " (default: %(default)s)"
        return text


HELP_FORMAT = HelpFormatter


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("drake_smpc")
    except PackageNotFoundError:
        return "unknown (not installed)"


def _command(
    commands,
    name: str,
    summary: str,
    scenario: str | None = "",
    common: bool = True,
) -> argparse.ArgumentParser:
    """A subcommand with the shared help format; --scenario/--config unless
    ``scenario`` is None (else its extra help for --scenario), and
    --params/--plugin if ``common``."""
    command = commands.add_parser(
        name, formatter_class=HELP_FORMAT, help=summary
    )
    if scenario is not None:
        _add_scenario_source(command, scenario)
    if common:
        _add_common(command)
    return command


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-smpc",
        formatter_class=HELP_FORMAT,
        description="Sliding mode-based adaptive tube MPC on a Drake arm.",
    )
    parser.add_argument(
        "--version", action="version", version=f"drake-smpc {_version()}"
    )
    commands = parser.add_subparsers(dest="command", required=True)
    _add_simulate(commands)
    _add_compare(commands)
    _add_diagram(commands)
    _add_sweep(commands)
    _add_modes(commands)
    _add_bench(commands)
    _add_controllers(commands)
    _add_results(commands)
    _add_serve(commands)
    _add_robot_sim(commands)
    return parser


def _add_lcm_side(command: argparse.ArgumentParser) -> None:
    """The options ``serve`` and ``robot-sim`` share."""
    from drake_smpc.cli.robot_commands import DEFAULT_LCM_URL

    command.add_argument(
        "--lcm",
        default=DEFAULT_LCM_URL,
        metavar="URL",
        help="the LCM both sides use (udpm://; ttl=0 keeps it on this "
        "machine)",
    )
    command.add_argument(
        "--robot",
        choices=("panda", "iiwa"),
        default="panda",
        help="the messages: drake-franka-driver's (torque control) or "
        "drake-iiwa-driver's (torque mode)",
    )
    command.add_argument(
        "--status-channel",
        metavar="NAME",
        help="the status channel (default: PANDA_STATUS or IIWA_STATUS, "
        "as Drake's drivers use)",
    )
    command.add_argument(
        "--command-channel",
        metavar="NAME",
        help="the command channel (default: PANDA_COMMAND or IIWA_COMMAND)",
    )
    command.add_argument("--controller", help=CONTROLLER_HELP)
    _add_servo(command)
    command.add_argument(
        "--duration",
        type=float,
        help="seconds of the robot's time (default: the scenario's "
        "duration_s)",
    )
    command.add_argument("--out", required=True, help="output folder")


def _add_serve(commands) -> None:
    """The ``serve`` command's options."""
    from drake_smpc.cli.robot_commands import run_serve
    from drake_smpc.config.scenario import MPC_SOLVE_TIMES, STALE_PERIODS

    serve = _command(
        commands,
        "serve",
        "run the scenario's controller as a process that answers a robot's "
        "status messages with torque commands over LCM",
    )
    _add_lcm_side(serve)
    serve.add_argument(
        "--stale-periods",
        type=int,
        default=STALE_PERIODS,
        help="hold the arm and stop when no status came for this many servo "
        "periods",
    )
    serve.add_argument(
        "--mpc-solve",
        choices=MPC_SOLVE_TIMES,
        default="between_ticks",
        help="when a tube MPC solves its QP (servo.mpc_solve; the torques "
        "are the same either way): between_ticks (default: half a period "
        "before its tick, so the tick does not wait for it) or at_tick "
        "(inside the tick, as `simulate` does by default)",
    )
    serve.set_defaults(run=run_serve)


def _add_robot_sim(commands) -> None:
    """The ``robot-sim`` command's options."""
    from drake_smpc.cli.robot_commands import run_robot_sim

    robot = _command(
        commands,
        "robot-sim",
        "run the scenario's arm as a simulated robot on LCM (status every "
        "servo period, paced at real time) for `serve` to drive",
    )
    _add_lcm_side(robot)
    robot.add_argument(
        "--lockstep",
        action="store_true",
        help="no real-time pacing: each status waits for its command "
        "(deterministic, for tests)",
    )
    robot.add_argument(
        "--seed", type=int, help="random seed (default: the scenario's)"
    )
    robot.set_defaults(run=run_robot_sim)


def _add_simulate(commands) -> None:
    """The ``simulate`` command's options."""
    simulate = _command(
        commands,
        "simulate",
        "run one scenario and write metrics, log and figure",
    )
    simulate.add_argument("--controller", help=CONTROLLER_HELP)
    _add_servo(simulate)
    simulate.add_argument(
        "--duration",
        type=float,
        help="seconds to simulate (default: the scenario's duration_s)",
    )
    simulate.add_argument(
        "--seed", type=int, help="random seed (default: the scenario's)"
    )
    simulate.add_argument("--out", required=True, help="output folder")
    simulate.add_argument(
        "--quiet", action="store_true", help="no progress bar"
    )
    simulate.add_argument(
        "--meshcat",
        action="store_true",
        help="draw the run live in Meshcat on localhost (real time)",
    )
    simulate.add_argument(
        "--meshcat-html",
        metavar="FILE.html",
        help="write a standalone 3-D replay of the run",
    )
    simulate.add_argument(
        "--no-figures",
        action="store_true",
        help="write metrics and logs only, not tracking.png (batch use)",
    )
    simulate.add_argument(
        "--svg",
        action="store_true",
        help="also write tracking.svg (vector; drawing it costs as much "
        "as the PNG)",
    )
    simulate.set_defaults(run=run_simulate)


def _add_compare(commands) -> None:
    """The ``compare`` command's options."""
    compare = _command(
        commands,
        "compare",
        "run every controller on a scenario; write the Table-1 analogue "
        "and Fig. 5-9",
        ", or 'all' (the paper's 3-joint scenarios: every named one but "
        "seven-joint)",
    )
    compare.add_argument(
        "--controllers",
        help="comma-separated names (default: all of them): "
        + CONTROLLER_NAMES_HELP,
    )
    compare.add_argument(
        "--duration", type=float, help="seconds to simulate each run"
    )
    compare.add_argument("--out", required=True, help="output folder")
    compare.add_argument(
        "--quiet", action="store_true", help="no progress bars"
    )
    compare.set_defaults(run=run_compare)


def _add_diagram(commands) -> None:
    """The ``diagram`` command's options."""
    diagram = _command(
        commands,
        "diagram",
        "write the block diagrams as DOT and SVG (graphviz)",
    )
    diagram.add_argument(
        "--controller",
        default="all",
        help="controller name, comma-separated names, or 'all'",
    )
    diagram.add_argument(
        "--depth",
        type=int,
        default=1,
        help="1: the controller as one block; 2: its inside too",
    )
    diagram.add_argument(
        "--loggers",
        action="store_true",
        help="draw the loggers too (left out by default)",
    )
    diagram.add_argument("--out", required=True, help="output folder")
    diagram.set_defaults(run=run_diagram)


def _add_sweep(commands) -> None:
    """The ``sweep`` command's options."""
    sweep = _command(
        commands, "sweep", "Monte Carlo robustness sweep on Dask distributed"
    )
    sweep.add_argument(
        "--runs", type=int, required=True, help="number of arm draws"
    )
    sweep.add_argument(
        "--controller",
        help="controller name, comma-separated names, or 'all' (default: "
        "the scenario's controller: choice, else sm-atmpc)",
    )
    sweep.add_argument(
        "--seed",
        type=int,
        default=0,
        help="sweep seed: run i is fixed by (seed, i)",
    )
    sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing Dask scheduler (tcp://host:port); default: a "
        "LocalCluster of worker processes",
    )
    sweep.add_argument(
        "--uncertainty",
        default="full",
        metavar="MODEL",
        help="draw model: a shipped one (full: link masses ±30 %%, payload "
        "0-2 kg, friction ×0.5-1.5, initial offsets; mass: link masses "
        "only; reference: full, gravity compensation 0.8-1.0 and a drawn "
        "reference up to 130 %% of the speed limits) or a YAML file of "
        "drake_smpc.studies.sweep.draws.DrawModel",
    )
    sweep.add_argument(
        "--workers",
        type=int,
        default=2,
        help="LocalCluster worker processes",
    )
    sweep.add_argument(
        "--duration", type=float, help="seconds to simulate each run"
    )
    sweep.add_argument("--out", required=True, help="output folder")
    sweep.add_argument("--quiet", action="store_true", help="no progress")
    sweep.set_defaults(run=run_sweep_command)


def _add_modes(commands) -> None:
    """The ``modes`` command's options."""
    modes = _command(
        commands,
        "modes",
        "every mode of the linearised closed loop at times of one run",
    )
    modes.add_argument("--controller", help=CONTROLLER_HELP)
    _add_servo(modes)
    modes.add_argument(
        "--times",
        required=True,
        help="comma-separated times of the run [s], e.g. 0.3,1,3,9.5",
    )
    modes.add_argument(
        "--limit", type=int, default=12, help="rows printed per time"
    )
    modes.add_argument("--out", required=True, help="output JSON file")
    modes.set_defaults(run=run_modes)


def _add_bench(commands) -> None:
    """The ``bench`` command's options."""
    bench = _command(
        commands,
        "bench",
        "measure MPC latency, controller cost, closed-loop speed",
        None,
        common=False,
    )
    bench.add_argument(
        "--quick", action="store_true", help="short version (< 1 minute)"
    )
    bench.add_argument("--out", required=True, help="output JSON file")
    bench.set_defaults(run=run_bench, plugin=[])


def _add_controllers(commands) -> None:
    """The ``controllers`` command's options."""
    listing = _command(
        commands,
        "controllers",
        "list every controller name (plugins included)",
        None,
        common=False,
    )
    _add_common(listing, params=False)
    listing.set_defaults(run=run_controllers)


def _add_results(commands) -> None:
    """The ``results`` command's options."""
    results = _command(
        commands,
        "results",
        "regenerate every table and figure the documentation quotes (compare "
        "--scenario all, every named scenario, the three 50-draw sweeps, "
        "the user's-arm examples, the constraint study) into one folder, "
        "with an index",
        None,
        common=False,
    )
    results.add_argument(
        "--short",
        action="store_true",
        help="a token size of each study (0.2 s runs, one draw): shows the "
        "command works, in seconds",
    )
    results.add_argument("--out", required=True, help="output folder")
    results.add_argument("--quiet", action="store_true", help="no progress")
    results.set_defaults(run=run_results, plugin=[])
