"""The constrained-MPC baselines (CMPC and its variants): SM-ATMPC's tube
diagram with the standard MPC cost.
"""

from __future__ import annotations

from collections.abc import Callable

from pydrake.systems.framework import (
    System,
)

from drake_smpc.config.params import CMPC_VARIANTS, ControllerParams
from drake_smpc.systems.contract import ControllerEntry, ControllerSetting
from drake_smpc.systems.mpc.formulations import ConstrainedMpcQp
from drake_smpc.systems.sm_atmpc import (
    TUBE_MPC_SECTIONS,
    TubeMpcController,
    constraint_arrays,
    hofa_matrices,
    mpc_params_for_arm,
    start_inertia,
    tube_mpc,
)

# What each variant changes from CMPC's standard cost (docs/method.md §3.6;
# the values are the parameter table's ``cmpc`` section).
_VARIANT_SUMMARIES = {
    "cmpc": "constrained-MPC baseline (standard cost)",
    "cmpc-2": "constrained-MPC baseline, a larger input weight",
    "cmpc-3": "constrained-MPC baseline, a longer horizon",
}


def cmpc_builder(variant: str) -> Callable[[ControllerSetting], System]:
    def build_cmpc(setting: ControllerSetting) -> TubeMpcController:
        """CMPC: the same loop with the standard MPC cost (docs/method.md
        §3.6)."""
        params = setting.params
        a0, a1, a_bar, b_bar = hofa_matrices(setting)
        inertia = start_inertia(setting)
        qp = ConstrainedMpcQp(
            a_bar,
            b_bar,
            mpc_params_for_arm(setting, inertia),
            params.cmpc[variant],
            *constraint_arrays(setting),
        )
        return tube_mpc(setting, qp, "constrained_mpc", a0, a1, inertia)

    return build_cmpc


def _cmpc_validator(variant: str) -> Callable[[ControllerParams, int], None]:
    def validate(params: ControllerParams, num_joints: int) -> None:
        params.validate_tube_mpc(num_joints)
        params.cmpc[variant].validate(variant, params.mpc.period_s)

    return validate


CMPC_ENTRIES = tuple(
    ControllerEntry(
        variant,
        cmpc_builder(variant),
        label=variant.upper(),
        summary=_VARIANT_SUMMARIES[variant],
        validate=_cmpc_validator(variant),
        tube_mpc=True,
        sections=(*TUBE_MPC_SECTIONS, "cmpc"),
    )
    for variant in CMPC_VARIANTS
)
