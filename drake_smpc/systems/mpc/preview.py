"""The reference preview the MPC reads: q_d and its derivatives over the
horizon, tabulated once per run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from pydrake.trajectories import Trajectory

from drake_smpc.systems.reference import sample_reference_derivatives


@dataclass(frozen=True)
class ReferencePreview:
    """x_d(t_k + jΔt), j = 1..N (2n × N) and τ_r(t_k + jΔt), j = 0..N−1;
    ``stacked`` is [x_d,1; …; x_d,N; τ_r,0; …; τ_r,N−1] (3nN), the layout
    the QP's linear term reads (computed from the others if not given)."""

    states: np.ndarray
    feedforward: np.ndarray
    current_state: np.ndarray
    stacked: np.ndarray | None = None

    def stacked_data(self) -> np.ndarray:
        if self.stacked is not None:
            return self.stacked
        return np.concatenate(
            [self.states.T.reshape(-1), self.feedforward.T.reshape(-1)]
        )


def reference_samples(
    trajectory: Trajectory, times: np.ndarray, a0: np.ndarray, a1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """x_d = [q_d; q̇_d] (2n × len) and τ_r = q̈_d + A1 q̇_d + A0 q_d
    (n × len), the reference feed-forward of eq (8), at ``times``."""
    q, qd, qdd = sample_reference_derivatives(trajectory, times, (0, 1, 2))
    feedforward = qdd + a1[:, None] * qd + a0[:, None] * q
    return np.vstack([q, qd]), feedforward


def preview_reference(
    trajectory: Trajectory,
    time: float,
    period_s: float,
    num_steps: int,
    a0: np.ndarray,
    a1: np.ndarray,
) -> ReferencePreview:
    """Samples q_d and its derivatives over the horizon (docs/method.md §3.4)
    starting at ``time``."""
    times = time + period_s * np.arange(num_steps + 1)
    states, feedforward = reference_samples(trajectory, times, a0, a1)
    return ReferencePreview(
        states=states[:, 1:],
        feedforward=feedforward[:, :-1],
        current_state=states[:, 0],
    )


class PreviewTable:
    """The reference previews on the MPC's grid t_k = kΔt, sampled
    ``CHUNK_STEPS`` updates at a time (one vectorised call per chunk
    instead of one per update, which inside the running loop costs ~100 µs
    of cold numpy calls). A memo of a pure function of (trajectory, k): it
    holds no run state, so a fresh Context still means a fresh run; times
    off the grid are sampled directly (``preview_reference``)."""

    CHUNK_STEPS = 100

    def __init__(
        self,
        period_s: float,
        num_steps: int,
        a0: np.ndarray,
        a1: np.ndarray,
    ) -> None:
        self._period = period_s
        self._steps = num_steps
        self._a0, self._a1 = a0, a1
        self._trajectory: Trajectory | None = None
        self._first = 0
        self._count = 0

    def preview(self, trajectory: Trajectory, time: float) -> ReferencePreview:
        index = round(time / self._period)
        if index < 0 or time != index * self._period:
            return preview_reference(
                trajectory, time, self._period, self._steps, self._a0,
                self._a1,
            )  # fmt: skip
        if trajectory is not self._trajectory or not (
            self._first <= index < self._first + self._count
        ):
            self._fill(trajectory, index)
        row = index - self._first
        steps = self._steps
        return ReferencePreview(
            states=self._states[:, row + 1 : row + steps + 1],
            feedforward=self._feedforward[:, row : row + steps],
            current_state=self._states[:, row],
            stacked=self._stacked[row],
        )

    def _fill(self, trajectory: Trajectory, first: int) -> None:
        """Samples t_k, k = first … first + CHUNK_STEPS + N."""
        count, steps = self.CHUNK_STEPS, self._steps
        times = self._period * np.arange(first, first + count + steps + 1)
        states, feedforward = reference_samples(
            trajectory, times, self._a0, self._a1
        )
        # Row r: x_d at k+1 … k+N, then τ_r at k … k+N−1 (k = first + r).
        future = sliding_window_view(states[:, 1:], steps, axis=1)[:, :count]
        inputs = sliding_window_view(feedforward, steps, axis=1)[:, :count]
        self._stacked = np.hstack(
            [
                future.transpose(1, 2, 0).reshape(count, -1),
                inputs.transpose(1, 2, 0).reshape(count, -1),
            ]
        )
        self._states, self._feedforward = states, feedforward
        self._trajectory, self._first, self._count = trajectory, first, count
