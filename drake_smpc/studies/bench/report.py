"""``drake-smpc bench``: every measurement in one report, and its summary
lines.
"""

from __future__ import annotations

from typing import Any

from drake_smpc.closed_loop.registry import COMPUTED_TORQUE, SM_ATMPC
from drake_smpc.config.loading import (
    scenario_names,
)
from drake_smpc.config.scenario import MPC_SOLVE_TIMES, ServoConfig
from drake_smpc.studies.bench.measure import (
    CLOSED_LOOP_REPEATS,
    SEVEN_JOINT_SCENARIO,
    SIMULATE_VARIANTS,
    SWEEP_WORKERS,
    THREE_JOINT_SCENARIO,
    auxiliary_cost,
    closed_loop_speed,
    closed_loop_stiffness,
    integrator_comparison,
    machine_speed,
    mpc_update_latency,
    probe_scale,
    served_tick_times,
    simulate_command_time,
    sweep_speed,
)
from drake_smpc.systems.kernels import kernel_form


def run_benchmark(
    quick: bool,
    updates: int | None = None,
    duration_s: float | None = None,
    repeats: int | None = None,
    sweep_runs: int | None = None,
    closed_loop_repeats: int | None = None,
    simulate_variants: tuple[str, ...] | None = None,
    sweep_workers: int = SWEEP_WORKERS,
) -> dict[str, Any]:
    """Every figure of the benchmark, in one dictionary.

    ``quick`` shortens the sequences (150 MPC updates, 2 s closed loops
    timed once each, a 2-draw sweep); the explicit sizes override them (for
    tests; ``sweep_workers`` = 0 runs the sweep in this process). The
    full run's sweep is the issue's ``sweep --runs 50
    --controller all``, its closed loops the median of
    ``CLOSED_LOOP_REPEATS``.
    """
    updates = updates or (150 if quick else 1000)
    duration = duration_s or (2.0 if quick else 10.0)
    repeats = repeats or (300 if quick else 2000)
    sweep_runs = sweep_runs or (2 if quick else 50)
    loop_repeats = closed_loop_repeats or (1 if quick else CLOSED_LOOP_REPEATS)
    report: dict[str, Any] = {
        "quick": quick,
        "updates": updates,
        "closed_loop_duration_s": duration,
        "machine_speed_at_start": machine_speed(),
    }
    report["mpc_update"] = _mpc_update(updates)
    report["auxiliary_evaluation"] = {
        "3_joints": auxiliary_cost(THREE_JOINT_SCENARIO, repeats),
        "7_joints": auxiliary_cost(SEVEN_JOINT_SCENARIO, repeats),
    }
    report["closed_loop"] = _closed_loops(duration, loop_repeats)
    # Every named scenario, each with its own SimulatorConfig (the 1 ms
    # sample-and-hold ones integrate at fixed steps).
    report["scenarios"] = {
        name: closed_loop_speed(name, SM_ATMPC, duration, repeats=loop_repeats)
        for name in scenario_names()
    }
    # The sampled form at 1 kHz with 1 ms latency beside the continuous
    # one (docs/method.md §15).
    report["scenarios_servo"] = {
        name: closed_loop_speed(
            name, SM_ATMPC, duration, repeats=loop_repeats, servo=ServoConfig()
        )
        for name in (THREE_JOINT_SCENARIO, SEVEN_JOINT_SCENARIO)
    }
    # The served controller's compute per tick, both MPC schedules.
    report["served_ticks"] = {
        f"{name}/{when}": served_tick_times(name, when, duration / 5)
        for name in (THREE_JOINT_SCENARIO, SEVEN_JOINT_SCENARIO)
        for when in MPC_SOLVE_TIMES
    }
    report["kernel_form"] = kernel_form()  # "aot", else numba's JIT
    report["simulate_command"] = simulate_command_time(
        THREE_JOINT_SCENARIO,
        duration,
        simulate_variants or tuple(SIMULATE_VARIANTS),
    )
    report["sweep"] = sweep_speed(sweep_runs, duration, sweep_workers)
    report["integrators_3_joints"] = integrator_comparison(
        THREE_JOINT_SCENARIO, duration / 2.5
    )
    report["stiffness"] = _stiffness(duration, quick)
    scaling, iterations, setups = _mpc_scaling(updates)
    report["mpc_scaling_median_s"] = scaling
    report["machine_speed_at_end"] = machine_speed()
    report["probe_scale"] = probe_scale(
        [report["machine_speed_at_start"], report["machine_speed_at_end"]]
    )
    report["mpc_scaling_osqp_iterations_median"] = iterations
    report["mpc_scaling_osqp_setup_time_median_s"] = setups
    return report


def _mpc_update(updates: int) -> dict[str, Any]:
    """The MPC update in place against rebuilt, on the issue's two
    headline cases: 3 joints with N = 5, 7 joints with N = 8."""
    latency = {}
    for label, scenario, steps in (
        ("3_joints", THREE_JOINT_SCENARIO, 5),
        ("7_joints", SEVEN_JOINT_SCENARIO, 8),
    ):
        in_place = mpc_update_latency(scenario, steps, updates)
        program = mpc_update_latency(scenario, steps, updates, "program")
        rebuilt = mpc_update_latency(scenario, steps, updates, "transcription")
        latency[label] = {
            "in_place": in_place,
            # The program rebuilt from cached matrices every step ...
            "rebuild_program": program,
            "rebuild_program_over_in_place": program["median_s"]
            / in_place["median_s"],
            # ... and the whole transcription (discretisation, condensed
            # matrices, program) every step, as a from-scratch MPC does.
            "rebuild": rebuilt,
            "rebuild_over_in_place": rebuilt["median_s"] / in_place["median_s"],
        }
    return latency


def _closed_loops(duration: float, repeats: int) -> dict[str, Any]:
    """SM-ATMPC's closed loop against Drake's InverseDynamicsController."""
    loops = {}
    for label, scenario in (
        ("3_joints", THREE_JOINT_SCENARIO),
        ("7_joints", SEVEN_JOINT_SCENARIO),
    ):
        ours = closed_loop_speed(scenario, SM_ATMPC, duration, repeats=repeats)
        theirs = closed_loop_speed(
            scenario, COMPUTED_TORQUE, duration, repeats=repeats
        )
        loops[label] = {
            "sm_atmpc": ours,
            "drake_inverse_dynamics_controller": theirs,
            "wall_time_ratio": ours["wall_time_s"] / theirs["wall_time_s"],
        }
    return loops


def _stiffness(duration: float, quick: bool) -> dict[str, Any]:
    """The loop's fastest modes at moments of the closed-loop run."""
    # Where the integrator's steps come from: late in the run (small tube)
    # the controller's own fastest mode bounds them.
    # (At 5, 20, 50, 95 % of the closed-loop duration; fewer if quick.)
    fractions = {
        "3_joints": [0.25, 1.0] if quick else [0.05, 0.2, 0.5, 0.95],
        "7_joints": [0.5] if quick else [0.2, 0.95],
    }
    return {
        label: closed_loop_stiffness(
            scenario, [fraction * duration for fraction in fractions[label]]
        )
        for label, scenario in (
            ("3_joints", THREE_JOINT_SCENARIO),
            ("7_joints", SEVEN_JOINT_SCENARIO),
        )
    }


def _mpc_scaling(updates: int) -> tuple[dict, dict, dict]:
    """The MPC update's median, OSQP iterations and set-up time for
    N = 5, 8, 20."""
    scaling, iterations, setups = {}, {}, {}
    for label, scenario in (
        ("3_joints", THREE_JOINT_SCENARIO),
        ("7_joints", SEVEN_JOINT_SCENARIO),
    ):
        runs = {
            f"N={steps}": mpc_update_latency(scenario, steps, updates // 2)
            for steps in (5, 8, 20)
        }
        scaling[label] = {key: run["median_s"] for key, run in runs.items()}
        iterations[label] = {
            key: run["osqp_iterations_median"] for key, run in runs.items()
        }
        setups[label] = {
            key: run["osqp_setup_time_median_s"] for key, run in runs.items()
        }
    return scaling, iterations, setups


def summary_lines(report: dict[str, Any]) -> list[str]:
    """A short aligned table of the headline figures."""
    rows = (
        _speed_rows(report)
        + _run_rows(report)
        + _stiffness_rows(report)
        + _scaling_rows(report)
    )
    width = max(len(label) for label, _ in rows)
    return [f"{label:<{width}}  {value}" for label, value in rows]


def _speed_rows(report: dict[str, Any]) -> list[tuple[str, str]]:
    """Machine speed, MPC update, auxiliary cost, closed loops, sweep."""
    rows = []
    for moment in ("start", "end"):
        speed = report[f"machine_speed_at_{moment}"]
        rows.append(
            (
                f"machine speed at the {moment}",
                f"plant derivative {speed['plant_derivative_s'] * 1e6:5.1f} "
                f"µs, numpy call {speed['numpy_expression_s'] * 1e6:4.1f} µs",
            )
        )
    for label, entry in report["mpc_update"].items():
        in_place = entry["in_place"]
        rows.append(
            (
                f"MPC update {label.replace('_', ' ')}, N="
                f"{in_place['horizon_steps']}",
                f"median {in_place['median_s'] * 1e6:6.0f} µs  p99 "
                f"{in_place['p99_s'] * 1e6:6.0f} µs  (OSQP "
                f"{in_place['osqp_solve_time_median_s'] * 1e6:4.0f} µs; "
                f"rebuild/in-place {entry['rebuild_over_in_place']:.2f}, "
                "program only "
                f"{entry['rebuild_program_over_in_place']:.2f})",
            )
        )
    for label, entry in report["auxiliary_evaluation"].items():
        rows.append(
            (
                f"auxiliary output+derivative {label.replace('_', ' ')}",
                f"median {entry['median_s'] * 1e6:6.0f} µs",
            )
        )
    scale = report["probe_scale"]
    rows.append(
        (
            "probe scale (this machine / 8 µs)",
            f"{scale:.2f}: a real-time factor times it, a wall time divided "
            "by it, is the reference machine's",
        )
    )
    for label, entry in report["closed_loop"].items():
        ours = entry["sm_atmpc"]
        rows.append(
            (
                f"closed loop {label.replace('_', ' ')}",
                f"{ours['realtime_factor']:5.1f}x real time "
                f"({ours['realtime_factor'] * scale:5.1f}x probe-scaled), "
                f"{ours['integrator_steps']} steps, "
                f"{ours['derivative_evaluations']} derivatives "
                f"({entry['wall_time_ratio']:.2f}x Drake's ID controller, "
                f"{entry['drake_inverse_dynamics_controller']['derivative_evaluations']}"
                " derivatives)",
            )
        )
    sweep = report["sweep"]
    rows.append(
        (
            f"sweep --runs {sweep['runs_per_controller']} --controller all",
            f"{sweep['wall_time_s']:5.1f} s wall "
            f"({sweep['wall_time_s'] / scale:5.1f} s probe-scaled) for "
            f"{sweep['runs']} runs of {sweep['duration_s']:g} s on "
            f"{sweep['workers']} workers",
        )
    )
    rows += _waiting_rows(report)
    return rows


def _waiting_rows(report: dict[str, Any]) -> list[tuple[str, str]]:
    """The simulate command's process against its simulation, and the
    tracking figure."""
    scale = report["probe_scale"]
    command = report["simulate_command"]
    form = report.get("kernel_form", "aot")
    rows = [
        (
            "loop kernels",
            "compiled ahead of time (systems/kernels.py)"
            if form == "aot"
            else "numba's JIT: ~0.6 s more at each start (the compiled "
            "module could not be built, or DRAKE_SMPC_KERNELS=jit)",
        )
    ]
    for label, entry in command.items():
        if label in ("scenario", "duration_s"):
            continue
        process = entry["process_wall_time_s"]
        simulation = entry["simulation_wall_time_s"]
        own = process - simulation
        rows.append(
            (
                f"simulate --scenario {command['scenario']}, "
                + label.replace("_", " "),
                f"process {process:5.2f} s, simulation {simulation:5.2f} s: "
                f"own cost (imports, build, files, figure) {own:4.2f} s, "
                f"{own / scale:4.2f} s probe-scaled (target 1.5 s)",
            )
        )
    if "no_figures" not in command:
        return rows
    bare = command["no_figures"]["process_wall_time_s"]
    for label in ("with_figure", "with_figure_and_svg"):
        if label not in command:
            continue
        figure = command[label]["process_wall_time_s"] - bare
        rows.append(
            (
                f"tracking figure ({label.replace('_', ' ')}), "
                f"{command['duration_s']:g} s run",
                f"{figure:5.2f} s ({figure / scale:5.2f} s probe-scaled; "
                "the process's wall time less --no-figures')",
            )
        )
        # The figure's worker can slow the simulation beside it (a shared
        # core): its own cost counted against the simulation run alone.
        alone = command["no_figures"]["simulation_wall_time_s"]
        own = command[label]["process_wall_time_s"] - alone
        rows.append(
            (
                "  the same, against the simulation alone",
                f"own cost {own:4.2f} s, {own / scale:4.2f} s probe-scaled "
                "(the process less the --no-figures run's simulation)",
            )
        )
    return rows


def _run_rows(report: dict[str, Any]) -> list[tuple[str, str]]:
    """The named scenarios and the integrators."""
    rows = []
    scale = report["probe_scale"]
    for name, entry in report["scenarios"].items():
        rows.append(
            (
                f"scenario {name}",
                f"{entry['realtime_factor']:5.1f}x real time "
                f"({entry['realtime_factor'] * scale:5.1f}x probe-scaled), "
                f"{entry['integrator_steps']} steps",
            )
        )
    for name, entry in report.get("scenarios_servo", {}).items():
        continuous = report["scenarios"][name]["wall_time_s"]
        rows.append(
            (
                f"scenario {name}, servo form (1 kHz, 1 ms latency)",
                f"{entry['realtime_factor']:5.1f}x real time "
                f"({entry['realtime_factor'] * scale:5.1f}x probe-scaled), "
                f"{entry['integrator_steps']} steps, "
                f"{entry['wall_time_s'] / continuous:.2f} × the continuous "
                "form's wall time",
            )
        )
    for entry in report.get("served_ticks", {}).values():
        rows.append(_served_tick_row(entry, scale))
    for label, entry in report["integrators_3_joints"].items():
        rows.append(
            (
                f"integrator {label}, {entry['duration_s']:g} s, 3 joints",
                f"{entry['realtime_factor']:5.1f}x real time, "
                f"{entry['integrator_steps']} steps, "
                f"{entry['derivative_evaluations']} derivatives",
            )
        )
    return rows


def _served_tick_row(
    entry: dict[str, Any], scale: float
) -> tuple[str, str]:
    """One served controller's compute per tick (probe-scaled: ÷ scale)."""
    value = (
        f"p50 / p99 / max {entry['compute_p50_ms']:.3f} / "
        f"{entry['compute_p99_ms']:.3f} / {entry['compute_max_ms']:.3f} ms "
        f"({entry['compute_p50_ms'] / scale:.3f} / "
        f"{entry['compute_p99_ms'] / scale:.3f} / "
        f"{entry['compute_max_ms'] / scale:.3f} ms probe-scaled), "
        f"{entry['late_ticks']} of {entry['ticks']} over the period"
    )
    if "between_ticks_p99_ms" in entry:
        value += (
            f"; between ticks p99 / max {entry['between_ticks_p99_ms']:.3f} "
            f"/ {entry['between_ticks_max_ms']:.3f} ms"
        )
    return (
        f"served tick, {entry['joints']} joints, MPC {entry['mpc_solve']}",
        value,
    )


def _stiffness_rows(report: dict[str, Any]) -> list[tuple[str, str]]:
    """The loop's fastest mode along the run."""
    rows = []
    for label, entries in report["stiffness"].items():
        for entry in entries:
            mode = entry["limiting_mode"]
            mean_step = entry["mean_step_s"]
            rows.append(
                (
                    f"fastest mode {label.replace('_', ' ')}, "
                    f"t = {entry['time_s']:g} s",
                    f"|λ| {mode['magnitude']:6.0f} 1/s: RK3 stable for h ≤ "
                    f"{mode['rk3_step_bound_s'] * 1e3:5.2f} ms, mean step "
                    + (
                        f"{mean_step * 1e3:5.2f} ms"
                        if mean_step is not None
                        else "–"
                    )
                    + f" ({mode['states'][0]})",
                )
            )
    return rows


def _scaling_rows(report: dict[str, Any]) -> list[tuple[str, str]]:
    """The MPC update against the horizon N."""
    rows = []
    for label, entry in report["mpc_scaling_median_s"].items():
        rows.append(
            (
                f"MPC scaling {label.replace('_', ' ')}",
                "  ".join(
                    f"{key} {value * 1e6:5.0f} µs ({count:g} it., setup "
                    f"{setup * 1e6:.0f} µs)"
                    for (key, value), count, setup in zip(
                        entry.items(),
                        report["mpc_scaling_osqp_iterations_median"][
                            label
                        ].values(),
                        report["mpc_scaling_osqp_setup_time_median_s"][
                            label
                        ].values(),
                        strict=True,
                    )
                ),
            )
        )
    return rows
