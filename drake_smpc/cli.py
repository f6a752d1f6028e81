"""Command line: ``drake-smpc simulate ...`` (also ``python -m drake_smpc``).

Errors in the configuration print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from drake_smpc.config import (
    controller_params_for,
    load_controller_params,
    load_scenario,
    load_scenario_file,
    load_scenario_source,
    paper_scenario_names,
    scenario_names,
    selected_controller,
)
from drake_smpc.errors import ConfigError, IllPosedProblemError
from drake_smpc.run_files import write_atomically, write_json, write_text

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


def _or_na(value: Any) -> str:
    return "n/a" if value is None else str(value)


def _fraction(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.1%}"


def _nodes(nodes: dict[str, int | None] | None) -> str:
    if nodes is None:
        return "n/a"
    return f"{_or_na(nodes['f'])} / {_or_na(nodes['b'])}"


def _summary_lines(metrics: dict[str, Any]) -> list[str]:
    def joints(values: list[float] | None, digits: str) -> str:
        if values is None:
            return "n/a"
        return "  ".join(format(v, digits) for v in values)

    def violation(value: float | None, unit: str) -> str:
        return "n/a" if value is None else f"{value:.3g} {unit}"

    rows = [
        (
            "controller / scenario",
            f"{metrics['controller']} / {metrics['scenario']}",
        ),
        ("settling time [s]", joints(metrics["settling_time_s"], "8.2f")),
        ("RMSE t≥2 s [rad]", joints(metrics["rmse_steady_rad"], "8.1e")),
        (
            "max |e| t≥2 s [rad]",
            joints(metrics["max_abs_error_steady_rad"], "8.1e"),
        ),
        ("max |τ| [N·m]", joints(metrics["max_abs_torque_nm"], "8.1f")),
        (
            "limit violation q / q̇",
            f"{violation(metrics['max_position_violation_rad'], 'rad')} / "
            f"{violation(metrics['max_velocity_violation_rad_s'], 'rad/s')}",
        ),
        ("tube violation", _fraction(metrics["tube_violation_fraction"])),
        ("MPC failures", _or_na(metrics["mpc_failures"])),
        ("MPC backup solves", _or_na(metrics.get("mpc_backup_solves"))),
        ("NN nodes F / B", _nodes(metrics["nn_nodes"])),
        ("real-time factor", f"{metrics['realtime_factor']:.1f}x"),
    ]
    if metrics.get("mpc_solve_time_s"):
        times = metrics["mpc_solve_time_s"]
        rows.insert(
            -1,
            (
                "MPC solve median / p99",
                f"{times['median'] * 1e6:.0f} / {times['p99'] * 1e6:.0f} µs",
            ),
        )
    width = max(len(label) for label, _ in rows)
    return [f"{label:<{width}}  {value}" for label, value in rows]


def _progress_bar(arguments, duration: float, label: str):
    from drake_smpc.progress import ProgressBar

    enabled = not arguments.quiet and sys.stderr.isatty()
    return ProgressBar(duration, label, enabled)


def _start_meshcat(arguments: argparse.Namespace):
    if not (arguments.meshcat or arguments.meshcat_html):
        return None
    from pydrake.geometry import Meshcat

    meshcat = Meshcat()
    if arguments.meshcat:
        print(f"Meshcat is serving the arm at {meshcat.web_url()}", flush=True)
    return meshcat


def _finish_meshcat(arguments: argparse.Namespace, meshcat) -> None:
    from drake_smpc.visualization import write_static_html

    if arguments.meshcat_html:
        path = Path(arguments.meshcat_html)
        write_static_html(meshcat, path)
        print(f"wrote the 3-D replay {path}")
    else:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    if arguments.meshcat and sys.stdin.isatty():
        input(f"replay at {meshcat.web_url()}; press Enter to quit ")


def output_folder(text: str, flag: str = "--out") -> Path:
    """The folder ``text``, checked before any work (so a run never finds
    an unwritable output only at its end): a folder or nothing yet, under
    a folder we may write in. It is created when the first file is
    written, so bad input leaves nothing behind."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{flag} {path} exists and is not a folder")
    _check_writable_place(path, path, flag)
    return path


def output_file(text: str, flag: str = "--out") -> Path:
    """The file ``text``, checked like ``output_folder``: not a folder, in
    a folder (or a place for one) we may write in."""
    path = Path(text)
    if path.is_dir():
        raise ConfigError(f"{flag} {path} is a folder; give a file name")
    _check_writable_place(path.parent, path, flag)
    return path


def _check_writable_place(folder: Path, path: Path, flag: str) -> None:
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{flag} {path}: {existing} is not a folder")
    try:  # a real write (permission bits do not stop root; mounts do)
        handle, probe = tempfile.mkstemp(dir=existing, prefix=".probe-")
        os.close(handle)
        os.remove(probe)
    except OSError as error:
        raise ConfigError(
            f"{flag} {path}: cannot write in {existing} ({error.strerror})"
        ) from None


def _check_numbers(arguments: argparse.Namespace) -> None:
    """The CLI's numbers, before anything runs: finite positive durations,
    seeds ≥ 0, at least one worker, run, row or level."""
    duration = getattr(arguments, "duration", None)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ConfigError(
            f"--duration must be a finite number of seconds > 0, got "
            f"{duration:g}"
        )
    seed = getattr(arguments, "seed", None)
    if seed is not None and not 0 <= seed < 2**32:
        raise ConfigError(f"--seed must be in [0, 2**32), got {seed}")
    for flag in ("workers", "runs", "limit", "depth"):
        value = getattr(arguments, flag, None)
        if value is not None and value < 1:
            raise ConfigError(f"--{flag} must be ≥ 1, got {value}")


def run_simulate(arguments: argparse.Namespace) -> int:
    from drake_smpc.run_files import write_run
    from drake_smpc.simulation import simulate

    scenario = _scenario_from(arguments)
    if arguments.seed is not None:
        scenario.seed = arguments.seed
    params = _params_for(arguments, scenario)
    controller = arguments.controller or selected_controller(scenario)
    out = output_folder(arguments.out)
    if arguments.meshcat_html:
        output_file(arguments.meshcat_html, "--meshcat-html")
    duration = arguments.duration or scenario.duration_s
    bar = _progress_bar(arguments, duration, controller)
    meshcat = _start_meshcat(arguments)
    result = simulate(
        scenario,
        params,
        duration_s=arguments.duration,
        controller=controller,
        progress=bar.callback,
        meshcat=meshcat,
        realtime_rate=1.0 if arguments.meshcat else 0.0,
    )
    bar.close()
    if meshcat is not None:
        _finish_meshcat(arguments, meshcat)
    write_run(result, out)
    print("\n".join(_summary_lines(result.metrics)))
    print(f"wrote {out}/metrics.json, log.npz, tracking.png, tracking.svg")
    if result.metrics["status"] != "ok":
        print(
            f"drake-smpc: the run diverged at t = "
            f"{result.metrics['diverged_at_s']:.3f} s: "
            f"{result.metrics['divergence_reason']}",
            file=sys.stderr,
        )
        return EXIT_DIVERGED
    return 0


def _params_for(arguments: argparse.Namespace, scenario):
    """--params over the scenario's table, else that table."""
    return controller_params_for(scenario, arguments.params)


def _parse_controllers(text: str | None, params) -> list[str]:
    """Comma-separated names; empty or 'all' means every controller."""
    from drake_smpc.controllers import controller_names

    known = controller_names(params)
    if not text or text == "all":
        return known
    chosen = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in chosen if name not in known]
    if unknown:
        raise ConfigError(
            f"unknown controller '{unknown[0]}'; choose from: "
            f"{', '.join(known)}"
        )
    return chosen


def run_diagram(arguments: argparse.Namespace) -> int:
    from drake_smpc.diagram import build_closed_loop
    from drake_smpc.drawing import diagram_dot, render_svg

    if arguments.depth < 1:
        raise ConfigError(f"--depth must be ≥ 1, got {arguments.depth}")
    scenario = _scenario_from(arguments)
    params = _params_for(arguments, scenario)
    controllers = _parse_controllers(arguments.controller, params)
    out = output_folder(arguments.out)
    for controller in controllers:
        closed_loop = build_closed_loop(
            scenario, params, controller=controller, loggers=arguments.loggers
        )
        dot = diagram_dot(closed_loop, max_depth=arguments.depth)
        write_text(out / f"{controller}.dot", dot)
        write_atomically(
            out / f"{controller}.svg",
            lambda p, text=dot: render_svg(text, p),
        )
        print(f"wrote {out}/{controller}.dot, {controller}.svg")
    return 0


def run_controllers(arguments: argparse.Namespace) -> int:
    from drake_smpc.controllers import controller_entries

    params = (
        load_controller_params(arguments.params)
        if arguments.params
        else load_controller_params()
    )
    entries = controller_entries(params)
    width = max(len(name) for name in entries)
    for name, entry in entries.items():
        print(f"{name:<{width}}  {entry.summary}")
    return 0


def _parse_times(text: str) -> list[float]:
    """'0.3,1,3' → [0.3, 1.0, 3.0]; each finite and ≥ 0."""
    try:
        times = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise ConfigError(
            f"--times takes comma-separated seconds, got '{text}'"
        ) from None
    if not times or not all(np.isfinite(t) and t >= 0.0 for t in times):
        raise ConfigError(f"--times needs finite times ≥ 0, got '{text}'")
    return times


def _scenario_from(arguments: argparse.Namespace):
    if arguments.config:
        return load_scenario_file(arguments.config)
    return load_scenario(arguments.scenario)


def mode_table_lines(
    time_s: float, modes: list[dict[str, Any]], limit: int
) -> list[str]:
    """One time's modes: the least damped oscillatory mode below 100 rad/s
    and the fastest mode first, then the rest by damping ratio."""
    from drake_smpc.stiffness import ACCEPTANCE_BAND_RAD_S

    oscillatory = [
        mode
        for mode in modes
        if mode["oscillatory"] and mode["magnitude"] < ACCEPTANCE_BAND_RAD_S
    ]
    first = []
    if oscillatory:
        first.append(min(oscillatory, key=lambda m: m["damping_ratio"]))
    if modes:
        fastest = max(modes, key=lambda m: m["magnitude"])
        if fastest not in first:
            first.append(fastest)
    rest = sorted(
        (mode for mode in modes if mode not in first),
        key=lambda m: m["damping_ratio"],
    )
    rows = (first + rest)[:limit]
    lines = [
        f"t = {time_s:g} s: {len(modes)} modes, {len(oscillatory)} "
        f"oscillatory below {ACCEPTANCE_BAND_RAD_S:g} rad/s"
        + (
            f"; least damped ζ = {first[0]['damping_ratio']:.3f}"
            if oscillatory
            else ""
        ),
        f"  {'|λ| [1/s]':>10} {'ζ':>7} {'f [Hz]':>8} {'RK3 h ≤ [ms]':>13}"
        "  states",
    ]
    for mode in rows:
        lines.append(
            f"  {mode['magnitude']:10.3g} {mode['damping_ratio']:7.3f} "
            f"{mode['frequency_hz']:8.3g} "
            f"{1e3 * mode['rk3_step_bound_s']:13.3g}  "
            + "; ".join(mode["states"])
        )
    if len(modes) > len(rows):
        lines.append(f"  ... {len(modes) - len(rows)} more in the JSON file")
    return lines


def run_modes(arguments: argparse.Namespace) -> int:
    from drake_smpc.stiffness import modes_along_run

    scenario = _scenario_from(arguments)
    params = _params_for(arguments, scenario)
    times = _parse_times(arguments.times)
    if max(times) > scenario.duration_s:
        raise ConfigError(
            f"--times reach {max(times)} s, past the scenario's duration "
            f"{scenario.duration_s} s"
        )
    if arguments.limit < 1:
        raise ConfigError(f"--limit must be ≥ 1, got {arguments.limit}")
    out = output_file(arguments.out)
    controller = arguments.controller or selected_controller(scenario)
    report = modes_along_run(scenario, params, times, controller=controller)
    write_json(
        out,
        {
            "scenario": scenario.name,
            "controller": controller,
            "times": report,
        },
    )
    for entry in report:
        print(
            "\n".join(
                mode_table_lines(
                    entry["time_s"], entry["modes"], arguments.limit
                )
            )
        )
    print(f"wrote {out}")
    return 0


def run_bench(arguments: argparse.Namespace) -> int:
    from drake_smpc.bench import run_benchmark, summary_lines

    out = output_file(arguments.out)
    report = run_benchmark(quick=arguments.quick)
    write_json(out, report)
    print("\n".join(summary_lines(report)))
    print(f"wrote {out}")
    return 0


def run_sweep_command(arguments: argparse.Namespace) -> int:
    from drake_smpc.draw_model import load_draw_model
    from drake_smpc.plotting import plot_sweep_distributions
    from drake_smpc.sweep import (
        draw_runs,
        load_records,
        run_sweep,
        summarize,
        summary_markdown,
        sweep_description,
        worst_joint_values,
    )

    source = (
        str(Path(arguments.config).resolve())
        if arguments.config
        else arguments.scenario
    )
    scenario = load_scenario_source(source)
    params = _params_for(arguments, scenario)
    controllers = _parse_controllers(
        arguments.controller or selected_controller(scenario), params
    )
    model = load_draw_model(arguments.uncertainty)
    out = output_folder(arguments.out)
    description = sweep_description(
        source,
        arguments.runs,
        arguments.seed,
        controllers,
        arguments.duration,
        model,
    )
    _check_same_sweep(out / "sweep.json", description)
    write_json(out / "sweep.json", description)
    specs = draw_runs(
        source,
        arguments.runs,
        arguments.seed,
        controllers,
        model,
        arguments.duration,
        arguments.params,
    )
    computed = run_sweep(
        specs,
        out,
        scheduler=arguments.scheduler,
        workers=arguments.workers,
        progress=not arguments.quiet and sys.stderr.isatty(),
    )
    records = load_records(out, specs)
    summary = summarize(records)
    write_json(out / "summary.json", summary)
    command = "drake-smpc " + " ".join(
        sys.argv[1:] if arguments.argv is None else arguments.argv
    )
    report = summary_markdown(summary, command)
    write_text(out / "summary.md", report)
    plot_sweep_distributions(
        worst_joint_values(records),
        f"{arguments.runs} draws of the uncertainty model, scenario "
        f"'{scenario.name}'",
        out / "distributions",
    )
    print(report)
    print(
        f"computed {len(computed)} runs, reused {len(specs) - len(computed)}"
        f"; wrote {out}/summary.json, summary.md, distributions.png"
    )
    return 0


def _check_same_sweep(path: Path, description: dict[str, Any]) -> None:
    """A folder holds one sweep: more runs or controllers may be added, but
    the scenario, seed, duration and draw model must match."""
    if not path.is_file():
        return
    previous = json.loads(path.read_text())
    for key in ("scenario", "seed", "duration_s"):
        if previous.get(key) != description[key]:
            raise ConfigError(
                f"{path.parent} holds a sweep with {key} = "
                f"{previous.get(key)!r}, not {description[key]!r}; use "
                "another --out"
            )
    if previous.get("draw_model") != description["draw_model"]:
        raise ConfigError(
            f"{path.parent} holds a sweep of another draw model (its "
            "sweep.json has it); use another --out"
        )


def run_compare(arguments: argparse.Namespace) -> int:
    from drake_smpc.comparison import (
        Comparison,
        markdown_report,
        terminal_rows,
        write_figures,
    )
    from drake_smpc.run_files import write_run

    if arguments.config:
        scenarios = [arguments.config]
    elif arguments.scenario == "all":
        scenarios = paper_scenario_names()
    else:
        scenarios = [arguments.scenario]
    first = load_scenario_source(scenarios[0])  # a clear error for a bad name
    params = _params_for(arguments, first)
    controllers = _parse_controllers(arguments.controllers, params)
    out = output_folder(arguments.out)
    comparison = Comparison(
        params,
        arguments.duration,
        progress=lambda scenario, controller, duration: _progress_bar(
            arguments, duration, f"{controller:>15} on {scenario}"
        ),
    )
    for scenario in scenarios:
        for controller in controllers:
            result = comparison.run(scenario, controller)
            # Written as each run ends: an interrupted comparison keeps them.
            write_run(
                result,
                out / "runs" / result.metrics["scenario"] / controller,
                figures=False,
            )
    scenarios = list(comparison.results)  # by name (a --config's too)
    figure_scenario = "nominal" if "nominal" in scenarios else scenarios[0]
    figures = write_figures(comparison, figure_scenario, controllers, out)
    metrics = comparison.metrics(scenarios)
    write_json(out / "comparison.json", metrics)
    command = "drake-smpc " + " ".join(
        sys.argv[1:] if arguments.argv is None else arguments.argv
    )
    report = markdown_report(metrics, command)
    write_text(out / "comparison.md", report)
    for scenario in scenarios:
        print(f"\nscenario '{scenario}'")
        print("\n".join(terminal_rows(metrics[scenario])))
    stems = sorted({path.stem for path in figures})
    print(
        f"\nwrote {out}/comparison.json, comparison.md, "
        f"{', '.join(stems)} (PNG and SVG) and "
        "runs/<scenario>/<controller>/{metrics.json,log.npz}"
    )
    return 0


def _add_scenario_source(
    command: argparse.ArgumentParser, extra: str = ""
) -> None:
    """--scenario NAME | --config FILE (read by ``_scenario_from``)."""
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


CONTROLLER_HELP = (
    "sm-atmpc, pd, annc, cmpc, cmpc-2, cmpc-3, computed-torque, or one "
    "registered by a --plugin (`drake-smpc controllers` lists them); "
    "default: the scenario's controller: choice, else sm-atmpc"
)


def _add_common(command: argparse.ArgumentParser) -> None:
    """--params and --plugin, which every command that builds a loop takes."""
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
    simulate = _command(
        commands,
        "simulate",
        "run one scenario and write metrics, log and figure",
    )
    simulate.add_argument("--controller", help=CONTROLLER_HELP)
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
    simulate.set_defaults(run=run_simulate)

    compare = _command(
        commands,
        "compare",
        "run every controller on a scenario; write the Table-1 analogue "
        "and Fig. 5-9",
        ", or 'all' (every scenario of the paper's 3-joint arm)",
    )
    compare.add_argument(
        "--controllers",
        help="comma-separated names (default: all): " + CONTROLLER_HELP,
    )
    compare.add_argument(
        "--duration", type=float, help="seconds to simulate each run"
    )
    compare.add_argument("--out", required=True, help="output folder")
    compare.add_argument(
        "--quiet", action="store_true", help="no progress bars"
    )
    compare.set_defaults(run=run_compare)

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
        "drake_smpc.draw_model.DrawModel",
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

    modes = _command(
        commands,
        "modes",
        "every mode of the linearised closed loop at times of one run",
    )
    modes.add_argument("--controller", help=CONTROLLER_HELP)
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

    listing = _command(
        commands,
        "controllers",
        "list every controller name (plugins included)",
        None,
    )
    listing.set_defaults(run=run_controllers)
    return parser


def _file_of(arguments: argparse.Namespace, source: str) -> str:
    """The file that holds an ill-posed field: the scenario (--config, or
    the shipped one named by --scenario) or the parameters (--params, or
    the table the scenario names)."""
    config = getattr(arguments, "config", None)
    scenario = config or getattr(arguments, "scenario", None) or "nominal"
    if source == "scenario":
        return config or f"scenario '{scenario}'"
    params = getattr(arguments, "params", None)
    return params or f"the parameter table of scenario '{scenario}'"


def main(argv: list[str] | None = None) -> int:
    """Runs one command. Exit status: 0 done, 2 bad input (``ConfigError``,
    one line), 3 a run diverged, 130 interrupted (Ctrl-C, one line); any
    other exception is a bug and keeps its traceback (exit 1)."""
    arguments = make_parser().parse_args(argv)
    arguments.argv = argv
    try:
        if arguments.plugin:
            from drake_smpc.controllers import load_plugin

        for module in arguments.plugin:
            load_plugin(module)
        _check_numbers(arguments)
        return arguments.run(arguments)
    except IllPosedProblemError as error:
        where = _file_of(arguments, error.source)
        print(f"drake-smpc: error: {where}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ConfigError as error:
        print(f"drake-smpc: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(
            "drake-smpc: interrupted; finished results are kept",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
