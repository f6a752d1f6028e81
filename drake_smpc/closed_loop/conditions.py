"""What a run of a built closed loop starts from (``RunConditions``)."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from pydrake.trajectories import Trajectory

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
