"""Closed-loop performance metrics, computed from the logged signals.

Definitions (all from the samples every ``log_period_s``; e = q − q_d with
the true joint positions, not the measured ones):

* ``settling_time_s``: per joint, the last time |e_i| > 0.01 rad (0 if it
  never exceeds it, the duration if it still does at the end).
* ``rmse_rad``: root mean square of e_i over the whole run;
  ``rmse_steady_rad`` and ``max_abs_error_steady_rad`` over t ≥ 2 s
  (``null`` when the run has no sample there: shorter or diverged runs).
  A run with no sample at all (diverged at t = 0) has ``null`` for every
  signal metric.
* ``iae_rad_s``: ∫|e_i| dt (trapezoid).
* ``max_abs_torque_nm``, ``torque_total_variation_nm``: max |τ_i| and
  Σ_k |τ_i(t_{k+1}) − τ_i(t_k)| of the controller's torque (without the
  firmware's gravity feed-forward).
* ``max_position_violation_rad`` / ``max_velocity_violation_rad_s``: the
  largest amount by which any |q_i| / |q̇_i| exceeded its constraint (0
  when the limits hold); ``simulate`` reports them from every integrator
  step (the divergence guard's full-rate check), not from the samples.
* a diverged run (``status: diverged``, ``diverged_at_s``) has no
  settling time (``null``); its signal figures cover the samples before
  it, its limit violations every step up to where the guard stopped it.
* ``reference_outside_limits_s``: how long (samples × log period) the
  reference itself was outside the position or velocity constraints (0 for
  a feasible reference; docs/method.md §14.5).
* ``tube_violation_fraction``: share of samples with some |x_e| ≥ γ (or
  with the artanh ratio clipped); None for controllers without a tube.
* ``mpc_failures``: solves that fell back to the terminal controller.
* ``mpc_backup_solves``: programs OSQP did not solve that the backup
  solver (Clarabel, ``mpc.backup_solver``) did.
* ``mpc_solve_time_s``: median / p99 / max wall time of one OSQP solve.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from drake_smpc.config.joint_ranges import PositionRanges

if TYPE_CHECKING:  # the figure worker imports this module without Drake
    from pydrake.trajectories import Trajectory

SETTLING_TOLERANCE_RAD = 0.01
STEADY_STATE_START_S = 2.0


def settling_times(
    time: np.ndarray,
    error: np.ndarray,
    duration: float,
    tolerance: float = SETTLING_TOLERANCE_RAD,
) -> list[float]:
    """Last time each |error_i| > tolerance (rows are joints)."""
    result = []
    for joint_error in np.abs(error):
        outside = np.flatnonzero(joint_error > tolerance)
        if outside.size == 0:
            result.append(0.0)
        elif outside[-1] == len(time) - 1:
            result.append(float(duration))
        else:
            result.append(float(time[outside[-1]]))
    return result


def _violation(values: np.ndarray, limits: np.ndarray) -> float:
    excess = np.abs(values) - np.asarray(limits)[:, None]
    return float(max(0.0, excess.max()))


def _range_violation(positions: np.ndarray, ranges: PositionRanges) -> float:
    return float(max(0.0, ranges.excess(positions).max()))


def outside_limits(
    positions: np.ndarray,
    velocities: np.ndarray,
    position_ranges: PositionRanges,
    velocity_limit: np.ndarray,
) -> np.ndarray:
    """Per sample (columns), whether some q_i leaves its range or some
    |q̇_i| exceeds its limit."""
    velocity_limit = np.asarray(velocity_limit)[:, None]
    ranges = PositionRanges.of(position_ranges)
    return np.any(ranges.excess(positions) > 0.0, axis=0) | np.any(
        np.abs(velocities) > velocity_limit, axis=0
    )


def _outside_time(
    time: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    position_ranges: PositionRanges,
    velocity_limit: np.ndarray,
) -> float:
    """Samples where q_d leaves its range or |q̇_d| exceeds its limit ×
    the sample period."""
    if time.size < 2:
        return 0.0
    outside = outside_limits(
        positions, velocities, position_ranges, velocity_limit
    )
    return float(
        np.count_nonzero(outside) * (time[-1] - time[0]) / (time.size - 1)
    )


def _rounded(values: np.ndarray) -> list[float]:
    return [float(v) for v in values]


def compute_metrics(
    logs: dict[str, np.ndarray],
    position_ranges: PositionRanges | np.ndarray,
    velocity_limit: np.ndarray,
    duration: float,
) -> dict[str, Any]:
    """The metrics.json fields that depend on the signals
    (``position_ranges``: ranges, or a symmetric limit per joint)."""
    ranges = PositionRanges.of(position_ranges)
    time = logs["time"]
    if time.size == 0:
        return dict.fromkeys(SIGNAL_METRICS)
    error = logs["q"] - logs["q_d"]
    steady = time >= STEADY_STATE_START_S
    torque = logs["actuation"]
    tube_violation = None
    if "deviation" in logs:
        outside_tube = np.any(
            np.abs(logs["deviation"]) >= logs["tube_radius"][None, :], axis=0
        )
        outside_tube |= logs["tube_clipped"] > 0.5
        tube_violation = float(np.mean(outside_tube))
    has_steady = bool(np.any(steady))
    return {
        "settling_time_s": settling_times(time, error, duration),
        "rmse_rad": _rounded(np.sqrt(np.mean(error**2, axis=1))),
        "rmse_steady_rad": _rounded(
            np.sqrt(np.mean(error[:, steady] ** 2, axis=1))
        )
        if has_steady
        else None,
        "max_abs_error_steady_rad": _rounded(
            np.max(np.abs(error[:, steady]), axis=1)
        )
        if has_steady
        else None,
        "iae_rad_s": _rounded(np.trapezoid(np.abs(error), time, axis=1)),
        "max_abs_torque_nm": _rounded(np.max(np.abs(torque), axis=1)),
        "torque_total_variation_nm": _rounded(
            np.sum(np.abs(np.diff(torque, axis=1)), axis=1)
        ),
        "max_position_violation_rad": _range_violation(logs["q"], ranges),
        "max_velocity_violation_rad_s": _violation(logs["v"], velocity_limit),
        "reference_outside_limits_s": _outside_time(
            time, logs["q_d"], logs["v_d"], ranges, velocity_limit
        ),
        "tube_violation_fraction": tube_violation,
    }


SIGNAL_METRICS = (
    "settling_time_s",
    "rmse_rad",
    "rmse_steady_rad",
    "max_abs_error_steady_rad",
    "iae_rad_s",
    "max_abs_torque_nm",
    "torque_total_variation_nm",
    "max_position_violation_rad",
    "max_velocity_violation_rad_s",
    "reference_outside_limits_s",
    "tube_violation_fraction",
)


def quantiles(values, points: dict[str, float]) -> dict[str, float] | None:
    """{name: the values' percentile q} for every ``name: q`` of
    ``points`` (q = 50 is the median, 100 the maximum); None for no
    values. The one quantile helper of the package (metrics, sweep
    summaries, the bench)."""
    array = np.asarray(values, dtype=float)
    if array.size == 0:
        return None
    return {
        name: float(np.percentile(array, point))
        for name, point in points.items()
    }


def solve_time_summary(solve_times: np.ndarray) -> dict[str, float] | None:
    """median / p99 / max of the MPC solve wall times (None if no MPC)."""
    return quantiles(solve_times, {"median": 50, "p99": 99, "max": 100})


def controller_metrics(logs: dict[str, np.ndarray]) -> dict[str, Any]:
    """MPC and network fields of metrics.json (None where they do not
    apply to the controller)."""
    metrics: dict[str, Any] = {
        "mpc_failures": None,
        "mpc_backup_solves": None,
        "mpc_solve_time_s": None,
        "nn_nodes": None,
    }
    if "mpc_failures_total" in logs and len(logs["mpc_failures_total"]):
        # The statistics last logged.
        metrics["mpc_failures"] = int(logs["mpc_failures_total"][-1])
        metrics["mpc_backup_solves"] = int(logs["mpc_backup_solves_total"][-1])
    if "mpc_solve_time_s" in logs:  # every solve's wall time
        metrics["mpc_solve_time_s"] = solve_time_summary(
            logs["mpc_solve_time_s"]
        )
    if "nodes_f" in logs and len(logs["nodes_f"]):
        metrics["nn_nodes"] = {
            "f": int(logs["nodes_f"][-1]),
            "b": int(logs["nodes_b"][-1]) if "nodes_b" in logs else None,
        }
    return metrics


def reference_outside_limits_s(
    reference: Trajectory,
    position_ranges: PositionRanges,
    velocity_limit: np.ndarray,
    duration_s: float,
) -> tuple[float, np.ndarray, np.ndarray]:
    """(how long, span of q_d (2 × n: min; max), peak |q̇_d|): the time
    within ``duration_s`` during which the reference leaves the position
    ranges or the velocity limits (sampled every 5 ms, at least 2001
    samples), and its extremes."""
    from drake_smpc.systems.reference import sample_reference

    samples = max(2001, int(200 * duration_s))
    times = np.linspace(0.0, duration_s, samples)
    positions = sample_reference(reference, times, 0)
    velocities = sample_reference(reference, times, 1)
    outside = outside_limits(
        positions, velocities, position_ranges, velocity_limit
    )
    return (
        float(np.count_nonzero(outside) * duration_s / (samples - 1)),
        np.vstack([positions.min(axis=1), positions.max(axis=1)]),
        np.abs(velocities).max(axis=1),
    )
