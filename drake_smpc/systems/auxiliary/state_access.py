"""Reading the auxiliary controller's state from a Context: node counts,
network weights, the inertia B̂(q) they have learned, what each continuous
state is (for the modes study), and the identifier's start v̂(0) = q̇(0).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, LeafSystem

from drake_smpc.systems.auxiliary.model import continuous_state_label
from drake_smpc.systems.auxiliary.rbf import gaussian_activations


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
            context.get_continuous_state_vector().CopyToVector()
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
        """What continuous state ``index`` is: 'W_f[node k, joint j]' or
        'W_B[node k, q̄̈ of joint i, joint j]' (0-based nodes; joints by
        ``joint_labels``, else by position 0..n−1)."""
        n = self._num_joints
        labels = joint_labels or [str(joint) for joint in range(n)]
        if len(labels) != n:
            raise ValueError(f"need {n} joint labels, got {len(labels)}")
        if not 0 <= index < self.num_continuous_states():
            raise IndexError(f"no continuous state {index}")
        return continuous_state_label(
            index,
            labels,
            self._f_weight_size,
            self._weight_size,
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

    def set_initial_velocity(
        self, context: Context, velocity: np.ndarray
    ) -> None:
        """v̂(0) = q̇(0) for the identifier (nothing without one), by hand."""
        if self._predicts:
            self._write_predicted_velocity(
                context.get_mutable_continuous_state_vector(), velocity
            )

    def _write_predicted_velocity(self, vector, velocity) -> None:
        for joint, value in enumerate(velocity):
            vector.SetAtIndex(self._weight_size + joint, value)
