"""Reading the auxiliary controller's state from a Context: node counts,
network weights, the inertia B̂(q) they have learned, what each continuous
state is (for the modes study), and the identifier's start v̂(0) = q̇(0).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from drake_smpc.systems.auxiliary.law_setup import continuous_state_label
from drake_smpc.systems.auxiliary.rbf import gaussian_activations
from drake_smpc.systems.leaf_systems import first_tick


class AuxiliaryStateAccess(LeafSystem):
    """The state layout of ``NodeAdaptiveAuxiliaryController`` (which
    sets ``_num_joints``, ``_f_weight_size``, ``_weight_size``,
    ``_node_counts_index``, ``_predicts``, ``_estimated_state_port``, ``_b``
    and the methods ``_centers`` and ``_inertia``): continuous
    [Ŵ_f; Ŵ_B; v̂], discrete node counts."""

    @property
    def num_joints(self) -> int:
        return self._num_joints

    def node_counts(self, context: Context) -> tuple[int, int]:
        """Active (l_f, l_B) in ``context``."""
        counts = context.get_discrete_state(self._node_counts_index).value()
        return int(counts[0]), int(counts[1])

    def weights(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(Ŵ_f, Ŵ_B) of the active nodes in ``context``."""
        f_weights, b_weights = self._split_weights(
            self._law_state(context).copy()
        )
        l_f, l_b = self.node_counts(context)
        return f_weights[:l_f], b_weights[: l_b * self._num_joints]

    def learned_inertia(self, context: Context) -> np.ndarray:
        """B̂(q) = M̂ + B_net(q) of (48''), n × n [kg·m²], at the measured q
        in ``context``: the matrix the law multiplies q̄̈ by, with
        B_net[j, i] = Σ_k φ_B,k(q) Ŵ_B[k n + i, j] (M̂ is zero where no
        design choice uses it; B̂ is not symmetric in general)."""
        n = self._num_joints
        _, b_weights = self.weights(context)
        _, b_centers = self._centers(context)
        position = self._estimated_state_port.Eval(context)[:n]
        activations = gaussian_activations(
            position, b_centers, self._b.variance
        )
        learned = np.einsum(
            "k,kij->ji", activations, b_weights.reshape(-1, n, n)
        )
        return self.model_inertia(context) + learned

    def model_inertia(self, context: Context) -> np.ndarray:
        """M̂ in ``context`` (constant, or M̂(q̄) held with ``inertia_model:
        configuration``), n × n [kg·m²]."""
        return self._inertia(context)[0].copy()

    def weight_name(
        self, index: int, joint_labels: list[str] | None = None
    ) -> str:
        """What entry ``index`` of the law's state [Ŵ_f; Ŵ_B; v̂] is
        (continuous, or discrete in the sampled form): 'W_f[node k, joint
        j]' or 'W_B[node k, q̄̈ of joint i, joint j]' (0-based nodes;
        joints by ``joint_labels``, else by position 0..n−1)."""
        n = self._num_joints
        labels = joint_labels or [str(joint) for joint in range(n)]
        if len(labels) != n:
            raise ValueError(f"need {n} joint labels, got {len(labels)}")
        if not 0 <= index < self.law_state_size:
            raise IndexError(f"no law state {index}")
        return continuous_state_label(
            index,
            labels,
            self._f_weight_size,
            self._weight_size,
        )

    @property
    def law_state_size(self) -> int:
        """The size of [Ŵ_f; Ŵ_B; v̂] (v̂ with the identifier only)."""
        return self._weight_size + (self._num_joints if self._predicts else 0)

    @property
    def law_state_index(self):
        """The discrete group of [Ŵ_f; Ŵ_B; v̂] in the sampled form."""
        return self._law_state_index

    @property
    def fastest_rate_per_s(self) -> float:
        """The fastest mode the identifier and the speed barrier can put in
        a continuous loop [1/s] (``AuxiliaryParams.
        fastest_identifier_rate_per_s``); 0 in the sampled form, whose
        modes are not integrated."""
        if self._sample_period is not None:
            return 0.0
        return self._params.fastest_identifier_rate_per_s()

    def _law_state(self, context: Context) -> np.ndarray:
        """[Ŵ_f; Ŵ_B; v̂] in ``context`` (a read-only view): continuous
        state, or discrete in the sampled form."""
        if self._sample_period is None:
            return context.get_continuous_state_vector().value()
        return context.get_discrete_state(self._law_state_index).value()

    def _declare_law_state(
        self, size: int, sample_period_s: float | None
    ) -> None:
        """[Ŵ_f; Ŵ_B; v̂] as continuous state, or (the sampled form) as
        discrete state with the tick count, advanced every period after
        t = 0; and the identifier's start v̂(0) = q̇(0)."""
        self._sample_period = sample_period_s
        if sample_period_s is None:
            self.DeclareContinuousState(size)
            if self._predicts:
                self.DeclareInitializationUnrestrictedUpdateEvent(
                    self._start_identifier
                )
            return
        self._law_state_index = self.DeclareDiscreteState(size)
        self._tick_index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=sample_period_s,
            offset_sec=0.0,  # and nothing at t = 0 (first_tick)
            update=self._advance_law,
        )
        if self._predicts:
            # After the servo sensor's (unrestricted) first sample.
            self.DeclareInitializationDiscreteUpdateEvent(
                self._start_sampled_identifier
            )

    def _law_time(self, context: Context) -> float:
        """t, or t_k = k T of the tick the held inputs were sampled at."""
        if self._sample_period is None:
            return context.get_time()
        tick = context.get_discrete_state(self._tick_index).GetAtIndex(0)
        return tick * self._sample_period

    def _advance_law(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """x_(k+1) = x_k + T ẋ_k from the law at t_k (the inputs held since
        t_k, read before this tick's samples replace them)."""
        if first_tick(context, self._sample_period):
            return
        rates = self._terms(context)[self._slices["state_derivatives"]]
        state = self._law_state(context)
        discrete_state.get_mutable_vector(self._law_state_index).SetFromVector(
            state + self._sample_period * rates
        )
        tick = context.get_discrete_state(self._tick_index).GetAtIndex(0)
        discrete_state.get_mutable_vector(self._tick_index).SetAtIndex(
            0, tick + 1.0
        )

    def _split_weights(
        self, weights: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        n = self._num_joints
        f_weights = weights[: self._f_weight_size].reshape(-1, n)
        b_weights = weights[self._f_weight_size : self._weight_size]
        return f_weights, b_weights.reshape(-1, n)

    def _start_identifier(self, context: Context, state) -> None:
        """v̂(0) = the measured q̇(0) (an initialization event)."""
        self._write_predicted_velocity(
            state.get_mutable_continuous_state().get_mutable_vector(),
            self._estimated_state_port.Eval(context)[self._num_joints :],
        )

    def _start_sampled_identifier(self, context: Context, discrete_state):
        """v̂(0) = the sampled q̇(0) (the sampled form's initialization)."""
        self._write_predicted_velocity(
            discrete_state.get_mutable_vector(self._law_state_index),
            self._estimated_state_port.Eval(context)[self._num_joints :],
        )

    def set_initial_velocity(
        self, context: Context, velocity: np.ndarray
    ) -> None:
        """v̂(0) = q̇(0) for the identifier (nothing without one), by hand."""
        if not self._predicts:
            return
        if self._sample_period is None:
            vector = context.get_mutable_continuous_state_vector()
        else:
            vector = context.get_mutable_discrete_state(self._law_state_index)
        self._write_predicted_velocity(vector, velocity)

    def _write_predicted_velocity(self, vector, velocity) -> None:
        for joint, value in enumerate(velocity):
            vector.SetAtIndex(self._weight_size + joint, value)
