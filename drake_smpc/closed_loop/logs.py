"""The logged signals of a closed loop: one ``VectorLogSink`` per logged
port, named as the port; the log keys of ``log.npz`` are the ports'
names, except where ``LOG_COLUMNS`` splits a port's rows into named
columns (docs/guide/cli.md, "Metrics").

A diagram built by hand gets the same logs and metrics as ``simulate``
from ``add_loggers`` and ``metrics_from_loggers``::

    loggers = add_loggers(builder, {"state": plant.get_state_output_port(),
                                    "desired_state": ..., "actuation": ...,
                                    "deviation": ..., "tube_radius": ...},
                          scenario.log_period_s)
    ...
    metrics = metrics_from_loggers(loggers, simulator.get_context(),
                                   constraints, duration_s)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_smpc.closed_loop.metrics import compute_metrics, controller_metrics
from drake_smpc.config.scenario import JointConstraints
from drake_smpc.errors import ConfigError
from drake_smpc.systems.mpc.system import STATISTICS_FIELDS

JOINTS = 0  # a column of n rows (one per actuated joint)
# How a logged port's rows split into log keys: (key, rows) in order, a
# column of 1 row kept as a 1-D array of its samples; a port not listed
# is one key, its own name, (rows, samples). Columns past the port's size
# are absent (``node_counts`` has no ``nodes_b`` without a B̂ network).
LOG_COLUMNS: dict[str, tuple[tuple[str, int], ...]] = {
    "state": (("q", JOINTS), ("v", JOINTS)),
    "desired_state": (("q_d", JOINTS), ("v_d", JOINTS)),
    "nominal_state": (("q_nominal", JOINTS), ("v_nominal", JOINTS)),
    "tube_radius": (("tube_radius", 1),),
    "tube_clipped": (("tube_clipped", 1),),
    "node_counts": (("nodes_f", 1), ("nodes_b", 1)),
    "solver_statistics": tuple(
        (f"mpc_{name}", 1) for name in STATISTICS_FIELDS
    ),
}
# The logger whose sample times are the logs' ``time``.
TIME_SOURCE = "state"

# Wall-clock measurements: they differ from run to run, so they are kept
# out of log.npz (which is bit-identical for the same config and seed).
# They come from the MPC's side channel (``NominalMpc.solve_times``), one
# sample per solve at the times ``mpc_solve_at_s``.
TIMING_LOGS = ("mpc_solve_at_s", "mpc_solve_time_s", "mpc_osqp_solve_time_s")


def add_loggers(
    builder: DiagramBuilder, ports: dict[str, OutputPort], period_s: float
) -> dict[str, VectorLogSink]:
    """One ``VectorLogSink`` per port, every ``period_s``, named
    ``<name>_logger``; returned by the ports' names (the log keys)."""
    sinks = {}
    for name, port in ports.items():
        sink = LogVectorOutput(port, builder, period_s)
        sink.set_name(f"{name}_logger")
        sinks[name] = sink
    return sinks


def _columns(
    name: str, data: np.ndarray, num_joints: int
) -> dict[str, np.ndarray]:
    if name not in LOG_COLUMNS:
        return {name: data}
    columns, start = {}, 0
    for key, rows in LOG_COLUMNS[name]:
        size = num_joints if rows == JOINTS else rows
        if start + size > data.shape[0]:
            break
        part = data[start : start + size]
        columns[key] = part[0] if rows == 1 else part
        start += size
    return columns


def logs_from_loggers(
    loggers: dict[str, VectorLogSink], context: Context, num_joints: int
) -> dict[str, np.ndarray]:
    """Named arrays from every logger (``LOG_COLUMNS``): ``time`` (the
    ``state`` logger's sample times), then each port's signal. Ports a
    controller does not have (nominal state, tube, MPC statistics) are
    absent."""
    logs = {"time": loggers[TIME_SOURCE].FindLog(context).sample_times()}
    for name, sink in loggers.items():
        data = sink.FindLog(context).data()
        logs |= _columns(name, data, num_joints)
    return logs


def metrics_from_loggers(
    loggers: dict[str, VectorLogSink],
    context: Context,
    constraints: JointConstraints,
    duration_s: float,
) -> dict[str, Any]:
    """The signal and controller fields of ``metrics.json`` from a
    diagram's loggers (``add_loggers``: ``state``, ``desired_state`` and
    ``actuation`` at least; the tube's, ``deviation``, ``tube_radius`` and
    ``tube_clipped`` together), as ``simulate`` computes them from its logs
    (its limit violations come from every integrator step instead)."""
    needed = {"state", "desired_state", "actuation"}
    if "deviation" in loggers:
        needed |= {"tube_radius", "tube_clipped"}
    missing = sorted(needed - set(loggers))
    if missing:
        raise ConfigError(
            f"metrics_from_loggers needs loggers named {', '.join(missing)}"
        )
    num_joints = loggers["actuation"].get_input_port().size()
    logs = logs_from_loggers(loggers, context, num_joints)
    metrics = compute_metrics(
        logs,
        constraints.position_ranges(),
        constraints.velocity_limits(),
        duration_s,
    )
    return metrics | controller_metrics(logs)


def split_timing(
    logs: dict[str, np.ndarray],
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(deterministic signals, wall-clock timings)."""
    timing = {name: logs[name] for name in TIMING_LOGS if name in logs}
    signals = {k: v for k, v in logs.items() if k not in TIMING_LOGS}
    return signals, timing
