"""Draw models of the Monte Carlo sweep: typed YAML, Drake's distributions.

A draw model says how far each run's simulated arm (and, optionally, its
reference) may be from what the controllers were designed for. Each field
is a number or one of Drake's scalar distributions (``pydrake.common.
schema``), written the way Drake's own scenario files write them::

    mass_scale: !Uniform {min: 0.7, max: 1.3}
    payload_kg: !Gaussian {mean: 1.0, stddev: 0.3}
    damping_scale: 1.0
    initial_offset_rad: !Uniform {min: -0.15, max: 0.15}
    reference:
      frequency_hz: !UniformDiscrete {values: [0.2, 0.4]}

The shipped models are in ``drake_smpc/draws/`` (``full``, ``mass``,
``reference``); ``drake-smpc sweep --uncertainty`` takes their name or a
file. Fields marked "per joint" are drawn once for each joint.

Sampling uses numpy, not Drake's generator, so that run i depends on
(seed, i) alone: every scalar, whatever its distribution (a plain number
too), takes one standard uniform number u from the run's generator and maps
it through the inverse CDF (``min + u (max − min)``, ``mean + stddev
Φ⁻¹(u)``, ``values[⌊u n⌋]``), in the fields' order. Changing one field's
distribution therefore leaves every other field's draws unchanged, and the
``full`` and ``mass`` models draw exactly what they drew as hard-coded
models. A field set to null (``initial_offset_rad``,
``gravity_compensation``, ``reference``) draws nothing and keeps the
scenario's value.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path
from statistics import NormalDist

import numpy as np
from pydrake.common.schema import (
    Deterministic,
    Gaussian,
    Uniform,
    UniformDiscrete,
)

from drake_smpc.config.joint_ranges import PositionRanges, sampled_span
from drake_smpc.config.scenario import Sinusoid
from drake_smpc.errors import ConfigError

DRAW_MODELS_DIRECTORY = Path(__file__).resolve().parents[2] / "draws"


# A number or one of Drake's scalar distributions (YAML tags !Deterministic,
# !Gaussian, !Uniform, !UniformDiscrete).
Distribution = float | Deterministic | Gaussian | Uniform | UniformDiscrete


@dataclass
class ReferenceDraw:
    """A sinusoid drawn for each run (docs/method.md §14.5):
    q_d,i(t) = offset_i + A_i sin(2π f t + φ_i) with the peak speed
    A_i 2π f = peak_speed_ratio_i × constraints.velocity_rad_s[i].

    Amplitudes beyond the position limits are kept (the reference then
    leaves the limits, which the controller must keep); the offset is
    the range's middle + ``offset_fraction`` × the room the amplitude
    leaves inside ``constraints.position_rad`` less
    ``position_margin_rad``. The start state is q_d(0) + the model's
    ``initial_offset_rad``, pulled
    ``start_inside_limits_rad`` inside the position limits (a q(0) outside
    the MPC's tightened limits is an ill-posed problem, and refused)."""

    frequency_hz: Distribution = field(
        default_factory=lambda: Uniform(0.15, 0.5)
    )
    peak_speed_ratio: Distribution = field(  # per joint
        default_factory=lambda: Uniform(0.6, 1.3)
    )
    phase_rad: Distribution = field(  # per joint
        default_factory=lambda: Uniform(0.0, 2.0 * math.pi)
    )
    offset_fraction: Distribution = field(  # per joint
        default_factory=lambda: Uniform(-1.0, 1.0)
    )
    position_margin_rad: float = 0.1
    start_inside_limits_rad: float = 0.07


@dataclass
class DrawModel:
    """What each run of a sweep draws: one scale for every link mass (and
    inertia), a payload at the flange [kg], one scale for every joint's
    damping (the unmodelled friction), each joint's initial offset
    q(0) − q_d(0) [rad, per joint], optionally the gravity compensation's
    share and a reference; plus its own seed for the disturbance and noise
    sources (always drawn last of the arm's quantities)."""

    mass_scale: Distribution = field(default_factory=lambda: Uniform(0.7, 1.3))
    payload_kg: Distribution = field(default_factory=lambda: Uniform(0.0, 2.0))
    damping_scale: Distribution = field(
        default_factory=lambda: Uniform(0.5, 1.5)
    )
    initial_offset_rad: Distribution | None = field(  # per joint
        default_factory=lambda: Uniform(-0.15, 0.15)
    )
    gravity_compensation: Distribution | None = None
    reference: ReferenceDraw | None = None


def draw_model_names() -> list[str]:
    return sorted(path.stem for path in DRAW_MODELS_DIRECTORY.glob("*.yaml"))


def load_draw_model(source: str) -> DrawModel:
    """A shipped draw model by name (``full``, ``mass``, ``reference``) or
    a YAML file by path; ConfigError naming the file and field otherwise."""
    from drake_smpc.config.loading import load_typed_file

    path = Path(source)
    if not source.endswith((".yaml", ".yml")) and not path.is_file():
        if source not in draw_model_names():
            raise ConfigError(
                f"unknown draw model '{source}'; known: "
                f"{', '.join(draw_model_names())}, or a YAML file"
            )
        path = DRAW_MODELS_DIRECTORY / f"{source}.yaml"
    model = load_typed_file(DrawModel, path)
    validate_draw_model(model, path)
    return model


def validate_draw_model(model: DrawModel, path: Path | str) -> None:
    """Every distribution well-formed and every drawn value admissible
    (scales and frequencies > 0, payload ≥ 0, compensation in [0, 1])."""
    admissible = {
        "mass_scale": (0.0, math.inf, False),
        "payload_kg": (0.0, math.inf, True),
        "damping_scale": (0.0, math.inf, True),
        "initial_offset_rad": (-math.inf, math.inf, True),
        "gravity_compensation": (0.0, 1.0, True),
    }
    for name, (low, high, closed) in admissible.items():
        _check_support(getattr(model, name), name, low, high, closed, path)
    reference = model.reference
    if reference is None:
        return
    checks = {
        "frequency_hz": (0.0, math.inf, False),
        "peak_speed_ratio": (0.0, math.inf, True),
        "phase_rad": (-math.inf, math.inf, True),
        "offset_fraction": (-1.0, 1.0, True),
    }
    for name, (low, high, closed) in checks.items():
        where = f"reference.{name}"
        _check_support(getattr(reference, name), where, low, high, closed, path)
    for name in ("position_margin_rad", "start_inside_limits_rad"):
        if not getattr(reference, name) >= 0.0:
            raise ConfigError(f"{path}: 'reference.{name}' must be ≥ 0")


def _support(distribution: Distribution) -> tuple[float, float]:
    """The interval a distribution's samples fall in."""
    if isinstance(distribution, int | float):
        return float(distribution), float(distribution)
    if isinstance(distribution, Deterministic):
        return distribution.value, distribution.value
    if isinstance(distribution, Uniform):
        return distribution.min, distribution.max
    if isinstance(distribution, UniformDiscrete):
        return min(distribution.values), max(distribution.values)
    if distribution.stddev == 0.0:  # a Gaussian
        return distribution.mean, distribution.mean
    return -math.inf, math.inf


def _check_support(
    distribution: Distribution | None,
    where: str,
    low: float,
    high: float,
    closed: bool,
    path: Path | str,
) -> None:
    if distribution is None:
        return
    if isinstance(distribution, UniformDiscrete) and not distribution.values:
        raise ConfigError(f"{path}: '{where}' has no values to draw from")
    uniform = isinstance(distribution, Uniform)
    if uniform and distribution.min > distribution.max:
        raise ConfigError(f"{path}: '{where}' has min > max")
    if isinstance(distribution, Gaussian) and distribution.stddev < 0.0:
        raise ConfigError(f"{path}: '{where}' has stddev < 0")
    first, last = _support(distribution)
    above = first >= low if closed else first > low
    if not (above and last <= high):
        bound = "[" if closed else "("
        raise ConfigError(
            f"{path}: '{where}' may draw values outside {bound}{low}, {high}]"
            " (a Gaussian is unbounded: use it only where any value is "
            "admissible)"
        )


def sample(
    distribution: Distribution, generator: np.random.Generator, size: int = 1
) -> np.ndarray:
    """``size`` draws, each from one standard uniform number (see the
    module docstring)."""
    u = generator.random(size)
    if isinstance(distribution, int | float):
        return np.full(size, float(distribution))
    if isinstance(distribution, Deterministic):
        return np.full(size, distribution.value)
    if isinstance(distribution, Uniform):
        low, high = distribution.min, distribution.max
        return low + (high - low) * u
    if isinstance(distribution, Gaussian):
        normal = NormalDist(distribution.mean, distribution.stddev)
        # u = 0 has probability 2⁻⁵³; its inverse CDF is −∞.
        return np.array([normal.inv_cdf(max(x, 1e-300)) for x in u])
    values = np.asarray(distribution.values, dtype=float)
    return values[np.minimum((u * len(values)).astype(int), len(values) - 1)]


def sample_scalar(
    distribution: Distribution, generator: np.random.Generator
) -> float:
    return float(sample(distribution, generator)[0])


def draw_reference(
    draw: ReferenceDraw,
    generator: np.random.Generator,
    position_ranges: PositionRanges,
    velocity_limit: np.ndarray,
) -> Sinusoid:
    """The offset is drawn about the middle of each joint's range, inside
    the room the amplitude leaves; a side without a bound is taken 2π
    beyond the other end (±π without either; ``sampled_span``)."""
    ranges = PositionRanges.of(position_ranges)
    joints = len(ranges)
    frequency = sample_scalar(draw.frequency_hz, generator)
    speed_ratio = sample(draw.peak_speed_ratio, generator, joints)
    amplitude = speed_ratio * velocity_limit / (2.0 * math.pi * frequency)
    lower, upper = sampled_span(ranges)
    half_width = (upper - lower) / 2.0
    room = np.maximum(half_width - draw.position_margin_rad - amplitude, 0)
    offset = sample(draw.offset_fraction, generator, joints) * room
    center = (lower + upper) / 2.0
    offset = np.where(center != 0.0, center + offset, offset)  # keeps −0.0
    phase = sample(draw.phase_rad, generator, joints)
    return Sinusoid(
        offset=offset.tolist(),
        amplitude=amplitude.tolist(),
        frequency_hz=frequency,
        phase=phase.tolist(),
    )


def start_offset_inside(
    reference: Sinusoid,
    offset: np.ndarray,
    position_ranges: PositionRanges,
    inside_rad: float,
) -> np.ndarray:
    """The initial offset q(0) − q_d(0) with q(0) pulled ``inside_rad``
    inside the position ranges."""
    start = reference.start()
    inside = PositionRanges.of(position_ranges).tightened(inside_rad)
    return np.clip(start + offset, inside.lower, inside.upper) - start
