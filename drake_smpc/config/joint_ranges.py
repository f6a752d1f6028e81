"""Joint position ranges [lower, upper]: what every constraint of the
package is written in (docs/method.md §14.8).

A driven joint moves in [lower_i, upper_i] rad. The paper's box |q_i| ≤
q_max,i is the symmetric case [−q_max,i, q_max,i]; a real arm's ranges are
often one-sided (a Panda's elbow moves in [−3.07, −0.07] rad), and a
continuous joint has none: [−inf, inf], no position rows.

In YAML a joint's entry is a symmetric limit (``1.5``) or a pair
(``[-3.07, -0.07]``); ``.inf`` where a side is unbounded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_smpc.errors import ConfigError

# One joint's YAML entry: a pair [lower, upper] or a symmetric limit (an
# int is listed so that "2" loads: Drake's typed loader does not promote an
# int to a float inside a union).
PositionEntry = list[float] | float | int


@dataclass(frozen=True, eq=False)
class PositionRanges:
    """Per-joint position ranges [rad], arrays of size n with lower < upper;
    ±inf where a joint has no bound on that side."""

    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def symmetric(cls, limit) -> PositionRanges:
        """[−limit_i, limit_i] (the paper's box)."""
        limit = np.asarray(limit, dtype=float)
        return cls(lower=-limit, upper=limit.copy())

    @classmethod
    def of(cls, value) -> PositionRanges:
        """``value`` as ranges: PositionRanges itself, a symmetric limit per
        joint (size n), or YAML entries (a limit or a pair per joint)."""
        if isinstance(value, PositionRanges):
            return value
        if isinstance(value, list | tuple) and any(
            isinstance(entry, list | tuple | np.ndarray) for entry in value
        ):
            return cls.from_entries(list(value), "position range")
        return cls.symmetric(value)

    @classmethod
    def from_entries(cls, entries: list, where: str) -> PositionRanges:
        """From YAML entries; ConfigError naming ``where`` and the joint's
        index for a pair that is not [lower, upper] with lower < upper."""
        lower, upper = [], []
        for index, entry in enumerate(entries):
            if isinstance(entry, list | tuple | np.ndarray):
                if len(entry) != 2:
                    raise ConfigError(
                        f"{where}[{index}] must be a limit or a pair "
                        f"[lower, upper], got {list(entry)}"
                    )
                low, high = float(entry[0]), float(entry[1])
            else:
                high = float(entry)
                low = -high
            if math.isnan(low) or math.isnan(high) or not low < high:
                raise ConfigError(
                    f"{where}[{index}] must have lower < upper, got "
                    f"[{low:g}, {high:g}]"
                )
            lower.append(low)
            upper.append(high)
        return cls(lower=np.array(lower), upper=np.array(upper))

    def __len__(self) -> int:
        return len(self.lower)

    @property
    def bounded(self) -> np.ndarray:
        """Joints with a finite range on both sides."""
        return np.isfinite(self.lower) & np.isfinite(self.upper)

    @property
    def is_symmetric(self) -> bool:
        return bool(np.array_equal(self.lower, -self.upper))

    @property
    def center(self) -> np.ndarray:
        """(lower + upper) / 2 on bounded joints, 0 elsewhere."""
        center = np.zeros(len(self))
        bounded = self.bounded
        center[bounded] = 0.5 * (self.lower[bounded] + self.upper[bounded])
        return center

    def tightened(self, margin) -> PositionRanges:
        """[lower + margin, upper − margin] (the MPC's and the barriers'
        limits); possibly empty: check with ``empty``."""
        return PositionRanges(
            lower=self.lower + margin, upper=self.upper - margin
        )

    def widened(self, margin) -> PositionRanges:
        return self.tightened(-np.asarray(margin, dtype=float))

    @property
    def empty(self) -> np.ndarray:
        """Joints whose range holds no point (lower ≥ upper)."""
        return ~(self.lower < self.upper)

    def excess(self, positions: np.ndarray) -> np.ndarray:
        """How far [rad] each sample lies outside its joint's range, ≥ 0:
        positions (n,) or (n, T)."""
        positions = np.asarray(positions, dtype=float)
        shape = (-1,) + (1,) * (positions.ndim - 1)
        lower = self.lower.reshape(shape)
        upper = self.upper.reshape(shape)
        return np.maximum(np.maximum(positions - upper, lower - positions), 0)

    def contains(self, ranges: PositionRanges) -> np.ndarray:
        """Per joint: ``ranges`` lies inside these."""
        return (ranges.lower >= self.lower) & (ranges.upper <= self.upper)

    def entries(self) -> list:
        """The YAML form: a limit where symmetric, else [lower, upper]."""
        return [
            float(high) if low == -high else [float(low), float(high)]
            for low, high in zip(self.lower, self.upper, strict=True)
        ]

    def describe(self, index: int | None = None) -> str:
        """'[-3.07, -0.07]' for one joint, or every joint's in a list."""
        if index is None:
            return "[" + ", ".join(map(self.describe, range(len(self)))) + "]"
        return f"[{_number(self.lower[index])}, {_number(self.upper[index])}]"


def sampled_span(ranges: PositionRanges) -> tuple[np.ndarray, np.ndarray]:
    """Finite bounds to draw positions in: each range, with a side open
    at a finite end reaching 2π beyond that end, and ±π on a joint open on
    both sides (a revolute joint repeats after 2π)."""
    lower, upper = ranges.lower.copy(), ranges.upper.copy()
    open_low, open_high = ~np.isfinite(lower), ~np.isfinite(upper)
    both = open_low & open_high
    lower[both], upper[both] = -np.pi, np.pi
    only_low, only_high = open_low & ~both, open_high & ~both
    lower[only_low] = upper[only_low] - 2.0 * np.pi
    upper[only_high] = lower[only_high] + 2.0 * np.pi
    return lower, upper


def _number(value: float) -> str:
    return f"{round(float(value), 4):g}"


__all__ = ["PositionEntry", "PositionRanges", "sampled_span"]
