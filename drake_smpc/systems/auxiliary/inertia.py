"""The configuration-dependent inertia estimate M̂(q) of the auxiliary
controller (``inertia_model: configuration``, docs/method.md §14.2): the
mass matrix of the controller's own model of the arm, held in the Context
as [M̂; M̂⁻¹] and refreshed by events.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_smpc.config.auxiliary import AuxiliaryParams
from drake_smpc.errors import ConfigError


class ConfigurationInertia:
    """M̂(q) and M̂⁻¹(q) of ``plant`` (n positions, n velocities).

    The plant's own scratch Context is a cache for CalcMassMatrix, not
    state: every value the law reads lives in the system's Context.
    """

    def __init__(self, plant: MultibodyPlant, num_joints: int) -> None:
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._num_joints = num_joints

    @staticmethod
    def maybe(
        params: AuxiliaryParams,
        plant: MultibodyPlant | None,
        num_joints: int,
    ) -> ConfigurationInertia | None:
        """The model ``params`` asks for (None for a constant M̂)."""
        if params.inertia_model != "configuration":
            return None
        if params.inertia_estimate_kg_m2:
            raise ConfigError(
                "auxiliary.inertia_model: configuration takes M̂ from the "
                "arm's model; auxiliary.inertia_estimate_kg_m2 would be "
                "ignored (leave it empty)"
            )
        if plant is None:
            raise ConfigError(
                "auxiliary.inertia_model: configuration needs the "
                "controller's model of the arm (controller_plant=)"
            )
        if (
            plant.num_positions() != num_joints
            or plant.num_velocities() != num_joints
        ):
            raise ConfigError(
                f"the controller plant has {plant.num_positions()} positions "
                f"and {plant.num_velocities()} velocities; the controller "
                f"drives {num_joints} joints"
            )
        return ConfigurationInertia(plant, num_joints)

    def value_at(self, positions: np.ndarray) -> np.ndarray:
        """[M̂(q); M̂⁻¹(q)] flattened, for the discrete state."""
        self._plant.SetPositions(self._context, positions)
        inertia = self._plant.CalcMassMatrix(self._context)
        return np.concatenate(
            [inertia.reshape(-1), np.linalg.inv(inertia).reshape(-1)]
        )

    def split(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M̂, M̂⁻¹) from the discrete state's values (contiguous views)."""
        n = self._num_joints
        return (
            values[: n * n].reshape(n, n),
            values[n * n :].reshape(n, n),
        )
