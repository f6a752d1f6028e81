"""A progress bar over simulated time, for long runs (stderr only)."""

from __future__ import annotations

import sys
import time as wall_clock
from typing import TextIO


class ProgressBar:
    """``update(t)`` redraws ``[#####.....] 3.2/10.0 s`` at most 10×/s.

    Writes nothing unless ``enabled`` (the CLI enables it on a TTY and
    without ``--quiet``).
    """

    def __init__(
        self,
        duration_s: float,
        label: str,
        enabled: bool,
        stream: TextIO = sys.stderr,
        width: int = 30,
    ) -> None:
        self._duration = duration_s
        self._label = label
        self._enabled = enabled
        self._stream = stream
        self._width = width
        self._start = wall_clock.perf_counter()
        self._last_draw = -1.0

    @property
    def enabled(self) -> bool:
        return self._enabled

    @property
    def callback(self):
        """``update`` when drawing, else None (no per-step cost)."""
        return self.update if self._enabled else None

    def update(self, simulated_s: float) -> None:
        if not self._enabled:
            return
        now = wall_clock.perf_counter()
        if now - self._last_draw < 0.1 and simulated_s < self._duration:
            return
        self._last_draw = now
        fraction = min(1.0, simulated_s / self._duration)
        filled = int(round(fraction * self._width))
        bar = "#" * filled + "." * (self._width - filled)
        self._stream.write(
            f"\r{self._label} [{bar}] {simulated_s:5.2f}/"
            f"{self._duration:.2f} s simulated, {now - self._start:5.1f} s"
        )
        self._stream.flush()

    def close(self) -> None:
        if self._enabled:
            self._stream.write("\n")
            self._stream.flush()
