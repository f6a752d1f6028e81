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


def require_finite_ports(
    status: int, ports: tuple, context, system: str
) -> None:
    """A compiled law's status: 0 (nothing to do), or k when the k-th of
    ``ports`` (1-based) was not finite; raises for that port as
    ``require_finite`` does."""
    if status:
        port = ports[status - 1]
        require_finite(port.Eval(context), port.get_name(), system)
