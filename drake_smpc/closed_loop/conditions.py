"""What a run of a built closed loop starts from (``RunConditions``)."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, Diagram
from pydrake.systems.primitives import RandomSource
from pydrake.trajectories import Trajectory

from drake_smpc.arm.uncertainty import apply_plant_options
from drake_smpc.config.scenario import PlantOptions, Scenario


@dataclass(frozen=True, eq=False)  # eq: its array has no truth value
class RunConditions:
    """What a run of a built closed loop starts from, made once from a
    Scenario (``of``): x(0) = [q_d(0) + initial_offset; 0], the seed of
    its random sources, and the true arm's masses, payload and damping
    (set per Context). A sweep runs every draw on one built diagram by
    giving it new conditions."""

    initial_state: np.ndarray
    seed: int
    plant_options: PlantOptions

    def apply(
        self, diagram: Diagram, plant: MultibodyPlant, context: Context
    ) -> None:
        """Sets these conditions in ``context`` (of ``diagram``, which
        holds ``plant``): seeds the random sources, sets the true arm's
        masses, payload and damping and x(0). The initialization events are
        the caller's to run."""
        diagram.SetRandomContext(context, RandomGenerator(self.seed))
        # The scenario's disturbance and noise are then seeded again from a
        # generator of their own, so that their realization depends on the
        # seed only, not on what else draws from the shared one (Drake's
        # LinearSystem, for one, draws its random initial state there): every
        # controller meets the same disturbance.
        sources = RandomGenerator(self.seed)
        for system in diagram.GetSystems():
            if isinstance(system, RandomSource):
                system.SetRandomContext(
                    system.GetMyMutableContextFromRoot(context), sources
                )
        plant_context = plant.GetMyMutableContextFromRoot(context)
        apply_plant_options(plant, plant_context, self.plant_options)
        plant.SetPositionsAndVelocities(plant_context, self.initial_state)

    @classmethod
    def of(cls, scenario: Scenario, reference: Trajectory) -> RunConditions:
        state = initial_state(scenario, reference)
        state.setflags(write=False)  # frozen, its array too
        return cls(
            initial_state=state,
            seed=scenario.seed,
            plant_options=copy.deepcopy(scenario.plant),
        )


def initial_state(scenario: Scenario, reference: Trajectory) -> np.ndarray:
    """x(0) = [q_d(0) + initial_offset; 0]."""
    positions = reference.value(0.0)[:, 0] + np.asarray(scenario.initial_offset)
    return np.concatenate([positions, np.zeros_like(positions)])
