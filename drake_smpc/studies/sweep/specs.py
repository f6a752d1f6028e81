"""The runs of a sweep: one ``RunSpec`` per (draw, controller), drawn from a
draw model.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from drake_smpc.arm.plant import scenario_constraints
from drake_smpc.config.loading import (
    load_scenario_source,
)
from drake_smpc.config.scenario import PlantOptions, Scenario, Sinusoid
from drake_smpc.errors import ConfigError
from drake_smpc.studies.sweep.draws import (
    DrawModel,
    draw_reference,
    load_draw_model,
    sample,
    sample_scalar,
    start_offset_inside,
)

# The drawn plant quantities (``PlantOptions`` fields) the summary
# correlates the worst joint's settling time with.
DRAWN_QUANTITIES = (
    "mass_scale",
    "payload_kg",
    "damping_scale",
    "gravity_compensation",
)


@dataclass(frozen=True)
class Draw:
    """One run's conditions drawn from a draw model, as the scenario's own
    config objects: the run's seed, the arm (``PlantOptions``: masses,
    payload, damping, gravity compensation), q(0) − q_d(0), and the
    reference (None: the scenario's)."""

    seed: int
    plant: PlantOptions
    initial_offset: list[float]
    reference: Sinusoid | None = None

    def scenario_from(self, base: Scenario) -> Scenario:
        """``base`` (the sweep's scenario) under this draw."""
        scenario = copy.deepcopy(base)
        scenario.seed = self.seed
        scenario.plant = copy.deepcopy(self.plant)
        scenario.initial_offset = list(self.initial_offset)
        if self.reference is not None:
            scenario.reference = copy.deepcopy(self.reference)
        return scenario


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs (small and picklable): which run, the
    controller, the sweep's scenario (a name or a file's path), the draw,
    and the command line's duration and ``--params``."""

    index: int
    controller: str
    scenario: str
    draw: Draw
    duration_s: float | None = None
    params_file: str | None = None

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
                    draw=draw,
                    duration_s=duration_s,
                    params_file=params_file,
                )
            )
    return specs


def _draw(
    model: DrawModel, scenario: Scenario, generator: np.random.Generator
) -> Draw:
    """One run's draw from its own generator."""
    joints = len(scenario.initial_offset)
    draw: dict[str, Any] = {
        "mass_scale": sample_scalar(model.mass_scale, generator),
        "payload_kg": sample_scalar(model.payload_kg, generator),
        "damping_scale": sample_scalar(model.damping_scale, generator),
    }
    offset = None
    if model.initial_offset_rad is not None:
        offset = sample(model.initial_offset_rad, generator, joints)
    seed = int(generator.integers(0, 2**31 - 1))
    if model.gravity_compensation is not None:
        draw["gravity_compensation"] = sample_scalar(
            model.gravity_compensation, generator
        )
    reference = None
    if model.reference is not None:
        constraints = scenario_constraints(scenario)
        position = constraints.position_ranges()
        reference = draw_reference(
            model.reference, generator, position, constraints.velocity_limits()
        )
        offset = start_offset_inside(
            reference,
            np.zeros(joints) if offset is None else offset,
            position,
            model.reference.start_inside_limits_rad,
        )
    return Draw(
        seed=seed,
        plant=dataclasses.replace(scenario.plant, **draw),
        initial_offset=(
            list(scenario.initial_offset)
            if offset is None
            else [float(v) for v in offset]
        ),
        reference=reference,
    )
