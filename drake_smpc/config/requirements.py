"""The checks every configuration class uses: one readable ConfigError each."""

import math

from drake_smpc.errors import ConfigError


def require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def require_length(values: list[float], size: int, name: str) -> None:
    require(
        len(values) == size,
        f"{name} has {len(values)} entries; the arm has {size} joints",
    )


def require_positive(values: list[float] | float, name: str) -> None:
    items = values if isinstance(values, list) else [values]
    require(
        all(math.isfinite(v) and v > 0 for v in items),
        f"{name} must be positive, got {values}",
    )


def require_non_negative(value: float, name: str) -> None:
    require(
        math.isfinite(value) and value >= 0.0,
        f"{name} must be ≥ 0, got {value}",
    )


def require_whole_horizon(horizon: float, period: float, name: str) -> None:
    require_positive(horizon, name)
    steps = horizon / period
    require(
        abs(steps - round(steps)) < 1e-9 and round(steps) >= 1,
        f"{name} ({horizon}) must be a whole number of mpc.period_s ({period})",
    )
