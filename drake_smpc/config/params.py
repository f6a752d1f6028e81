"""The controller parameter table: the baselines' parameters and
``ControllerParams``, every controller's in one place (docs/method.md §10).
"""

from dataclasses import dataclass, field

import numpy as np

from drake_smpc.config.auxiliary import AuxiliaryParams
from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.config.mpc import HofaParams, SlidingModeMpcParams
from drake_smpc.config.requirements import (
    require,
    require_length,
    require_positive,
    require_whole_horizon,
)
from drake_smpc.errors import IllPosedProblemError


@dataclass
class PdParams:
    """Backstepping-style PD baseline, docs/method.md §7.1 (PAPER).

    z1 = q_d − q, α1 = q̇_d + K1 z1, z2 = α1 − q̇,
    K1 = (1 + k1_boost e^{−k1_boost_rate ‖z1‖}) k1_base I,
    τ = Kp z2 + position_error_sign · z1 + Kq q̇ (the paper prints −z1).
    """

    k1_base: float = 2.0
    k1_boost: float = 3.0
    k1_boost_rate: float = 5.0
    kp: list[float] = field(default_factory=lambda: [25.0, 10.0, 18.0])
    kq: list[float] = field(default_factory=lambda: [18.0, 8.0, 10.0])
    position_error_sign: float = -1.0

    def validate(self, num_joints: int) -> None:
        for name in ("kp", "kq"):
            require_length(getattr(self, name), num_joints, f"pd.{name}")
        require_positive(self.kp, "pd.kp")


@dataclass
class AnncParams:
    """Adaptive NN control baseline, docs/method.md §7.2.

    τ = position_error_sign · z1 + Kp z2 + Ŵᵀφ(Z), Z = [q; q̇; α1; α̇1],
    64 fixed Gaussian nodes on {±1}³ × 0 × {±1}³ × 0, Ŵ̇ = Γ_w(φ z2ᵀ − σ_w Ŵ).
    """

    k1: list[float] = field(default_factory=lambda: [1.5, 1.0, 1.0])
    kp: list[float] = field(default_factory=lambda: [18.0, 10.0, 8.0])
    variance: float = 25.0
    learning_rate: float = 50.0
    sigma_modification: float = 1e-3
    position_error_sign: float = -1.0

    def validate(self, num_joints: int) -> None:
        for name in ("k1", "kp"):
            require_length(getattr(self, name), num_joints, f"annc.{name}")
            require_positive(getattr(self, name), f"annc.{name}")
        require_positive(self.variance, "annc.variance")


@dataclass
class ConstrainedMpcParams:
    """The CMPC baseline's standard cost (docs/method.md §3.6).

    Q = diag(position_weight I, velocity_weight I), R = input_weight I,
    Q_N from the CARE; horizon T = horizon_s (a whole number of mpc.period_s).
    Everything else (nominal model, limits, solver) is the SM-MPC's.
    """

    position_weight: float = 100.0
    velocity_weight: float = 1.0
    input_weight: float = 0.01
    horizon_s: float = 0.05

    def num_steps(self, period_s: float) -> int:
        return int(round(self.horizon_s / period_s))

    def validate(self, variant: str, period_s: float) -> None:
        require_whole_horizon(
            self.horizon_s, period_s, f"cmpc.{variant}.horizon_s"
        )
        for name in ("position_weight", "velocity_weight", "input_weight"):
            require_positive(getattr(self, name), f"cmpc.{variant}.{name}")


def _default_cmpc_variants() -> dict[str, ConstrainedMpcParams]:
    return {
        "cmpc": ConstrainedMpcParams(),
        "cmpc-2": ConstrainedMpcParams(input_weight=0.05),
        "cmpc-3": ConstrainedMpcParams(horizon_s=0.08),
    }


CMPC_VARIANTS = tuple(_default_cmpc_variants())


@dataclass
class ComputedTorqueParams:
    """Drake's ``InverseDynamicsController`` baseline.

    τ = M̂(q)(q̈_d + kp e + kd ė + ki ∫e) + Ĉ(q, q̇)q̇ + Ĝ(q), e = q_d − q,
    with M̂, Ĉ, Ĝ from a controller plant whose link masses are scaled by
    (1 + model_mass_error). It models gravity itself, so the firmware's
    gravity feed-forward is off for it.
    """

    kp: float = 300.0
    kd: float = 30.0
    ki: float = 1000.0
    model_mass_error: float = -0.2

    def validate(self) -> None:
        require_positive([self.kp, self.kd], "computed_torque kp, kd")
        require(self.ki >= 0, "computed_torque.ki must be ≥ 0")
        require(
            self.model_mass_error > -1.0,
            "computed_torque.model_mass_error must be > -1",
        )


@dataclass
class ControllerParams:
    """Every controller parameter in one place (docs/method.md §10)."""

    hofa: HofaParams = field(default_factory=HofaParams)
    mpc: SlidingModeMpcParams = field(default_factory=SlidingModeMpcParams)
    auxiliary: AuxiliaryParams = field(default_factory=AuxiliaryParams)
    pd: PdParams = field(default_factory=PdParams)
    annc: AnncParams = field(default_factory=AnncParams)
    cmpc: dict[str, ConstrainedMpcParams] = field(
        default_factory=_default_cmpc_variants
    )
    computed_torque: ComputedTorqueParams = field(
        default_factory=ComputedTorqueParams
    )

    def validate_tube_mpc(self, num_joints: int) -> None:
        """HOFA model, MPC and auxiliary controller (SM-ATMPC and CMPC)."""
        self.hofa.validate(num_joints)
        self.mpc.validate(num_joints)
        self.auxiliary.validate(num_joints)

    def check_room_inside(
        self,
        ranges: PositionRanges,
        speeds: np.ndarray,
        joint_names: list[str],
    ) -> None:
        """ConfigError naming the joints whose range or speed limit the
        tube MPCs' margins (the MPC's tightening, the constraint layer's)
        leave empty."""
        layer, mpc = self.auxiliary.constraint_layer, self.mpc
        margins = [("mpc", mpc.position_margin_rad, mpc.velocity_margin_rad_s)]
        if layer.enabled:
            margins.append(
                (
                    "auxiliary.constraint_layer",
                    layer.position_margin_rad,
                    layer.velocity_margin_rad_s,
                )
            )
        for where, position, velocity in margins:
            empty = ranges.tightened(position).empty | (speeds <= velocity)
            if empty.any():
                joints = ", ".join(
                    f"{joint_names[j]} (range {ranges.describe(j)}, speed "
                    f"{speeds[j]:g})"
                    for j in np.flatnonzero(empty)
                )
                raise IllPosedProblemError(
                    f"{where}.position_margin_rad / velocity_margin_rad_s "
                    f"({position:g} / {velocity:g}) leave no room inside "
                    f"the limits of {joints}",
                    "parameters",
                )

    def non_interference_warnings(self) -> list[str]:
        """Where the constraint layer would bind on the nominal's own
        motions (docs/method.md §14.5, "Non-interference"): it then makes a
        deviation the slow tube loop keeps for seconds. The limits still
        hold, so these are warnings, not errors. Checked: κ_v ≥ κ_n, the
        layer's speed limit at or beyond the nominal's, and κ_p² (δ_q −
        layer margin) ≥ ū (κ_p ≥ 2ū/q̄̇_max needs the limits)."""
        layer, mpc = self.auxiliary.constraint_layer, self.mpc
        if not layer.enabled:
            return []
        found = []
        if layer.velocity_rate < mpc.velocity_approach_rate:
            found.append(
                "auxiliary.constraint_layer.velocity_rate < "
                "mpc.velocity_approach_rate: the velocity barrier binds on "
                "the nominal's approach to its speed limit"
            )
        if layer.velocity_margin_rad_s > mpc.velocity_margin_rad_s:
            found.append(
                "auxiliary.constraint_layer.velocity_margin_rad_s > "
                "mpc.velocity_margin_rad_s: the velocity barrier binds "
                "below the nominal's speed limit"
            )
        gap = mpc.position_margin_rad - layer.position_margin_rad
        if mpc.braking_rows and layer.position_rate**2 * gap < (
            mpc.max_nominal_input
        ):
            found.append(
                "auxiliary.constraint_layer.position_rate² × "
                "(mpc.position_margin_rad − position_margin_rad) < "
                "mpc.max_nominal_input: the position barrier binds on the "
                "nominal's braking"
            )
        return found
