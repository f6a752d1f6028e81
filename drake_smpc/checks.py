"""Input checks shared by the LeafSystems: fail loudly, never pass NaN on."""

from __future__ import annotations

import numpy as np

from drake_smpc.errors import NonFiniteSignalError


def require_finite(values: np.ndarray, port: str, system: str) -> np.ndarray:
    """Returns ``values``; raises ``NonFiniteSignalError`` naming the port if
    any entry is NaN or infinite (a diverged upstream system, a bad fixed
    input)."""
    if not np.isfinite(values).all():
        raise NonFiniteSignalError(
            f"{system}: input '{port}' is not finite: {np.asarray(values)}"
        )
    return values
