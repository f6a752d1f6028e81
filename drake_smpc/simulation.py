"""Run a scenario: build the diagram, simulate with Drake, collect results."""

from __future__ import annotations

import time as wall_clock
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.systems.analysis import (
    ApplySimulatorConfig,
    Simulator,
    SimulatorConfig,
)

from drake_smpc.config import (
    ControllerParams,
    Scenario,
    SimulatorOptions,
    load_controller_params,
)
from drake_smpc.diagram import ClosedLoop, build_closed_loop
from drake_smpc.metrics import compute_metrics, solve_time_summary
from drake_smpc.mpc import STATISTICS_FIELDS

CONTROLLER_NAME = "sm-atmpc"


@dataclass
class SimulationResult:
    """Logged signals (``logs``, each (size, samples)) and ``metrics``."""

    logs: dict[str, np.ndarray]
    metrics: dict[str, Any]
    closed_loop: ClosedLoop
    integrator_steps: int


def make_simulator(
    closed_loop: ClosedLoop, options: SimulatorOptions
) -> Simulator:
    """A Simulator on a fresh context, with the error-controlled scheme."""
    simulator = Simulator(closed_loop.diagram, closed_loop.create_context())
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme=options.integration_scheme,
            max_step_size=options.max_step_size_s,
            accuracy=options.accuracy,
            use_error_control=True,
        ),
        simulator,
    )
    return simulator


def collect_logs(closed_loop: ClosedLoop, context) -> dict[str, np.ndarray]:
    """Named arrays from every logger (see ``log.npz`` in the README)."""
    n = closed_loop.plant.num_actuators()

    def data(name: str) -> np.ndarray:
        return closed_loop.loggers[name].FindLog(context).data()

    state = data("state")
    desired = data("desired_state")
    nominal = data("nominal_state")
    diagnostics = data("diagnostics")
    statistics = data("mpc_statistics")
    logs = {
        "time": closed_loop.loggers["state"].FindLog(context).sample_times(),
        "q": state[:n],
        "v": state[n:],
        "q_d": desired[:n],
        "v_d": desired[n:],
        "q_nominal": nominal[:n],
        "v_nominal": nominal[n:],
        "nominal_input": data("nominal_input"),
        "tau": data("torque"),
        "xe": diagnostics[: 2 * n],
        "gamma": diagnostics[2 * n],
        "nodes_f": diagnostics[2 * n + 1],
        "nodes_b": diagnostics[2 * n + 2],
        "tube_clipped": diagnostics[2 * n + 3],
    }
    for index, name in enumerate(STATISTICS_FIELDS):
        logs[f"mpc_{name}"] = statistics[index]
    return logs


def simulate(
    scenario: Scenario,
    params: ControllerParams | None = None,
    simulator_options: SimulatorOptions | None = None,
    duration_s: float | None = None,
) -> SimulationResult:
    """Simulates ``scenario`` with SM-ATMPC and returns logs and metrics."""
    params = params or load_controller_params()
    options = simulator_options or SimulatorOptions()
    duration = float(
        duration_s if duration_s is not None else scenario.duration_s
    )
    if not duration > 0:
        raise ValueError(f"duration must be positive, got {duration}")
    closed_loop = build_closed_loop(scenario, params, options)
    simulator = make_simulator(closed_loop, options)
    start = wall_clock.perf_counter()
    simulator.AdvanceTo(duration)
    wall_time = wall_clock.perf_counter() - start
    context = simulator.get_context()
    logs = collect_logs(closed_loop, context)
    metrics: dict[str, Any] = {
        "controller": CONTROLLER_NAME,
        "scenario": scenario.name,
        "status": "ok",
        "duration_s": duration,
        "seed": scenario.seed,
    }
    metrics.update(
        compute_metrics(
            logs,
            np.asarray(scenario.constraints.position_rad),
            np.asarray(scenario.constraints.velocity_rad_s),
            duration,
        )
    )
    # Sample k ≥ 1 holds the statistics of the solve at t_{k−1}.
    solve_times = logs["mpc_solve_time_s"][1:]
    metrics["mpc_failures"] = int(logs["mpc_failures_total"][-1])
    metrics["mpc_solve_time_s"] = solve_time_summary(solve_times)
    metrics["nn_nodes"] = {
        "f": int(logs["nodes_f"][-1]),
        "b": int(logs["nodes_b"][-1]),
    }
    steps = simulator.get_integrator().get_num_steps_taken()
    metrics["integrator_steps"] = int(steps)
    metrics["wall_time_s"] = wall_time
    metrics["realtime_factor"] = duration / wall_time
    return SimulationResult(
        logs=logs,
        metrics=metrics,
        closed_loop=closed_loop,
        integrator_steps=int(steps),
    )
