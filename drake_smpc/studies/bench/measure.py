"""The benchmark's measurements: MPC update latency, auxiliary cost, closed-
loop speed, integrators, stiffness, machine speed, sweep speed.
"""

from __future__ import annotations

import copy
import json
import statistics
import subprocess
import sys
import tempfile
import time as wall_clock
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.solvers import OsqpSolver
from pydrake.systems.analysis import SimulatorConfig

from drake_smpc.arm.plant import description_of, make_arm_plant
from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.metrics import quantiles
from drake_smpc.closed_loop.registry import SM_ATMPC
from drake_smpc.closed_loop.simulation import simulate_closed_loop
from drake_smpc.config.loading import (
    controller_params_for,
    load_scenario,
)
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import Scenario, ServoConfig
from drake_smpc.studies.stiffness import stiffness_along_run
from drake_smpc.systems.mpc.qp import NominalMpcQp
from drake_smpc.systems.mpc.system import SolverStatistics

THREE_JOINT_SCENARIO = "nominal"
SEVEN_JOINT_SCENARIO = "seven-joint"


def _summary(samples_s: list[float]) -> dict[str, float]:
    return quantiles(samples_s, {"median_s": 50, "p99_s": 99, "max_s": 100})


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


def rebuild_every_update(qp: NominalMpcQp, what: str) -> None:
    """Makes ``qp`` (this object only) write its program anew before every
    update (``what`` = "program"), or its whole transcription:
    discretisation, condensed matrices and program ("transcription"), with
    the linear cost computed term by term, as a from-scratch MPC does every
    step: the pattern Drake removed its linear MPC for."""
    if what not in ("program", "transcription"):
        raise ValueError(f"rebuild 'program' or 'transcription', not {what}")
    update = qp.update

    def rebuilding_update(*args, **kwargs) -> None:
        if what == "program":
            qp._build_program()
        else:
            qp._transcribe()
        update(*args, in_place=False, **kwargs)

    qp.update = rebuilding_update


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
    ``rebuild_every_update``)."""
    scenario = load_scenario(scenario_name)
    params = _params_with_horizon(scenario, horizon_steps)
    closed_loop = build_closed_loop(scenario, params)
    mpc = closed_loop.mpc
    qp = mpc.qp
    if rebuild is not None:
        rebuild_every_update(qp, rebuild)
    def fresh_context():
        context = mpc.CreateDefaultContext()
        mpc.GetInputPort("reference_trajectory").FixValue(
            context, AbstractValue.Make(closed_loop.reference)
        )
        return context

    context = fresh_context()
    nominal_state = closed_loop.initial_state.copy()
    port = mpc.GetInputPort("nominal_state")
    latencies, iterations = [], []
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
                mpc.solve_times.clear()
            continue
        latencies.append(elapsed)
        solver = mpc.GetOutputPort("solver_statistics").Eval(context)
        iterations.append(SolverStatistics(solver).iterations)
    osqp_times = mpc.solve_times.arrays()["osqp_solve_time_s"]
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
    servo: ServoConfig | None = None,
) -> dict[str, Any]:
    """Wall time, real-time factor and integrator work of a run (with the
    scenario's ``simulator_config`` unless one is given; in the sampled
    form with ``servo``): the median wall time of ``repeats`` runs of one
    built diagram, after an untimed 0.2 s run that loads what the first
    run of a process would pay for."""
    scenario = load_scenario(scenario_name)
    if simulator_config is not None:
        scenario.simulator_config = simulator_config
    scenario.servo = servo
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
    default = load_scenario(scenario_name).chosen_simulator_config()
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
    # The probe's plant keeps every link a body (10 bodies), as it was when
    # the reference reading (8 µs) was taken: the merged arm is faster.
    arm = description_of(load_scenario(THREE_JOINT_SCENARIO).plant)
    plant = make_arm_plant(replace(arm, merge_welded_links=False))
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


def sweep_speed(
    runs: int, duration_s: float, workers: int = SWEEP_WORKERS
) -> dict[str, Any]:
    """Wall time of ``drake-smpc sweep --runs RUNS --controller all`` on
    ``workers`` local Dask workers (cluster start included; 0: in this
    process), and each controller's mean wall time per run."""
    from drake_smpc.closed_loop.registry import controller_names
    from drake_smpc.studies.sweep.run import load_records, run_sweep
    from drake_smpc.studies.sweep.specs import draw_runs

    controllers = controller_names()
    specs = draw_runs(
        THREE_JOINT_SCENARIO, runs, 0, controllers, duration_s=duration_s
    )
    with tempfile.TemporaryDirectory() as folder:
        start = wall_clock.perf_counter()
        run_sweep(specs, Path(folder), workers=workers)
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
        "workers": workers,
        "wall_time_s": wall_time,
        "mean_run_wall_time_s": {
            name: float(np.mean(times)) for name, times in per_run.items()
        },
    }


# The machine the bench's targets are stated for: one plant derivative of
# the probe (``machine_speed``) takes this long there.
REFERENCE_PLANT_DERIVATIVE_S = 8e-6


def probe_scale(report_speeds: list[dict[str, float]]) -> float:
    """How much slower this machine ran than the reference one: the mean
    probe reading over ``REFERENCE_PLANT_DERIVATIVE_S``. A real-time factor
    times it, or a wall time divided by it, is the reference machine's."""
    readings = [speed["plant_derivative_s"] for speed in report_speeds]
    return float(np.mean(readings)) / REFERENCE_PLANT_DERIVATIVE_S


# The simulate processes the bench times: their option and what it does.
SIMULATE_VARIANTS = {
    "no_figures": ["--no-figures"],
    "with_figure": [],
    "with_figure_and_svg": ["--svg"],
}


def simulate_command_time(
    scenario_name: str,
    duration_s: float,
    variants: tuple[str, ...] = tuple(SIMULATE_VARIANTS),
) -> dict[str, Any]:
    """What a user waits for: the wall time of the whole ``drake-smpc
    simulate --scenario NAME --duration D`` process (import, build,
    simulation, files and the tracking figure) beside the simulation's own
    wall time (its metrics.json), for each of ``variants`` (keys of
    ``SIMULATE_VARIANTS``: with ``--no-figures``, as it comes with the PNG,
    with ``--svg``). A figure costs the difference to ``--no-figures``."""
    times: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as folder:
        for label in variants:
            out = Path(folder) / label
            command = [
                sys.executable, "-m", "drake_smpc", "simulate", "--scenario",
                scenario_name, "--duration", str(duration_s), "--quiet",
                "--out", str(out), *SIMULATE_VARIANTS[label],
            ]  # fmt: skip
            start = wall_clock.perf_counter()
            subprocess.run(command, check=True, capture_output=True)
            process = wall_clock.perf_counter() - start
            metrics = json.loads((out / "metrics.json").read_text())
            times[label] = {
                "process_wall_time_s": process,
                "simulation_wall_time_s": metrics["wall_time_s"],
            }
    return {"scenario": scenario_name, "duration_s": duration_s, **times}


def served_tick_times(
    scenario_name: str, mpc_solve: str, duration_s: float
) -> dict[str, Any]:
    """The served controller's compute per servo tick (status received →
    command sent, ``ServedLoop.tick_statistics``) at 1 kHz with 1 ms
    latency, its MPC solved ``mpc_solve`` (``servo.mpc_solve``): the
    lockstep loop over ``memq://`` in this process, so no robot process
    competes for the cores (``drake-smpc serve`` beside ``robot-sim``
    reports the real-time figures in its metrics.json)."""
    from pydrake.lcm import DrakeLcm

    from drake_smpc.robot.lcm_loop import (
        build_served_controller,
        build_simulated_robot,
    )
    from drake_smpc.robot.loops import run_lockstep

    scenario = load_scenario(scenario_name)
    scenario.servo = ServoConfig(mpc_solve=mpc_solve)
    lcm = DrakeLcm("memq://")
    robot = build_simulated_robot(scenario, lcm)
    served = build_served_controller(
        scenario, controller_params_for(scenario), SM_ATMPC, lcm
    )
    run = run_lockstep(robot, served, duration_s)
    return {
        "scenario": scenario_name,
        "joints": served.controller.GetOutputPort("actuation").size(),
        "mpc_solve": mpc_solve,
        "duration_s": duration_s,
        **run.tick_statistics,
    }
