"""The commands: each reads its arguments and calls one function of the
package.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import nullcontext
from pathlib import Path

from drake_smpc.cli.arguments import (
    EXIT_DIVERGED,
    RunBars,
    finish_meshcat,
    output_file,
    output_folder,
    params_for,
    parse_controllers,
    parse_times,
    progress_bar,
    scenario_from,
    start_meshcat,
)
from drake_smpc.config.loading import (
    load_scenario_source,
    paper_scenario_names,
    selected_controller,
)
from drake_smpc.errors import ConfigError
from drake_smpc.io.files import write_atomically, write_json, write_text
from drake_smpc.reporting.tables import mode_table_lines, run_summary_lines


def run_simulate(arguments: argparse.Namespace) -> int:
    from drake_smpc.reporting.figure_worker import (
        RunFigureWorker,
        figure_worker_useful,
    )

    scenario = scenario_from(arguments)
    if arguments.seed is not None:
        scenario.seed = arguments.seed
    params = params_for(arguments, scenario)
    controller = arguments.controller or selected_controller(scenario)
    out = output_folder(arguments.out)
    if arguments.meshcat_html:
        output_file(arguments.meshcat_html, "--meshcat-html")
    duration = arguments.duration or scenario.duration_s
    # The input is good: the figure's matplotlib work starts now, on the
    # other core, while this process imports Drake, builds and simulates.
    use_worker = not arguments.no_figures and figure_worker_useful()
    with RunFigureWorker() if use_worker else nullcontext() as figure_worker:
        from drake_smpc.closed_loop.diagram import build_closed_loop
        from drake_smpc.closed_loop.simulation import simulate_closed_loop
        from drake_smpc.reporting.run_files import (
            run_figure_layout,
            write_run,
        )

        meshcat = start_meshcat(arguments)
        closed_loop = build_closed_loop(
            scenario, params, controller, meshcat=meshcat, duration_s=duration
        )
        if figure_worker is not None:
            figure_worker.prepare(run_figure_layout(closed_loop))
        bar = progress_bar(arguments, duration, controller)
        result = simulate_closed_loop(
            closed_loop,
            scenario,
            duration_s=duration,
            progress=bar.callback,
            meshcat=meshcat,
            realtime_rate=1.0 if arguments.meshcat else 0.0,
        )
        bar.close()
        if meshcat is not None:
            finish_meshcat(arguments, meshcat)
        written = write_run(
            result,
            out,
            figures=not arguments.no_figures,
            figure_formats=("png", "svg") if arguments.svg else ("png",),
            figure_worker=figure_worker,
        )
    print("\n".join(run_summary_lines(result.metrics)))
    print(f"wrote {out}/" + ", ".join(path.name for path in written))
    if result.metrics["status"] != "ok":
        print(
            f"drake-smpc: the run diverged at t = "
            f"{result.metrics['diverged_at_s']:.3f} s: "
            f"{result.metrics['divergence_reason']}",
            file=sys.stderr,
        )
        return EXIT_DIVERGED
    return 0


def run_diagram(arguments: argparse.Namespace) -> int:
    from drake_smpc.closed_loop.diagram import build_closed_loop
    from drake_smpc.reporting.drawing import diagram_dot, render_svg

    if arguments.depth < 1:
        raise ConfigError(f"--depth must be ≥ 1, got {arguments.depth}")
    scenario = scenario_from(arguments)
    params = params_for(arguments, scenario)
    controllers = parse_controllers(arguments.controller)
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
    from drake_smpc.closed_loop.registry import controller_entries

    entries = controller_entries()
    width = max(len(name) for name in entries)
    for name, entry in entries.items():
        reads = f" (parameters: {', '.join(entry.sections)})"
        print(
            f"{name:<{width}}  {entry.summary}{reads if entry.sections else ''}"
        )
    return 0


def run_modes(arguments: argparse.Namespace) -> int:
    from drake_smpc.studies.sampled_modes import sampled_modes_along_run
    from drake_smpc.studies.stiffness import (
        ACCEPTANCE_BAND_RAD_S,
        modes_along_run,
    )

    scenario = scenario_from(arguments)
    params = params_for(arguments, scenario)
    times = parse_times(arguments.times)
    if max(times) > scenario.duration_s:
        raise ConfigError(
            f"--times reach {max(times)} s, past the scenario's duration "
            f"{scenario.duration_s} s"
        )
    if arguments.limit < 1:
        raise ConfigError(f"--limit must be ≥ 1, got {arguments.limit}")
    out = output_file(arguments.out)
    controller = arguments.controller or selected_controller(scenario)
    if scenario.servo is None:
        report = modes_along_run(scenario, params, times, controller=controller)
    else:  # the one-period map of the sampled loop
        report = sampled_modes_along_run(scenario, params, times, controller)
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
                    entry["time_s"],
                    entry["modes"],
                    arguments.limit,
                    ACCEPTANCE_BAND_RAD_S,
                )
            )
        )
        if scenario.servo is not None:
            radius = max(
                (mode["root_magnitude"] for mode in entry["modes"]),
                default=0.0,
            )
            print(
                f"  sampled at T = {scenario.servo.period_s * 1e3:g} ms: "
                f"largest |z| = {radius:.7f} (stable below 1)"
            )
    print(f"wrote {out}")
    return 0


def run_bench(arguments: argparse.Namespace) -> int:
    from drake_smpc.studies.bench.report import run_benchmark, summary_lines

    out = output_file(arguments.out)
    report = run_benchmark(quick=arguments.quick)
    write_json(out, report)
    print("\n".join(summary_lines(report)))
    print(f"wrote {out}")
    return 0


def run_sweep_command(arguments: argparse.Namespace) -> int:
    from drake_smpc.studies.sweep.draws import load_draw_model
    from drake_smpc.studies.sweep.run import execution_line
    from drake_smpc.studies.sweep.specs import draw_runs
    from drake_smpc.studies.sweep.study import run_sweep_study
    from drake_smpc.studies.sweep.summary import sweep_description

    source = (
        str(Path(arguments.config).resolve())
        if arguments.config
        else arguments.scenario
    )
    scenario = load_scenario_source(source)
    params_for(arguments, scenario)  # a bad --params fails here, not per run
    controllers = parse_controllers(
        arguments.controller or selected_controller(scenario)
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
    specs = draw_runs(
        source,
        arguments.runs,
        arguments.seed,
        controllers,
        model,
        arguments.duration,
        arguments.params,
    )
    bars = RunBars(arguments)
    report, computed = run_sweep_study(
        specs,
        description,
        out,
        _command_line(arguments),
        f"{arguments.runs} draws of the uncertainty model, scenario "
        f"'{scenario.name}'",
        scheduler=arguments.scheduler,
        workers=arguments.workers,
        progress=bars.for_study("sweep"),
        on_start=lambda execution: print(
            execution_line(execution), file=sys.stderr
        ),
    )
    bars.close()
    print(report)
    print(
        f"computed {len(computed)} runs, reused {len(specs) - len(computed)}"
        f"; wrote {out}/summary.json, summary.md, distributions.png"
    )
    return 0


def _command_line(arguments: argparse.Namespace) -> str:
    """The command as typed (for the reports' "Produced by")."""
    return "drake-smpc " + " ".join(
        sys.argv[1:] if arguments.argv is None else arguments.argv
    )


def run_compare(arguments: argparse.Namespace) -> int:
    from drake_smpc.reporting.tables import diverged_line, terminal_rows
    from drake_smpc.studies.compare import Comparison, run_comparison

    if arguments.config:
        scenarios = [arguments.config]
    elif arguments.scenario == "all":
        scenarios = paper_scenario_names()
    else:
        scenarios = [arguments.scenario]
    first = load_scenario_source(scenarios[0])  # a clear error for a bad name
    params = params_for(arguments, first)
    controllers = parse_controllers(arguments.controllers)
    out = output_folder(arguments.out)
    comparison = Comparison(
        params,
        arguments.duration,
        progress=lambda scenario, controller, duration: progress_bar(
            arguments, duration, f"{controller:>15} on {scenario}"
        ),
    )
    metrics, figures = run_comparison(
        comparison, scenarios, controllers, out, _command_line(arguments)
    )
    for scenario in metrics:
        figure_only = scenario in comparison.figure_only
        print(
            f"\nscenario '{scenario}'"
            + (" (run for Fig. 6, 8 and 9)" if figure_only else "")
        )
        print("\n".join(terminal_rows(metrics[scenario])))
    if comparison.figure_only:
        print(
            "\nfor Fig. 6, 8 and 9 it also ran "
            + "; ".join(
                f"{name} ({', '.join(comparison.results[name])})"
                for name in comparison.figure_only
            )
        )
    closing = diverged_line([m for by in metrics.values() for m in by.values()])
    if closing is not None:
        print(f"\n{closing}")
    stems = sorted({path.stem for path in figures})
    print(
        f"\nwrote {out}/comparison.json, comparison.md, "
        f"{', '.join(stems)} (PNG and SVG) and "
        "runs/<scenario>/<controller>/{metrics.json,log.npz}"
    )
    return 0


def run_results(arguments: argparse.Namespace) -> int:
    from drake_smpc.studies.results import regenerate_results

    out = output_folder(arguments.out)
    bars = RunBars(arguments)
    written = regenerate_results(
        out, short=arguments.short, progress=bars.for_study
    )
    bars.close()
    print(f"wrote {written[0]} and {', '.join(p.name for p in written[1:])}")
    return 0
