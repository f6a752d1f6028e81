"""Run a scenario: build the diagram, simulate with Drake, collect results."""

from __future__ import annotations

import time as wall_clock
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import (
    ApplySimulatorConfig,
    Simulator,
    SimulatorConfig,
)
from pydrake.systems.framework import EventStatus

from drake_smpc.config import (
    ControllerParams,
    Scenario,
    SimulatorOptions,
    scenario_controller_params,
)
from drake_smpc.controllers import SM_ATMPC
from drake_smpc.diagram import ClosedLoop, build_closed_loop
from drake_smpc.metrics import compute_metrics, solve_time_summary
from drake_smpc.mpc import STATISTICS_FIELDS
from drake_smpc.visualization import RECORDING_FRAMES_PER_SECOND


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


def joint_labels(closed_loop: ClosedLoop) -> list[str]:
    """'joint 2', 'joint 4', … for the actuated joints of the arm."""
    plant = closed_loop.plant
    return [
        "joint "
        + plant.get_joint_actuator(index).joint().name().removeprefix("joint")
        for index in plant.GetJointActuatorIndices()
    ]


def collect_logs(closed_loop: ClosedLoop, context) -> dict[str, np.ndarray]:
    """Named arrays from every logger (see ``log.npz`` in the README).

    Signals a controller does not have (nominal state, tube, MPC
    statistics) are absent.
    """
    n = closed_loop.plant.num_actuators()
    loggers = closed_loop.loggers

    def data(name: str) -> np.ndarray:
        return loggers[name].FindLog(context).data()

    state = data("state")
    desired = data("desired_state")
    logs = {
        "time": loggers["state"].FindLog(context).sample_times(),
        "q": state[:n],
        "v": state[n:],
        "q_d": desired[:n],
        "v_d": desired[n:],
        "tau": data("torque"),
    }
    if "nominal_state" in loggers:
        nominal = data("nominal_state")
        logs["q_nominal"] = nominal[:n]
        logs["v_nominal"] = nominal[n:]
        logs["nominal_input"] = data("nominal_input")
    if "diagnostics" in loggers:
        diagnostics = data("diagnostics")
        logs["xe"] = diagnostics[: 2 * n]
        logs["gamma"] = diagnostics[2 * n]
        logs["nodes_f"] = diagnostics[2 * n + 1]
        logs["nodes_b"] = diagnostics[2 * n + 2]
        logs["tube_clipped"] = diagnostics[2 * n + 3]
    if "mpc_statistics" in loggers:
        statistics = data("mpc_statistics")
        for index, name in enumerate(STATISTICS_FIELDS):
            logs[f"mpc_{name}"] = statistics[index]
    return logs


def controller_metrics(
    logs: dict[str, np.ndarray], closed_loop: ClosedLoop
) -> dict[str, Any]:
    """MPC and network fields of metrics.json (None where they do not
    apply to the controller)."""
    metrics: dict[str, Any] = {
        "mpc_failures": None,
        "mpc_solve_time_s": None,
        "nn_nodes": None,
    }
    if "mpc_solve_time_s" in logs:
        # Sample k ≥ 1 holds the statistics of the solve at t_{k−1}.
        metrics["mpc_failures"] = int(logs["mpc_failures_total"][-1])
        metrics["mpc_solve_time_s"] = solve_time_summary(
            logs["mpc_solve_time_s"][1:]
        )
    if "nodes_f" in logs:
        metrics["nn_nodes"] = {
            "f": int(logs["nodes_f"][-1]),
            "b": int(logs["nodes_b"][-1]),
        }
    elif closed_loop.ports.fixed_network_nodes is not None:
        metrics["nn_nodes"] = {
            "f": closed_loop.ports.fixed_network_nodes,
            "b": None,
        }
    return metrics


def simulate(
    scenario: Scenario,
    params: ControllerParams | None = None,
    simulator_options: SimulatorOptions | None = None,
    duration_s: float | None = None,
    controller: str = SM_ATMPC,
    progress: Callable[[float], None] | None = None,
    meshcat: Meshcat | None = None,
    realtime_rate: float = 0.0,
) -> SimulationResult:
    """Simulates ``scenario`` with ``controller``; returns logs and metrics.

    ``progress(t)``, if given, is called with the simulated time after every
    integrator step (a Simulator monitor: it does not change the steps).
    With ``meshcat`` the run is drawn and recorded there (the visualizers'
    publish events add step boundaries, so the numbers can differ in the
    last digits from a run without); ``realtime_rate`` > 0 paces it.
    """
    params = params or scenario_controller_params(scenario)
    options = simulator_options or SimulatorOptions()
    duration = float(
        duration_s if duration_s is not None else scenario.duration_s
    )
    if not duration > 0:
        raise ValueError(f"duration must be positive, got {duration}")
    closed_loop = build_closed_loop(
        scenario, params, options, controller, meshcat=meshcat
    )
    simulator = make_simulator(closed_loop, options)
    simulator.set_target_realtime_rate(realtime_rate)
    if meshcat is not None:
        meshcat.StartRecording(
            RECORDING_FRAMES_PER_SECOND, set_visualizations_while_recording=True
        )
    if progress is not None:

        def monitor(context) -> EventStatus:
            progress(context.get_time())
            return EventStatus.Succeeded()

        simulator.set_monitor(monitor)
    start = wall_clock.perf_counter()
    simulator.AdvanceTo(duration)
    wall_time = wall_clock.perf_counter() - start
    context = simulator.get_context()
    logs = collect_logs(closed_loop, context)
    metrics: dict[str, Any] = {
        "controller": controller,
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
    metrics.update(controller_metrics(logs, closed_loop))
    steps = simulator.get_integrator().get_num_steps_taken()
    metrics["integrator_steps"] = int(steps)
    metrics["derivative_evaluations"] = int(
        simulator.get_integrator().get_num_derivative_evaluations()
    )
    metrics["wall_time_s"] = wall_time
    metrics["realtime_factor"] = duration / wall_time
    return SimulationResult(
        logs=logs,
        metrics=metrics,
        closed_loop=closed_loop,
        integrator_steps=int(steps),
    )
