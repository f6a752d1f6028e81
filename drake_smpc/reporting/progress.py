"""Progress bars for long runs and sweeps (stderr only)."""

from __future__ import annotations

import sys
import time as wall_clock
from typing import TextIO


class ProgressBar:
    """``update(done)`` redraws ``label [#####.....] 3.20/10.00 s
    simulated, 1.2 s`` at most 10×/s; with ``unit="runs"`` it counts runs
    instead, ``label [###.......] 3/10 runs, 12.0 s, ETA 28 s, last NAME``
    (the sweep's), and draws every one.

    Writes nothing unless ``enabled`` (the CLI enables it on a TTY and
    without ``--quiet``).
    """

    def __init__(
        self,
        total: float,
        label: str,
        enabled: bool,
        stream: TextIO = sys.stderr,
        width: int = 30,
        unit: str = "s",
    ) -> None:
        self._total = total
        self._label = label
        self._enabled = enabled
        self._stream = stream
        self._width = width
        self._unit = unit
        self._start = wall_clock.perf_counter()
        self._last_draw = -1.0

    @property
    def enabled(self) -> bool:
        return self._enabled

    @property
    def callback(self):
        """``update`` when drawing, else None (no per-step cost)."""
        return self.update if self._enabled else None

    def update(self, done: float, note: str = "") -> None:
        if not self._enabled:
            return
        now = wall_clock.perf_counter()
        counting = self._unit != "s"
        if not counting and now - self._last_draw < 0.1 and done < self._total:
            return
        self._last_draw = now
        fraction = min(1.0, done / self._total) if self._total else 1.0
        filled = int(round(fraction * self._width))
        bar = "#" * filled + "." * (self._width - filled)
        elapsed = now - self._start
        if counting:
            # The clock runs from the start of the runs (update(0) then).
            eta = (
                f"{elapsed / done * (self._total - done):5.0f} s"
                if done
                else "    ? s"
            )
            text = (
                f"{done:.0f}/{self._total:.0f} {self._unit}, {elapsed:5.1f} s"
                f", ETA {eta}"
            )
            if note:
                text += f", last {note:<24}"
        else:
            text = (
                f"{done:5.2f}/{self._total:.2f} s simulated, {elapsed:5.1f} s"
            )
        self._stream.write(f"\r{self._label} [{bar}] {text}")
        self._stream.flush()

    def close(self) -> None:
        if self._enabled:
            self._stream.write("\n")
            self._stream.flush()
