"""``drake-smpc bench``: how fast the pieces and the closed loop run.

Everything is measured in one process, side by side, so ratios are
meaningful on a noisy machine. Nothing here is a pass/fail test.
"""

from __future__ import annotations

import copy
import statistics
import tempfile
import time as wall_clock
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.solvers import OsqpSolver
from pydrake.systems.analysis import SimulatorConfig

from drake_smpc.config import (
    ControllerParams,
    Scenario,
    controller_params_for,
    load_scenario,
    scenario_names,
)
from drake_smpc.controllers import COMPUTED_TORQUE, SM_ATMPC
from drake_smpc.diagram import build_closed_loop
from drake_smpc.plant import make_arm_plant
from drake_smpc.simulation import simulate_closed_loop
from drake_smpc.stiffness import stiffness_along_run

THREE_JOINT_SCENARIO = "nominal"
SEVEN_JOINT_SCENARIO = "seven-joint"


def _summary(samples_s: list[float]) -> dict[str, float]:
    values = np.asarray(samples_s)
    return {
        "median_s": float(np.median(values)),
        "p99_s": float(np.percentile(values, 99)),
        "max_s": float(values.max()),
    }


def _params_with_horizon(
    scenario: Scenario, horizon_steps: int | None
) -> ControllerParams:
    params = copy.deepcopy(controller_params_for(scenario))
    if horizon_steps is not None:
        params.mpc.horizon_s = horizon_steps * params.mpc.period_s
    return params


def _osqp_setup_time(qp, repeats: int = 20) -> float:
    """OSQP's own setup time (CSC matrices, KKT factorization), which
    Drake's wrapper pays on every solve: median over ``repeats`` solves of
    the program as last updated."""
    solver = OsqpSolver()
    setups = []
    for _ in range(repeats):
        result = solver.Solve(qp.program, None, qp.solver_options)
        setups.append(result.get_solver_details().setup_time)
    return float(np.median(setups))


def mpc_update_latency(
    scenario_name: str,
    horizon_steps: int | None,
    updates: int,
    rebuild: str | None = None,
) -> dict[str, Any]:
    """Latency of the MPC's periodic update (read input, update the
    program, solve with OSQP, write the outputs) along a closed-loop
    nominal sequence: x̄ advanced by the applied input every Δt.
    ``rebuild``: None (in place), "program" or "transcription" (see
    ``NominalMpcQp.rebuild_each_step``)."""
    scenario = load_scenario(scenario_name)
    params = _params_with_horizon(scenario, horizon_steps)
    closed_loop = build_closed_loop(scenario, params)
    mpc = closed_loop.mpc
    qp = mpc.qp
    qp.rebuild_each_step = rebuild
    def fresh_context():
        context = mpc.CreateDefaultContext()
        mpc.GetInputPort("reference_trajectory").FixValue(
            context, AbstractValue.Make(closed_loop.reference)
        )
        return context

    context = fresh_context()
    nominal_state = closed_loop.initial_state.copy()
    port = mpc.GetInputPort("nominal_state")
    latencies, osqp_times, iterations = [], [], []
    warm_up = min(50, updates)
    for step in range(-warm_up, updates):
        context.SetTime(max(step, 0) * qp.period_s)
        port.FixValue(context, nominal_state)
        start = wall_clock.perf_counter()
        update = mpc.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update)
        applied = mpc.GetOutputPort("nominal_input").Eval(context)
        elapsed = wall_clock.perf_counter() - start
        nominal_state = qp.phi @ nominal_state + qp.gamma @ applied
        if step < 0:
            # Warm-up (not timed): the first updates of a process pay for
            # allocations and caches; restart the sequence afterwards.
            if step == -1:
                nominal_state = closed_loop.initial_state.copy()
                context = fresh_context()
            continue
        latencies.append(elapsed)
        solver = mpc.GetOutputPort("solver_statistics").Eval(context)
        iterations.append(solver[1])
        osqp_times.append(solver[3])
    result = _summary(latencies)
    result["osqp_solve_time_median_s"] = float(np.median(osqp_times))
    result["osqp_setup_time_median_s"] = _osqp_setup_time(qp)
    result["osqp_iterations_median"] = float(np.median(iterations))
    result["num_joints"] = qp.num_joints
    result["horizon_steps"] = qp.num_steps
    result["updates"] = updates
    return result


def auxiliary_cost(scenario_name: str, repeats: int) -> dict[str, float]:
    """One actuation-output plus time-derivative evaluation of the
    auxiliary controller (inputs changed every time, so nothing is cached)."""
    scenario = load_scenario(scenario_name)
    closed_loop = build_closed_loop(
        scenario, controller_params_for(scenario)
    )
    auxiliary = closed_loop.auxiliary
    context = auxiliary.CreateDefaultContext()
    n = auxiliary.num_joints
    generator = np.random.default_rng(0)
    nominal = closed_loop.initial_state
    auxiliary.GetInputPort("nominal_state").FixValue(context, nominal)
    auxiliary.GetInputPort("nominal_input").FixValue(context, np.ones(n))
    state_port = auxiliary.GetInputPort("estimated_state")
    actuation = auxiliary.GetOutputPort("actuation")
    samples = []
    for _ in range(repeats):
        state_port.FixValue(
            context, nominal + generator.normal(0.0, 0.01, 2 * n)
        )
        start = wall_clock.perf_counter()
        actuation.Eval(context)
        auxiliary.EvalTimeDerivatives(context)
        samples.append(wall_clock.perf_counter() - start)
    return {"median_s": float(statistics.median(samples)), "repeats": repeats}


# Closed-loop wall times vary by ±15 % from run to run on the shared 2-core
# VMs; each figure is the median of this many runs of one built diagram.
CLOSED_LOOP_REPEATS = 3


def closed_loop_speed(
    scenario_name: str,
    controller: str,
    duration_s: float,
    simulator_config: SimulatorConfig | None = None,
    repeats: int = 1,
) -> dict[str, Any]:
    """Wall time, real-time factor and integrator work of a run (with the
    scenario's ``simulator_config`` unless one is given): the median wall
    time of ``repeats`` runs of one built diagram, after an untimed 0.2 s
    run that loads what the first run of a process would pay for."""
    scenario = load_scenario(scenario_name)
    if simulator_config is not None:
        scenario.simulator_config = simulator_config
    params = controller_params_for(scenario)
    closed_loop = build_closed_loop(
        scenario, params, controller=controller, duration_s=duration_s
    )
    simulate_closed_loop(closed_loop, scenario, duration_s=0.2)
    results = [
        simulate_closed_loop(closed_loop, scenario, duration_s=duration_s)
        for _ in range(repeats)
    ]
    walls = [result.metrics["wall_time_s"] for result in results]
    result = results[0]
    wall_time = float(statistics.median(walls))
    return {
        "controller": controller,
        "scenario": scenario_name,
        "duration_s": duration_s,
        "wall_time_s": wall_time,
        "wall_times_s": walls,
        "realtime_factor": duration_s / wall_time,
        "integrator_steps": result.integrator_steps,
        "derivative_evaluations": result.metrics["derivative_evaluations"],
        "settling_time_s": result.metrics["settling_time_s"],
    }


# Drake's implicit schemes, which are not bound by the explicit stability
# limit but need the Jacobian (by differences here: Python systems).
INTEGRATION_SCHEMES = ("runge_kutta3", "implicit_euler", "radau3")


def integrator_comparison(
    scenario_name: str, duration_s: float
) -> dict[str, dict[str, Any]]:
    """The same SM-ATMPC run with each of ``INTEGRATION_SCHEMES`` at
    accuracy 1e-2 (the loosest) and the default."""
    comparison = {}
    default = load_scenario(scenario_name).simulator_config
    for scheme in INTEGRATION_SCHEMES:
        for accuracy in (1e-2, default.accuracy):
            config = copy.deepcopy(default)
            config.integration_scheme = scheme
            config.accuracy = accuracy
            comparison[f"{scheme}@{accuracy:g}"] = closed_loop_speed(
                scenario_name, SM_ATMPC, duration_s, config
            )
    return comparison


def closed_loop_stiffness(
    scenario_name: str, times_s: list[float]
) -> list[dict[str, Any]]:
    """The mode that bounds the explicit integrator's step, at ``times_s``
    of an SM-ATMPC run, next to the mean step taken (``stiffness.py``)."""
    scenario = load_scenario(scenario_name)
    return stiffness_along_run(
        scenario, controller_params_for(scenario), times_s
    )


SWEEP_WORKERS = 2


def machine_speed(repeats: int = 5000) -> dict[str, float]:
    """Two fixed workloads that involve none of this library's code, to
    compare bench runs across machines and moments (the shared VMs' speed
    varies up to 2x within an hour): one MultibodyPlant derivative
    evaluation of the 3-joint arm (C++, after a state change) and one small
    numpy expression (Python's per-call overhead)."""
    plant = make_arm_plant(load_scenario(THREE_JOINT_SCENARIO).plant.model)
    context = plant.CreateDefaultContext()
    plant.get_actuation_input_port().FixValue(
        context, np.zeros(plant.num_actuators())
    )
    state = plant.GetPositionsAndVelocities(context)
    start = wall_clock.perf_counter()
    for index in range(repeats):
        state[0] = 1e-6 * index
        plant.SetPositionsAndVelocities(context, state)
        plant.EvalTimeDerivatives(context)
    plant_cost = (wall_clock.perf_counter() - start) / repeats
    values = np.linspace(0.0, 1.0, 6)
    start = wall_clock.perf_counter()
    for _ in range(repeats):
        np.sin(values * 2.0 + 1.0)
    numpy_cost = (wall_clock.perf_counter() - start) / repeats
    return {"plant_derivative_s": plant_cost, "numpy_expression_s": numpy_cost}


def sweep_speed(runs: int, duration_s: float) -> dict[str, Any]:
    """Wall time of ``drake-smpc sweep --runs RUNS --controller all`` on
    ``SWEEP_WORKERS`` local Dask workers (cluster start included), and
    each controller's mean wall time per run."""
    from drake_smpc.controllers import controller_names
    from drake_smpc.sweep import draw_runs, load_records, run_sweep

    scenario = load_scenario(THREE_JOINT_SCENARIO)
    controllers = controller_names(controller_params_for(scenario))
    specs = draw_runs(
        THREE_JOINT_SCENARIO, runs, 0, controllers, duration_s=duration_s
    )
    with tempfile.TemporaryDirectory() as folder:
        start = wall_clock.perf_counter()
        run_sweep(specs, Path(folder), workers=SWEEP_WORKERS)
        wall_time = wall_clock.perf_counter() - start
        records = load_records(Path(folder), specs)
    per_run: dict[str, list[float]] = {}
    for spec, record in zip(specs, records, strict=True):
        per_run.setdefault(spec.controller, []).append(
            record["metrics"]["wall_time_s"]
        )
    return {
        "runs_per_controller": runs,
        "runs": len(specs),
        "duration_s": duration_s,
        "workers": SWEEP_WORKERS,
        "wall_time_s": wall_time,
        "mean_run_wall_time_s": {
            name: float(np.mean(times)) for name, times in per_run.items()
        },
    }


def run_benchmark(
    quick: bool,
    updates: int | None = None,
    duration_s: float | None = None,
    repeats: int | None = None,
    sweep_runs: int | None = None,
) -> dict[str, Any]:
    """Every figure of the benchmark, in one dictionary.

    ``quick`` shortens the sequences (150 MPC updates, 2 s closed loops,
    a 2-draw sweep); the explicit sizes override them (for tests). The full
    run's sweep is the issue's ``sweep --runs 50 --controller all``.
    """
    updates = updates or (150 if quick else 1000)
    duration = duration_s or (2.0 if quick else 10.0)
    repeats = repeats or (300 if quick else 2000)
    sweep_runs = sweep_runs or (2 if quick else 50)
    report: dict[str, Any] = {
        "quick": quick,
        "updates": updates,
        "closed_loop_duration_s": duration,
        "machine_speed_at_start": machine_speed(),
    }
    latency = {}
    # The two headline cases: 3 joints with N = 5, 7 joints N = 8.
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
    report["mpc_update"] = latency
    report["auxiliary_evaluation"] = {
        "3_joints": auxiliary_cost(THREE_JOINT_SCENARIO, repeats),
        "7_joints": auxiliary_cost(SEVEN_JOINT_SCENARIO, repeats),
    }
    loops = {}
    for label, scenario in (
        ("3_joints", THREE_JOINT_SCENARIO),
        ("7_joints", SEVEN_JOINT_SCENARIO),
    ):
        ours = closed_loop_speed(
            scenario, SM_ATMPC, duration, repeats=CLOSED_LOOP_REPEATS
        )
        theirs = closed_loop_speed(
            scenario, COMPUTED_TORQUE, duration, repeats=CLOSED_LOOP_REPEATS
        )
        loops[label] = {
            "sm_atmpc": ours,
            "drake_inverse_dynamics_controller": theirs,
            "wall_time_ratio": ours["wall_time_s"] / theirs["wall_time_s"],
        }
    report["closed_loop"] = loops
    # Every named scenario, each with its own SimulatorConfig (the 1 ms
    # sample-and-hold ones integrate at fixed steps).
    report["scenarios"] = {
        name: closed_loop_speed(
            name, SM_ATMPC, duration, repeats=CLOSED_LOOP_REPEATS
        )
        for name in scenario_names()
    }
    report["sweep"] = sweep_speed(sweep_runs, duration)
    report["integrators_3_joints"] = integrator_comparison(
        THREE_JOINT_SCENARIO, duration / 2.5
    )
    # Where the integrator's steps come from: late in the run (small tube)
    # the controller's own fastest mode bounds them.
    # (At 5, 20, 50, 95 % of the closed-loop duration; fewer if quick.)
    fractions = {
        "3_joints": [0.25, 1.0] if quick else [0.05, 0.2, 0.5, 0.95],
        "7_joints": [0.5] if quick else [0.2, 0.95],
    }
    report["stiffness"] = {
        label: closed_loop_stiffness(
            scenario, [fraction * duration for fraction in fractions[label]]
        )
        for label, scenario in (
            ("3_joints", THREE_JOINT_SCENARIO),
            ("7_joints", SEVEN_JOINT_SCENARIO),
        )
    }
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
    report["mpc_scaling_median_s"] = scaling
    report["machine_speed_at_end"] = machine_speed()
    report["mpc_scaling_osqp_iterations_median"] = iterations
    report["mpc_scaling_osqp_setup_time_median_s"] = setups
    return report


def summary_lines(report: dict[str, Any]) -> list[str]:
    """A short aligned table of the headline figures."""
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
    for label, entry in report["closed_loop"].items():
        ours = entry["sm_atmpc"]
        rows.append(
            (
                f"closed loop {label.replace('_', ' ')}",
                f"{ours['realtime_factor']:5.1f}x real time, "
                f"{ours['integrator_steps']} steps "
                f"({entry['wall_time_ratio']:.0f}x Drake's ID controller)",
            )
        )
    sweep = report["sweep"]
    rows.append(
        (
            f"sweep --runs {sweep['runs_per_controller']} --controller all",
            f"{sweep['wall_time_s']:5.1f} s wall for {sweep['runs']} runs "
            f"of {sweep['duration_s']:g} s on {sweep['workers']} workers",
        )
    )
    for name, entry in report["scenarios"].items():
        rows.append(
            (
                f"scenario {name}",
                f"{entry['realtime_factor']:5.1f}x real time, "
                f"{entry['integrator_steps']} steps",
            )
        )
    for label, entry in report["integrators_3_joints"].items():
        rows.append(
            (
                f"integrator {label}, {entry['duration_s']:g} s, 3 joints",
                f"{entry['realtime_factor']:5.1f}x real time, "
                f"{entry['integrator_steps']} steps, "
                f"{entry['derivative_evaluations']} derivatives",
            )
        )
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
    width = max(len(label) for label, _ in rows)
    return [f"{label:<{width}}  {value}" for label, value in rows]
