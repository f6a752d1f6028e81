"""The two costs of the nominal MPC: ``SlidingModeQp`` (the paper's
sliding-mode cost, §3.4) and ``ConstrainedMpcQp`` (the CMPC baseline, §3.6).
"""

from __future__ import annotations

import numpy as np

from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.config.mpc import SlidingModeMpcParams
from drake_smpc.config.params import ConstrainedMpcParams
from drake_smpc.systems.mpc.preview import ReferencePreview
from drake_smpc.systems.mpc.qp import NominalMpcQp
from drake_smpc.systems.mpc.rows import block_diagonal


class SlidingModeQp(NominalMpcQp):
    """The sliding-mode MPC of docs/method.md §3.4.

    Sliding variable s = C_s (x̄ − x_d − ϑ), C_s = [c I]; cost
    ½ Σ_j sⱼᵀ W_j sⱼ + ½ ρΔt ‖U − U_ref‖² with W_j = Δt Q_s (j < N) and
    P = (1+ε) Δt Q_s / (1 − e^{−2 k_s Δt}) (j = N, condition (17)); no
    terminal set.
    """

    def __init__(
        self,
        a_bar: np.ndarray,
        b_bar: np.ndarray,
        params: SlidingModeMpcParams,
        sliding_gain: np.ndarray,
        position_limit_rad: PositionRanges | np.ndarray,
        velocity_limit_rad_s: np.ndarray,
    ) -> None:
        n = b_bar.shape[1]
        steps = params.num_steps()
        self.sliding_matrix = np.hstack([np.diag(sliding_gain), np.eye(n)])
        stage_weight = params.stage_weight * np.eye(n)
        decay = np.exp(-params.reaching_gain * params.period_s)
        # Terminal weight from the discrete form of condition (17).
        self.terminal_weight = (
            (1.0 + params.terminal_weight_margin)
            * params.period_s
            * stage_weight
            / (1.0 - decay**2)
        )
        self._weights = _horizon_weights(
            params.period_s * stage_weight, self.terminal_weight, steps
        )
        super().__init__(
            a_bar,
            b_bar,
            params,
            steps,
            position_limit_rad,
            velocity_limit_rad_s,
        )

    def _state_weights(self) -> list[np.ndarray]:
        # ½ sᵀ W s with s = C_s (x − a): Q_j = C_sᵀ W_j C_s.
        return [
            self.sliding_matrix.T @ weight @ self.sliding_matrix
            for weight in self._weights
        ]

    def _input_weight(self) -> np.ndarray:
        return (
            self.params.input_regularization
            * self.params.period_s
            * np.eye(self.num_inputs)
        )

    def _state_linear(
        self, virtual_state: np.ndarray, reference: ReferencePreview
    ) -> np.ndarray:
        # q_j = −Q_j a_j with a_j = x_d,j + ϑ_j (ϑ_j = Φʲ ϑ_k).
        targets = reference.states.T.reshape(-1) + (
            self.prediction_free @ virtual_state
        )
        return -self._stacked_state_weight @ targets

    def _input_linear(self, reference: ReferencePreview) -> np.ndarray:
        return (
            -self.params.input_regularization
            * self.params.period_s
            * reference.feedforward.T.reshape(-1)
        )

    def terminal_control(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Projected terminal controller (19) and Δτ = τ_fmpc − τ̄_u.

        τ̄_u = τ_r − C_s Ā ě − k_s s with ě = x̄ − x_d − ϑ, s = C_s ě; the
        projection is onto U_k. Where U_k is empty (the tightened limits
        cannot all be met by a constant input) its midpoint is used.
        """
        deviation = nominal_state - reference.current_state - virtual_state
        sliding = self.sliding_matrix @ deviation
        unsaturated = (
            reference.feedforward[:, 0]
            - self.sliding_matrix @ self.a_bar @ deviation
            - self.params.reaching_gain * sliding
        )
        projected = self._project(nominal_state, unsaturated)
        return projected, projected - unsaturated


class ConstrainedMpcQp(NominalMpcQp):
    """The CMPC baseline (docs/method.md §3.6): the standard quadratic cost.

    J = Σ_{j<N} Δt ēⱼᵀ Q ēⱼ + Σ_j Δt uⱼᵀ R uⱼ + ē_Nᵀ Q_N ē_N with ē = x̄ − x_d
    and Q_N from the continuous-time algebraic Riccati equation; the same
    nominal model and state rows as the sliding-mode MPC. Its fallback is
    the projected LQR law u = τ_r − K ē, K = R⁻¹ B̄ᵀ Q_N.
    """

    def __init__(
        self,
        a_bar: np.ndarray,
        b_bar: np.ndarray,
        params: SlidingModeMpcParams,
        cost: ConstrainedMpcParams,
        position_limit_rad: PositionRanges | np.ndarray,
        velocity_limit_rad_s: np.ndarray,
    ) -> None:
        n = b_bar.shape[1]
        steps = cost.num_steps(params.period_s)
        self.state_weight = np.diag(
            [cost.position_weight] * n + [cost.velocity_weight] * n
        )
        self.input_weight = cost.input_weight * np.eye(n)
        # SciPy only here (0.2 s to import): CMPC's terminal weight.
        from scipy.linalg import solve_continuous_are

        self.terminal_weight = solve_continuous_are(
            a_bar, b_bar, self.state_weight, self.input_weight
        )
        self.feedback_gain = np.linalg.solve(
            self.input_weight, b_bar.T @ self.terminal_weight
        )
        self._weights = _horizon_weights(
            params.period_s * self.state_weight, self.terminal_weight, steps
        )
        super().__init__(
            a_bar,
            b_bar,
            params,
            steps,
            position_limit_rad,
            velocity_limit_rad_s,
        )

    def _state_weights(self) -> list[np.ndarray]:
        return self._weights

    def _input_weight(self) -> np.ndarray:
        blocks = [self.params.period_s * self.input_weight] * self.num_steps
        return block_diagonal(blocks)

    def _state_linear(
        self, virtual_state: np.ndarray, reference: ReferencePreview
    ) -> np.ndarray:
        return -self._stacked_state_weight @ reference.states.T.reshape(-1)

    def _input_linear(self, reference: ReferencePreview) -> np.ndarray:
        return np.zeros(self.num_inputs)

    def terminal_control(
        self,
        nominal_state: np.ndarray,
        virtual_state: np.ndarray,
        reference: ReferencePreview,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Projected LQR law; no virtual state (Δτ reported as 0)."""
        error = nominal_state - reference.current_state
        unsaturated = reference.feedforward[:, 0] - self.feedback_gain @ error
        projected = self._project(nominal_state, unsaturated)
        return projected, np.zeros_like(projected)


def _horizon_weights(
    stage: np.ndarray, terminal: np.ndarray, steps: int
) -> list[np.ndarray]:
    """W_1 … W_N: the stage weight for j < N, the terminal one for j = N."""
    return [stage] * (steps - 1) + [terminal]
