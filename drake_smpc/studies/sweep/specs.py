"""The runs of a sweep: one ``RunSpec`` per (draw, controller), drawn from a
draw model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from drake_smpc.arm.plant import scenario_constraints
from drake_smpc.config.loading import (
    load_scenario_source,
)
from drake_smpc.config.scenario import Scenario
from drake_smpc.errors import ConfigError
from drake_smpc.studies.sweep.draws import (
    DrawModel,
    DrawnSinusoid,
    draw_reference,
    load_draw_model,
    sample,
    sample_scalar,
    start_offset_inside,
)

if TYPE_CHECKING:
    pass


# The drawn plant quantities (RunSpec fields) the summary correlates the
# worst joint's settling time with.
DRAWN_QUANTITIES = (
    "mass_scale",
    "payload_kg",
    "damping_scale",
    "gravity_compensation",
)


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs (small and picklable). ``reference``,
    ``gravity_compensation`` and ``initial_offset`` None keep the
    scenario's."""

    index: int
    controller: str
    scenario: str
    seed: int
    mass_scale: float
    payload_kg: float
    damping_scale: float
    initial_offset: tuple[float, ...] | None
    duration_s: float | None = None
    params_file: str | None = None
    gravity_compensation: float | None = None
    reference: DrawnSinusoid | None = None

    @property
    def name(self) -> str:
        return f"{self.controller}/run-{self.index:04d}"


def draw_runs(
    scenario_name: str,
    runs: int,
    seed: int,
    controllers: list[str],
    model: DrawModel | None = None,
    duration_s: float | None = None,
    params_file: str | None = None,
) -> list[RunSpec]:
    """The sweep's runs, run index-major (each index for every controller).

    Run i draws from the generator seeded [seed, i], in this order: mass
    scale, payload, damping scale, each joint's initial offset, the run's
    seed, then (where the model has them) the gravity compensation and the
    reference (draw_model's module docstring says why this order keeps old
    sweeps' draws)."""
    if runs < 1:
        raise ConfigError(f"--runs must be ≥ 1, got {runs}")
    if seed < 0:
        raise ConfigError(f"--seed must be ≥ 0, got {seed}")
    model = model or load_draw_model("full")
    scenario = load_scenario_source(scenario_name)
    specs = []
    for index in range(runs):
        draw = _draw(model, scenario, np.random.default_rng([seed, index]))
        for controller in controllers:
            specs.append(
                RunSpec(
                    index=index,
                    controller=controller,
                    scenario=scenario_name,
                    duration_s=duration_s,
                    params_file=params_file,
                    **draw,
                )
            )
    return specs


def _draw(
    model: DrawModel, scenario: Scenario, generator: np.random.Generator
) -> dict[str, Any]:
    """One run's draw (RunSpec's fields) from its own generator."""
    joints = len(scenario.initial_offset)
    draw: dict[str, Any] = {
        "mass_scale": sample_scalar(model.mass_scale, generator),
        "payload_kg": sample_scalar(model.payload_kg, generator),
        "damping_scale": sample_scalar(model.damping_scale, generator),
    }
    offset = None
    if model.initial_offset_rad is not None:
        offset = sample(model.initial_offset_rad, generator, joints)
    draw["seed"] = int(generator.integers(0, 2**31 - 1))
    if model.gravity_compensation is not None:
        draw["gravity_compensation"] = sample_scalar(
            model.gravity_compensation, generator
        )
    if model.reference is not None:
        constraints = scenario_constraints(scenario)
        position = constraints.position_ranges()
        reference = draw_reference(
            model.reference, generator, position, constraints.velocity_limits()
        )
        draw["reference"] = reference
        offset = start_offset_inside(
            reference,
            np.zeros(joints) if offset is None else offset,
            position,
            model.reference.start_inside_limits_rad,
        )
    draw["initial_offset"] = (
        None if offset is None else tuple(float(v) for v in offset)
    )
    return draw
