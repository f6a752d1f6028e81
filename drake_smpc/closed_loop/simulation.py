"""Run a scenario: build the diagram, simulate with Drake, collect results."""

from __future__ import annotations

import math
import time as wall_clock
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import (
    ApplySimulatorConfig,
    ExtractSimulatorConfig,
    Simulator,
    SimulatorConfig,
)
from pydrake.systems.framework import EventStatus

from drake_smpc.closed_loop.diagram import (
    ClosedLoop,
    build_closed_loop,
)
from drake_smpc.closed_loop.divergence import (
    DIVERGENCE_CHECK_PERIOD_S,
    DivergenceGuard,
    finite_prefix,
    is_integrator_failure,
    non_finite_signal,
)
from drake_smpc.closed_loop.logs import logs_from_loggers
from drake_smpc.closed_loop.meshcat import RECORDING_FRAMES_PER_SECOND
from drake_smpc.closed_loop.metrics import compute_metrics, controller_metrics
from drake_smpc.config.loading import controller_params_for
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import Scenario
from drake_smpc.config.simulator import simulator_config_choice
from drake_smpc.errors import ConfigError, DivergenceError


@dataclass
class SimulationResult:
    """Logged signals (``logs``, each (size, samples)), ``metrics``, and
    the closed loop and scenario they came from (``run_files.write_run``
    writes them to disk)."""

    logs: dict[str, np.ndarray]
    metrics: dict[str, Any]
    closed_loop: ClosedLoop
    scenario: Scenario

    @property
    def integrator_steps(self) -> int:
        return self.metrics["integrator_steps"]


def make_simulator(
    closed_loop: ClosedLoop, config: SimulatorConfig
) -> Simulator:
    """A Simulator on a fresh context, configured by Drake's
    ``SimulatorConfig`` (the scenario's ``simulator_config``)."""
    simulator = Simulator(closed_loop.diagram, closed_loop.create_context())
    ApplySimulatorConfig(config, simulator)
    return simulator


def effective_simulator_config(simulator: Simulator) -> dict[str, Any]:
    """The SimulatorConfig the run used, as Drake reports it
    (``ExtractSimulatorConfig``), for metrics.json."""
    config = ExtractSimulatorConfig(simulator)
    fields = config.__fields__
    return {field.name: getattr(config, field.name) for field in fields}


def timing_logs(
    closed_loop: ClosedLoop, until_s: float = np.inf
) -> dict[str, np.ndarray]:
    """The MPC's solve times of the last run up to ``until_s`` (the logs'
    end: a diverged run's logs stop at its last finite sample)
    (``logs.TIMING_LOGS``; none for a controller without an MPC)."""
    if closed_loop.mpc is None:
        return {}
    times = closed_loop.mpc.solve_times.arrays()
    kept = times["time"] <= until_s
    return {
        "mpc_solve_at_s": times["time"][kept],
        "mpc_solve_time_s": times["solve_time_s"][kept],
        "mpc_osqp_solve_time_s": times["osqp_solve_time_s"][kept],
    }


def simulate(
    scenario: Scenario,
    params: ControllerParams | None = None,
    duration_s: float | None = None,
    controller: str | None = None,
    progress: Callable[[float], None] | None = None,
    meshcat: Meshcat | None = None,
    realtime_rate: float = 0.0,
) -> SimulationResult:
    """Builds the closed loop of ``controller`` on ``scenario`` and
    simulates it (``simulate_closed_loop``); returns logs and metrics.
    ``params`` / ``controller`` default to the scenario's (its table and
    ``controller:`` choice; SM-ATMPC if it has none).

    ``progress(t)``, if given, is called with the simulated time after every
    integrator step (a Simulator monitor: it does not change the steps).
    With ``meshcat`` the run is drawn and recorded there (the visualizers'
    publish events add step boundaries, so the numbers can differ in the
    last digits from a run without); ``realtime_rate`` > 0 paces it.
    """
    params = params or controller_params_for(scenario)
    duration = _duration(scenario, duration_s)  # fails before building
    closed_loop = build_closed_loop(
        scenario, params, controller, meshcat=meshcat, duration_s=duration
    )
    return _run(
        closed_loop, scenario, duration, progress, meshcat, realtime_rate
    )


def _duration(scenario: Scenario, duration_s: float | None) -> float:
    duration = float(
        duration_s if duration_s is not None else scenario.duration_s
    )
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(
            f"duration_s must be positive and finite, got {duration:g}"
        )
    return duration


def simulate_closed_loop(
    closed_loop: ClosedLoop,
    scenario: Scenario,
    duration_s: float | None = None,
    progress: Callable[[float], None] | None = None,
    meshcat: Meshcat | None = None,
    realtime_rate: float = 0.0,
) -> SimulationResult:
    """Simulates an already built ``closed_loop`` from a fresh Context
    (``closed_loop.create_context``), so one diagram serves many runs: a
    sweep changes only the ClosedLoop's ``conditions``. ``scenario`` gives
    the name, the constraints the metrics check, the default duration and
    the ``simulator_config``."""
    duration = _duration(scenario, duration_s)
    return _run(
        closed_loop, scenario, duration, progress, meshcat, realtime_rate
    )


def _run(
    closed_loop: ClosedLoop,
    scenario: Scenario,
    duration: float,
    progress: Callable[[float], None] | None,
    meshcat: Meshcat | None,
    realtime_rate: float,
) -> SimulationResult:
    """``simulate_closed_loop`` for a checked ``duration``."""
    simulator = make_simulator(
        closed_loop,
        scenario.chosen_simulator_config(closed_loop.fastest_rate_per_s),
    )
    simulator.set_target_realtime_rate(realtime_rate)
    if meshcat is not None:
        meshcat.StartRecording(
            RECORDING_FRAMES_PER_SECOND, set_visualizations_while_recording=True
        )
    monitor, last_report, guard = _monitor(closed_loop, scenario, progress)
    if closed_loop.mpc is not None:
        closed_loop.mpc.solve_times.clear()
    simulator.set_monitor(monitor)
    start = wall_clock.perf_counter()
    divergence = _advance(simulator, duration)
    wall_time = wall_clock.perf_counter() - start
    context = simulator.get_context()
    if progress is not None and context.get_time() > last_report[0]:
        progress(context.get_time())  # the report ends where the run did
    logs = logs_from_loggers(
        closed_loop.loggers, context, closed_loop.plant.num_actuators()
    )
    divergence = divergence or non_finite_signal(logs)
    stopped_at = float(context.get_time())
    if divergence is not None:
        logs = finite_prefix(logs)
        divergence += fixed_step_hint(simulator)
    end = float(logs["time"][-1]) if len(logs["time"]) else -np.inf
    logs |= timing_logs(closed_loop, until_s=end)
    metrics = _run_metrics(
        closed_loop, scenario, logs, duration, divergence, stopped_at
    )
    # Limit violations at every integrator step, not only at the samples.
    (
        metrics["max_position_violation_rad"],
        metrics["max_velocity_violation_rad_s"],
    ) = guard.worst_violations()
    metrics["simulator_config"] = effective_simulator_config(simulator)
    metrics["simulator_config_choice"] = simulator_config_choice(
        scenario, closed_loop.fastest_rate_per_s
    )
    integrator = simulator.get_integrator()
    metrics["integrator_steps"] = int(integrator.get_num_steps_taken())
    metrics["derivative_evaluations"] = int(
        integrator.get_num_derivative_evaluations()
    )
    metrics["wall_time_s"] = wall_time
    metrics["realtime_factor"] = stopped_at / wall_time
    return SimulationResult(
        logs=logs,
        metrics=metrics,
        closed_loop=closed_loop,
        scenario=scenario,
    )


def fixed_step_hint(simulator: Simulator) -> str:
    """For a run that diverged at a fixed step: which integrator it was
    and the setting that changes it ('' with error control)."""
    config = ExtractSimulatorConfig(simulator)
    if config.use_error_control:
        return ""
    return (
        f" (integrated by fixed-step {config.integration_scheme} at "
        f"{config.max_step_size * 1e3:.3g} ms; a simulator_config with "
        "use_error_control: true, or a smaller max_step_size, tells "
        "whether the integrator decided it)"
    )


def _monitor(
    closed_loop: ClosedLoop,
    scenario: Scenario,
    progress: Callable[[float], None] | None,
):
    """The Simulator monitor (the divergence guard, its full-rate limit
    check and the progress report), the list holding the last reported
    time, and the guard."""
    guard = DivergenceGuard.of(closed_loop, scenario)
    next_check = [0.0]
    last_report = [-np.inf]

    def monitor(context) -> EventStatus:
        # Called after every step (10 000 per run at 1 ms): the guard and
        # the progress report run once per DIVERGENCE_CHECK_PERIOD_S.
        guard.record(context)
        time = context.get_time()
        if time < next_check[0]:
            return EventStatus.Succeeded()
        next_check[0] = time + DIVERGENCE_CHECK_PERIOD_S
        if progress is not None:
            progress(time)
            last_report[0] = time
        reason = guard.check(context)
        if reason is not None:
            return EventStatus.ReachedTermination(closed_loop.diagram, reason)
        return EventStatus.Succeeded()

    return monitor, last_report, guard


def _advance(simulator: Simulator, duration: float) -> str | None:
    """Advances to ``duration``; why the run diverged, or None."""
    try:
        status = simulator.AdvanceTo(duration)
        if status.reason() == status.ReturnReason.kReachedTerminationCondition:
            return status.message()
    except DivergenceError as error:  # e.g. a system saw a non-finite input
        return str(error).strip().splitlines()[0]
    except RuntimeError as error:
        if not is_integrator_failure(error):
            raise  # a bug, not a result
        return str(error).strip().splitlines()[0]
    return None


def _run_metrics(
    closed_loop: ClosedLoop,
    scenario: Scenario,
    logs: dict[str, np.ndarray],
    duration: float,
    divergence: str | None,
    stopped_at: float,
) -> dict[str, Any]:
    """metrics.json's fields but the integrator's and the wall time."""
    metrics: dict[str, Any] = {
        "controller": closed_loop.controller,
        "scenario": scenario.name,
        "status": "ok" if divergence is None else "diverged",
        "duration_s": duration,
        "seed": scenario.seed,
        "joints": closed_loop.joint_labels,
    }
    if divergence is not None:
        metrics["diverged_at_s"] = stopped_at
        metrics["divergence_reason"] = divergence
    metrics.update(
        compute_metrics(
            logs,
            closed_loop.constraints.position_ranges(),
            closed_loop.constraints.velocity_limits(),
            duration,
        )
    )
    if divergence is not None:
        metrics["settling_time_s"] = None  # it stopped; nothing settled
    metrics.update(controller_metrics(logs))
    return metrics
