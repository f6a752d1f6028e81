"""Desired joint trajectories q_d(t) as Drake ``Trajectory`` objects.

The MPC previews the reference over its horizon, so it holds the trajectory
itself; the rest of the diagram reads it through Drake's
``TrajectorySource`` (output_derivative_order=2 gives [q_d; q̇_d; q̈_d]).
"""

from __future__ import annotations

import numpy as np
from pydrake.trajectories import Trajectory

from drake_smpc.config.scenario import (
    QuinticWaypoints,
    ReferenceConfig,
    Sinusoid,
)
from drake_smpc.errors import ConfigError


class _AnalyticTrajectory(Trajectory):
    """A Drake ``Trajectory`` defined by a Python ``_evaluate(t, order)``.

    Subclasses give ``_evaluate`` (the order-th derivative at t, as a column),
    ``_derivative(order)`` (a copy differentiated ``order`` more times) and
    ``_rows``; the Drake overrides below (named after the C++ virtuals)
    follow from them. Defined for all t ≥ 0; every derivative exists.
    """

    _derivative_order: int = 0
    _rows: int = 0

    def _evaluate(self, time: float, order: int) -> np.ndarray:
        raise NotImplementedError

    def _derivative(self, order: int) -> _AnalyticTrajectory:
        raise NotImplementedError

    def do_value(self, time: float) -> np.ndarray:
        return self._evaluate(time, self._derivative_order)

    def do_has_derivative(self) -> bool:
        return True

    def DoEvalDerivative(self, time: float, order: int) -> np.ndarray:
        return self._evaluate(time, self._derivative_order + order)

    def DoMakeDerivative(self, order: int) -> _AnalyticTrajectory:
        return self._derivative(order)

    def do_rows(self) -> int:
        return self._rows

    def do_cols(self) -> int:
        return 1

    def do_start_time(self) -> float:
        return 0.0

    def do_end_time(self) -> float:
        return np.inf

    def DoClone(self) -> _AnalyticTrajectory:
        return self._derivative(0)

    def __copy__(self) -> _AnalyticTrajectory:
        return self._derivative(0)

    def __deepcopy__(self, memo: dict) -> _AnalyticTrajectory:
        return self._derivative(0)


class SinusoidTrajectory(_AnalyticTrajectory):
    """q_d,i(t) = offset_i + amplitude_i sin(ω t + phase_i), ω = 2π f.

    ``derivative_order`` k > 0 gives the exact k-th time derivative (the
    offset drops out). Defined for all t ≥ 0.
    """

    def __init__(
        self,
        offset: np.ndarray,
        amplitude: np.ndarray,
        frequency_hz: float,
        phase: np.ndarray,
        derivative_order: int = 0,
    ) -> None:
        super().__init__()
        self._offset = np.asarray(offset, dtype=float)
        self._amplitude = np.asarray(amplitude, dtype=float)
        self._frequency_hz = float(frequency_hz)
        self._phase = np.asarray(phase, dtype=float)
        self._derivative_order = int(derivative_order)
        self._rows = len(self._offset)
        self._sampling_cache: dict[tuple[int, ...], tuple] = {}

    @classmethod
    def from_config(cls, config: Sinusoid) -> SinusoidTrajectory:
        return cls(
            config.offset, config.amplitude, config.frequency_hz, config.phase
        )

    def _evaluate(self, time: float, order: int) -> np.ndarray:
        omega = 2.0 * np.pi * self._frequency_hz
        value = (
            self._amplitude
            * omega**order
            * np.sin(omega * time + self._phase + order * np.pi / 2.0)
        )
        if order == 0:
            value = value + self._offset
        return value.reshape(-1, 1)

    def sample(self, times: np.ndarray, order: int) -> np.ndarray:
        """The ``order``-th derivative at ``times``, shape (rows, len)."""
        return self.sample_derivatives(times, (order,))[0]

    def sample_derivatives(
        self, times: np.ndarray, orders: tuple[int, ...]
    ) -> np.ndarray:
        """The derivatives ``orders`` at ``times``, shape (len(orders),
        rows, len(times)), in one vectorised evaluation."""
        scale, phase, offset = self._sampling_constants(tuple(orders))
        omega = 2.0 * np.pi * self._frequency_hz
        return scale * np.sin(omega * np.asarray(times) + phase) + offset

    def _sampling_constants(
        self, orders: tuple[int, ...]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A_i ω^k, φ_i + kπ/2 and the offset (k = 0 only) for each order k,
        shaped (len(orders), rows, 1); computed once per ``orders``."""
        cache = self._sampling_cache
        if orders not in cache:
            total = np.asarray(orders) + self._derivative_order
            omega = 2.0 * np.pi * self._frequency_hz
            scale = self._amplitude[None, :] * omega ** total[:, None]
            phase = self._phase[None, :] + total[:, None] * np.pi / 2.0
            offset = np.where(
                (total == 0)[:, None], self._offset[None, :], 0.0
            )
            cache[orders] = (
                scale[:, :, None],
                phase[:, :, None],
                offset[:, :, None],
            )
        return cache[orders]

    def _derivative(self, order: int) -> SinusoidTrajectory:
        return SinusoidTrajectory(
            self._offset,
            self._amplitude,
            self._frequency_hz,
            self._phase,
            self._derivative_order + order,
        )


class QuinticWaypointTrajectory(_AnalyticTrajectory):
    """Rest-to-rest quintic segments through ``waypoints`` (rows, rad).

    Segment k moves from waypoint k to k+1 during [k T, (k+1) T] along
    p(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t − kT)/T, so velocity and acceleration
    are zero at every waypoint (the reference is C²); after the last
    waypoint it holds still. ``derivative_order`` k gives d^k q_d/dt^k.
    """

    def __init__(
        self,
        waypoints: np.ndarray,
        segment_duration_s: float,
        derivative_order: int = 0,
    ) -> None:
        super().__init__()
        self._waypoints = np.atleast_2d(np.asarray(waypoints, dtype=float))
        if len(self._waypoints) < 1:
            raise ConfigError("a waypoint reference needs a waypoint")
        self._segment = float(segment_duration_s)
        self._derivative_order = int(derivative_order)
        self._rows = self._waypoints.shape[1]

    def _evaluate(self, time: float, order: int) -> np.ndarray:
        segments = len(self._waypoints) - 1
        index = int(np.clip(np.floor(time / self._segment), 0, segments))
        if index >= segments:
            value = (
                self._waypoints[-1]
                if order == 0
                else np.zeros(self._waypoints.shape[1])
            )
            return value.reshape(-1, 1)
        tau = np.clip(time / self._segment - index, 0.0, 1.0)
        start, end = self._waypoints[index], self._waypoints[index + 1]
        profile = _quintic_profile(tau, order) / self._segment**order
        value = (start if order == 0 else 0.0) + (end - start) * profile
        return np.asarray(value, dtype=float).reshape(-1, 1)

    def sample(self, times: np.ndarray, order: int) -> np.ndarray:
        """The ``order``-th derivative at ``times``, shape (rows, len)."""
        return self.sample_derivatives(times, (order,))[0]

    def sample_derivatives(
        self, times: np.ndarray, orders: tuple[int, ...]
    ) -> np.ndarray:
        """The derivatives ``orders`` at ``times``, shape (len(orders),
        rows, len(times)), vectorised over the times."""
        times = np.asarray(times, dtype=float)
        segments = len(self._waypoints) - 1
        index = np.clip(np.floor(times / self._segment), 0, segments)
        index = index.astype(int)
        moving = index < segments
        segment = np.minimum(index, max(segments - 1, 0))
        tau = np.clip(times / self._segment - segment, 0.0, 1.0)
        start = self._waypoints[segment].T  # rows × len(times)
        step = self._waypoints[np.minimum(segment + 1, segments)].T - start
        values = np.empty((len(orders), self._rows, len(times)))
        for slot, order in enumerate(orders):
            order += self._derivative_order
            profile = _QUINTIC.deriv(order)(tau) if order else _QUINTIC(tau)
            profile = profile / self._segment**order
            held = self._waypoints[-1][:, None] if order == 0 else 0.0
            value = (start if order == 0 else 0.0) + step * profile
            values[slot] = np.where(moving[None, :], value, held)
        return values

    def _derivative(self, order: int) -> QuinticWaypointTrajectory:
        return QuinticWaypointTrajectory(
            self._waypoints, self._segment, self._derivative_order + order
        )


# Coefficients of p(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (index = power of τ).
_QUINTIC = np.polynomial.Polynomial([0.0, 0.0, 0.0, 10.0, -15.0, 6.0])


def _quintic_profile(tau: float, order: int) -> float:
    return float(_QUINTIC.deriv(order)(tau)) if order else float(_QUINTIC(tau))


def make_reference(config: ReferenceConfig) -> Trajectory:
    """The reference trajectory a scenario asks for (``!Sinusoid`` or
    ``!QuinticWaypoints``)."""
    if isinstance(config, QuinticWaypoints):
        return QuinticWaypointTrajectory(
            np.asarray(config.waypoints), config.segment_duration_s
        )
    return SinusoidTrajectory.from_config(config)


def sample_reference_derivatives(
    trajectory: Trajectory, times: np.ndarray, orders: tuple[int, ...]
) -> np.ndarray:
    """The derivatives ``orders`` at ``times``: shape (len(orders), rows,
    len(times)), by the trajectory's vectorised ``sample_derivatives``
    where it has one (ours do), else Drake's ``EvalDerivative``."""
    sample = getattr(trajectory, "sample_derivatives", None)
    if sample is not None:
        return sample(times, orders)
    return np.stack(
        [sample_reference(trajectory, times, order) for order in orders]
    )


def sample_reference(
    trajectory: Trajectory, times: np.ndarray, derivative_order: int = 0
) -> np.ndarray:
    """Samples the k-th derivative at ``times``: shape (rows, len(times)).

    Uses the trajectory's vectorised ``sample`` where it has one (ours do),
    else Drake's ``EvalDerivative`` time by time.
    """
    sample = getattr(trajectory, "sample", None)
    if sample is not None:
        return sample(times, derivative_order)
    return np.column_stack(
        [trajectory.EvalDerivative(t, derivative_order)[:, 0] for t in times]
    )
