"""The adaptive neural-network control (ANNC) baseline."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    Context,
    DiscreteValues,
    LeafSystem,
    ValueProducer,
)

from drake_smpc.config.params import AnncParams, ControllerParams
from drake_smpc.systems.baselines import annc_law
from drake_smpc.systems.checks import require_finite_ports
from drake_smpc.systems.contract import ControllerEntry, ControllerSetting
from drake_smpc.systems.kernels import unchecked
from drake_smpc.systems.leaf_systems import first_tick


def annc_centers(num_joints: int) -> np.ndarray:
    """The 64 fixed centers of docs/method.md §7.2 for Z = [q; q̇; α1; α̇1]:
    q ∈ {±1}³, q̇ = 0, α1 ∈ {±1}³, α̇1 = 0 (first three joints; others 0)."""
    joints = min(3, num_joints)
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=joints)))
    centers = []
    for position_corner in corners:
        for alpha_corner in corners:
            center = np.zeros(4 * num_joints)
            center[:joints] = position_corner
            center[2 * num_joints : 2 * num_joints + joints] = alpha_corner
            centers.append(center)
    return np.array(centers)


# The law as called at every integrator stage, on this system's own
# C-contiguous buffers: without the compiled form's type check.
_EVALUATE_ANNC = unchecked(annc_law.evaluate_annc)


@dataclass
class LawValues:
    """One evaluation of the ANNC law: [τ | Ŵ̇], updated in place."""

    values: np.ndarray


class AdaptiveNnController(LeafSystem):
    """Adaptive neural-network control, ANNC (docs/method.md §7.2).

    z1 = q_d − q, α1 = q̇_d + K1 z1, z2 = α1 − q̇;
    τ = −z1 + Kp z2 + Ŵᵀφ(Z), Z = [q; q̇; α1; α̇1], α̇1 = q̈_d + K1(q̇_d − q̇),
    with 64 fixed Gaussian nodes and Ŵ̇ = Γ_w(φ z2ᵀ − σ_w Ŵ); saturated at
    the effort limits.

    Inputs:
        estimated_state: measured [q; q̇], size 2n [rad, rad/s].
        desired_state: [q_d; q̇_d], size 2n.
        desired_acceleration: q̈_d, size n [rad/s²].
    Outputs:
        actuation: τ, size n [N·m].
        node_counts: [number of fixed nodes] (64 for 3 joints), size 1.
    State:
        Ŵ (64 × n), row-major, starting at 0: continuous, or (the sampled
        form, ``sample_period_s`` T) discrete, Ŵ_(k+1) = Ŵ_k + T Ŵ̇_k from
        the inputs held since t_k (forward Euler, like SM-ATMPC's
        weights; docs/method.md §15), nothing at t = 0.
    """

    def __init__(
        self,
        params: AnncParams,
        effort_limit_nm: np.ndarray,
        sample_period_s: float | None = None,
    ) -> None:
        super().__init__()
        n = len(effort_limit_nm)
        self._num_joints = n
        self._params = params
        # C-contiguous copies: the compiled law reads them unchecked.
        self._k1 = np.ascontiguousarray(params.k1, dtype=float)
        self._kp = np.ascontiguousarray(params.kp, dtype=float)
        self._effort_limit = np.ascontiguousarray(effort_limit_nm, float)
        self._centers = np.ascontiguousarray(annc_centers(n), dtype=float)
        self._estimated_state_port = self.DeclareVectorInputPort(
            "estimated_state", 2 * n
        )
        self._desired_state_port = self.DeclareVectorInputPort(
            "desired_state", 2 * n
        )
        self._desired_acceleration_port = self.DeclareVectorInputPort(
            "desired_acceleration", n
        )
        self._sample_period = sample_period_s
        size = len(self._centers) * n
        if sample_period_s is None:
            self.DeclareContinuousState(size)
            weights_ticket = self.xc_ticket()
        else:
            self._weights_index = self.DeclareDiscreteState(size)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=sample_period_s,
                offset_sec=0.0,  # and nothing at t = 0 (first_tick)
                update=self._advance_weights,
            )
            weights_ticket = self.xd_ticket()
        self._scalars = np.zeros(annc_law.SCALARS)
        self._scalars[annc_law.POSITION_ERROR_SIGN] = (
            params.position_error_sign
        )
        self._scalars[annc_law.VARIANCE] = params.variance
        self._scalars[annc_law.LEARNING_RATE] = params.learning_rate
        self._scalars[annc_law.SIGMA_MODIFICATION] = params.sigma_modification
        annc_law.load_compiled_law(n, len(self._centers))
        # [τ | Ŵ̇] of one evaluation of the law (annc_law.evaluate_annc).
        self._law_cache = self.DeclareCacheEntry(
            description="ANNC torque and weight derivatives",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(
                    LawValues(np.zeros(n + len(self._centers) * n))
                ).Clone,
                calc=self._calc_law,
            ),
            prerequisites_of_calc={
                weights_ticket,
                self._estimated_state_port.ticket(),
                self._desired_state_port.ticket(),
                self._desired_acceleration_port.ticket(),
            },
        )
        self.DeclareVectorOutputPort(
            "actuation",
            n,
            self._calc_actuation,
            prerequisites_of_calc={self._law_cache.ticket()},
        )
        self.DeclareVectorOutputPort(
            "node_counts",
            1,
            self._calc_node_counts,
            prerequisites_of_calc={self.nothing_ticket()},
        )

    def _calc_node_counts(self, context: Context, output) -> None:
        output.SetAtIndex(0, float(self.num_nodes))

    @property
    def num_nodes(self) -> int:
        return len(self._centers)

    def _calc_law(self, context: Context, value: AbstractValue) -> None:
        ports = (
            self._estimated_state_port,
            self._desired_state_port,
            self._desired_acceleration_port,
        )
        status = _EVALUATE_ANNC(
            *(port.EvalBasicVector(context).value() for port in ports),
            self._weights(context),  # a view; read only
            self._centers,
            self._k1,
            self._kp,
            self._effort_limit,
            self._scalars,
            value.get_mutable_value().values,
        )
        require_finite_ports(status, ports, context, "annc_controller")

    def _calc_actuation(self, context: Context, output) -> None:
        values = self._law_cache.Eval(context).values
        output.SetFromVector(values[: self._num_joints])

    def _weights(self, context: Context) -> np.ndarray:
        if self._sample_period is None:
            return context.get_continuous_state_vector().value()
        return context.get_discrete_state(self._weights_index).value()

    def _advance_weights(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """Ŵ_(k+1) = Ŵ_k + T Ŵ̇_k (the inputs held since t_k, read before
        this tick's samples replace them)."""
        if first_tick(context, self._sample_period):
            return
        rates = self._law_cache.Eval(context).values[self._num_joints :]
        discrete_state.get_mutable_vector(self._weights_index).SetFromVector(
            self._weights(context) + self._sample_period * rates
        )

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        if self._sample_period is not None:
            return  # no continuous state
        values = self._law_cache.Eval(context).values
        derivatives.get_mutable_vector().SetFromVector(
            values[self._num_joints :]
        )


def build_annc(setting: ControllerSetting) -> AdaptiveNnController:
    """Adaptive NN control baseline (docs/method.md §7.2), with discrete
    weights in the servo form."""
    servo = setting.servo
    return AdaptiveNnController(
        setting.params.annc,
        setting.limits.effort_nm,
        None if servo is None else servo.period_s,
    )


def _validate_annc(params: ControllerParams, num_joints: int) -> None:
    params.annc.validate(num_joints)


ANNC_ENTRY = ControllerEntry(
    "annc",
    build_annc,
    label="ANNC",
    summary="adaptive NN control baseline",
    validate=_validate_annc,
    sections=("annc",),
)
