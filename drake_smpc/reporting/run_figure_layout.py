"""What a run's tracking figure (``run_figure.py``) is made of, known
before the run ends. Apart from matplotlib, so that a process can tell the
figure worker (``figure_worker.py``) without importing it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RunFigureLayout:
    """What a run's figure is made of: one column per joint, and the rows
    its logs have (the nominal curves of a tube controller, its two
    deviation rows)."""

    num_joints: int
    has_nominal: bool
    has_tube: bool

    @classmethod
    def of(cls, logs: dict[str, np.ndarray]) -> RunFigureLayout:
        """The layout of a run's logs (``simulate``'s keys)."""
        return cls(
            num_joints=int(logs["q"].shape[0]),
            has_nominal="q_nominal" in logs,
            has_tube="deviation" in logs,
        )

    @property
    def rows(self) -> int:
        """Position, velocity, error; and x_e1, x_e2 for a tube."""
        return 5 if self.has_tube else 3
