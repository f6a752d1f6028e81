"""The configuration-dependent inertia estimate M̂(q) of the auxiliary
controller (``inertia_model: configuration``, docs/method.md §14.2): the
mass matrix of the controller's own model of the arm, with the model's
payload (a solid sphere at the tool frame) added through the tool's
Jacobian, held in the Context as [M̂; M̂⁻¹] and refreshed by events.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, RigidBody
from pydrake.systems.framework import Context, InputPort, LeafSystem

from drake_smpc.arm.plant import PAYLOAD_RADIUS_M
from drake_smpc.config.auxiliary import AuxiliaryParams
from drake_smpc.errors import ConfigError


class ConfigurationInertia:
    """M̂(q) and M̂⁻¹(q) of ``plant`` (n positions, n velocities) carrying
    ``payload_kg``, a solid sphere of ``payload_radius_m`` (the simulated
    payload's, ``arm/plant.py``) centred on ``tool_body``'s origin:
    M̂ = M(q) + m J_vᵀJ_v + (2/5) m r² J_ωᵀJ_ω.

    The plant's own scratch Context is a cache for CalcMassMatrix, not
    state: every value the law reads lives in the system's Context.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        num_joints: int,
        tool_body: RigidBody | None = None,
        payload_kg: float = 0.0,
        payload_radius_m: float = PAYLOAD_RADIUS_M,
    ) -> None:
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._num_joints = num_joints
        self._tool = tool_body
        self._payload_kg = payload_kg
        self._payload_inertia = 0.4 * payload_kg * payload_radius_m**2
        self._index = None  # the DiscreteStateIndex, once declared
        if payload_kg > 0.0 and tool_body is None:
            raise ConfigError("a model payload needs the arm's tool frame")

    def matrix_at(self, positions: np.ndarray) -> np.ndarray:
        """M̂(q) [kg·m²]."""
        self._plant.SetPositions(self._context, positions)
        inertia = self._plant.CalcMassMatrix(self._context)
        if self._payload_kg > 0.0:
            angular, linear = self._tool_jacobian()
            inertia = (
                inertia
                + self._payload_kg * linear.T @ linear
                + self._payload_inertia * angular.T @ angular
            )
        return inertia

    def gravity_at(self, positions: np.ndarray) -> np.ndarray:
        """The generalized gravity force τ_g(q) of the model with its
        payload [N·m] (M q̈ + C q̇ = τ_g + τ)."""
        self._plant.SetPositions(self._context, positions)
        gravity = self._plant.CalcGravityGeneralizedForces(self._context)
        if self._payload_kg > 0.0:
            _, linear = self._tool_jacobian()
            field = self._plant.gravity_field().gravity_vector()
            gravity = gravity + linear.T @ (self._payload_kg * field)
        return gravity

    def _tool_jacobian(self) -> tuple[np.ndarray, np.ndarray]:
        """(J_ω, J_v) of the tool frame's origin in the world, at the
        positions last set."""
        world = self._plant.world_frame()
        jacobian = self._plant.CalcJacobianSpatialVelocity(
            self._context,
            JacobianWrtVariable.kV,
            self._tool.body_frame(),
            np.zeros(3),
            world,
            world,
        )
        return jacobian[:3], jacobian[3:]

    @staticmethod
    def maybe(
        params: AuxiliaryParams,
        plant: MultibodyPlant | None,
        num_joints: int,
        tool_body: RigidBody | None = None,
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
        return ConfigurationInertia(
            plant, num_joints, tool_body, params.inertia_model_payload_kg
        )

    def value_at(self, positions: np.ndarray) -> np.ndarray:
        """[M̂(q); M̂⁻¹(q)] flattened, for the discrete state."""
        inertia = self.matrix_at(positions)
        return np.concatenate(
            [inertia.reshape(-1), np.linalg.inv(inertia).reshape(-1)]
        )

    def declare_state(
        self,
        system: LeafSystem,
        initial: tuple[np.ndarray, np.ndarray],
        period_s: float,
        estimated_state: InputPort,
        nominal_state: InputPort,
    ) -> None:
        """Declares on ``system`` the discrete state [M̂; M̂⁻¹] (starting
        at ``initial``), set to M̂(q(0)) of the measured configuration by an
        initialization event and to M̂(q̄) of the nominal one every
        ``period_s``."""
        self._index = system.DeclareDiscreteState(
            np.concatenate([initial[0].reshape(-1), initial[1].reshape(-1)])
        )

        def update_from(port: InputPort):
            def update(context: Context, discrete_state) -> None:
                positions = port.Eval(context)[: self._num_joints]
                discrete_state.get_mutable_vector(self._index).SetFromVector(
                    self.value_at(positions)
                )

            return update

        system.DeclareInitializationDiscreteUpdateEvent(
            update_from(estimated_state)
        )
        system.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period_s,
            offset_sec=0.0,
            update=update_from(nominal_state),
        )

    def in_context(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(M̂, M̂⁻¹) held in ``context`` (contiguous views)."""
        values = context.get_discrete_state(self._index).value()
        n = self._num_joints
        return (
            values[: n * n].reshape(n, n),
            values[n * n :].reshape(n, n),
        )
