"""SM-ATMPC (the paper's Fig. 2) as one Diagram: the sliding-mode MPC ⇄
the HOFA nominal model, and the node-adaptive auxiliary controller.
``build_sm_atmpc(setting)`` builds it from a ``ControllerSetting``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
)

from drake_smpc.arm.plant import driven_joint_labels, nominal_mass_matrix
from drake_smpc.config.joint_ranges import PositionRanges, sampled_span
from drake_smpc.config.mpc import SlidingModeMpcParams
from drake_smpc.config.params import ControllerParams
from drake_smpc.errors import ConfigError, warn
from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)
from drake_smpc.systems.auxiliary.inertia import ConfigurationInertia
from drake_smpc.systems.auxiliary.law_setup import (
    controller_inertia_model,
    needs_inertia_model,
)
from drake_smpc.systems.contract import (
    ControllerEntry,
    ControllerSetting,
    controller_arm_model,
)
from drake_smpc.systems.hofa_model import HofaNominalModel, SampledHofaModel
from drake_smpc.systems.mpc.formulations import SlidingModeQp
from drake_smpc.systems.mpc.qp import NominalMpcQp
from drake_smpc.systems.mpc.system import NominalMpc


class TubeMpcController(Diagram):
    """SM-ATMPC (and the CMPC baselines): nominal MPC + HOFA nominal model
    + node-adaptive auxiliary controller, the paper's Fig. 2 in one block.

    Inputs:
        estimated_state: measured [q; q̇], size 2n [rad, rad/s].
        reference_trajectory: q_d(t) (abstract ``Trajectory``), previewed
            over the horizon at every MPC update.
        feedforward_torque: torque added downstream (firmware gravity),
            size n [N·m]; optional (unconnected: zero).
    Outputs:
        actuation: τ, size n [N·m].
        nominal_state: x̄ = [q̄; q̄̇] of the HOFA model, size 2n.
        nominal_input: τ̄ from the MPC, size n [rad/s²].
        solver_statistics: see ``NominalMpc``, size 4.
        deviation, tube_radius, node_counts, tube_clipped: see
            ``NodeAdaptiveAuxiliaryController``.
    Subsystems: ``hofa_nominal_model`` ⇄ ``sliding_mode_mpc`` (or
    ``constrained_mpc``), ``auxiliary_controller``.
    """

    def __init__(
        self,
        mpc: NominalMpc,
        hofa_model: HofaNominalModel | SampledHofaModel,
        auxiliary: NodeAdaptiveAuxiliaryController,
        mpc_name: str,
    ) -> None:
        super().__init__()
        builder = DiagramBuilder()
        self.hofa_model = builder.AddNamedSystem(
            "hofa_nominal_model", hofa_model
        )
        self.mpc = builder.AddNamedSystem(mpc_name, mpc)
        self.auxiliary = builder.AddNamedSystem(
            "auxiliary_controller", auxiliary
        )
        nominal_state = hofa_model.get_output_port()
        nominal_input = mpc.GetOutputPort("nominal_input")
        # The sampled model gives the MPC x̄ at its tick (SampledHofaModel).
        builder.Connect(
            hofa_model.GetOutputPort("state_at_tick")
            if isinstance(hofa_model, SampledHofaModel)
            else nominal_state,
            mpc.GetInputPort("nominal_state"),
        )
        builder.Connect(nominal_input, hofa_model.get_input_port(0))
        builder.Connect(nominal_input, auxiliary.GetInputPort("nominal_input"))
        builder.Connect(nominal_state, auxiliary.GetInputPort("nominal_state"))
        builder.ExportInput(
            auxiliary.GetInputPort("estimated_state"), "estimated_state"
        )
        builder.ConnectInput(
            "estimated_state", hofa_model.GetInputPort("estimated_state")
        )
        builder.ExportInput(
            mpc.GetInputPort("reference_trajectory"), "reference_trajectory"
        )
        builder.ExportInput(
            auxiliary.GetInputPort("feedforward_torque"), "feedforward_torque"
        )
        builder.ExportOutput(auxiliary.GetOutputPort("actuation"), "actuation")
        builder.ExportOutput(nominal_state, "nominal_state")
        builder.ExportOutput(nominal_input, "nominal_input")
        builder.ExportOutput(
            mpc.GetOutputPort("solver_statistics"), "solver_statistics"
        )
        for name in ("deviation", "tube_radius", "node_counts", "tube_clipped"):
            builder.ExportOutput(auxiliary.GetOutputPort(name), name)
        builder.BuildInto(self)


def _diagonal(values: list[float], size: int) -> np.ndarray:
    return np.asarray(values, dtype=float) if values else np.zeros(size)


def hofa_matrices(setting: ControllerSetting):
    """(a0, a1, Ā, B̄) of the HOFA nominal model (eqs 6–7)."""
    n = setting.num_joints
    a0 = _diagonal(setting.params.hofa.a0, n)
    a1 = _diagonal(setting.params.hofa.a1, n)
    return (a0, a1, *HofaNominalModel(a0, a1).state_space())


def constraint_arrays(
    setting: ControllerSetting,
) -> tuple[PositionRanges, np.ndarray]:
    """The position ranges and speed limits of the setting's constraints
    (complete: the builders resolve them against the model first)."""
    constraints = setting.scenario.constraints
    return constraints.position_ranges(), constraints.velocity_limits()


def start_inertia(setting: ControllerSetting) -> np.ndarray:
    """M̂ at q_d(0): ``auxiliary.inertia_estimate_kg_m2`` as a diagonal,
    else the controller's model of the arm with the model payload (the
    constant estimate, or the configuration model's value before its
    initialization event). Computed once per build: it sizes ū and starts
    the auxiliary controller."""
    params = setting.params.auxiliary
    if params.inertia_estimate_kg_m2:
        return controller_inertia_model(params, None, setting.num_joints)
    start = setting.reference.value(0.0)[:, 0]
    if setting.robot is None:
        return nominal_mass_matrix(
            setting.scenario.plant, start, params.inertia_model_payload_kg
        )
    robot, tool = controller_arm_model(setting)
    return ConfigurationInertia(
        robot, setting.num_joints, tool, params.inertia_model_payload_kg
    ).matrix_at(start)


def mpc_params_for_arm(
    setting: ControllerSetting, inertia: np.ndarray
) -> SlidingModeMpcParams:
    """The MPC's parameters with ū for this arm (``inertia``: M̂ at q_d(0),
    ``start_inertia``): with ``max_nominal_input_effort_share`` s > 0,
    ū = min(max_nominal_input, s · min_j τ_max,j / Σ_k |M̂_jk|); a warning
    line if M̂ ū needs more than a joint's effort limit."""
    mpc = setting.params.mpc
    share = (
        np.abs(inertia).sum(axis=1)
        * mpc.max_nominal_input
        / setting.limits.effort_nm
    )
    if mpc.max_nominal_input_effort_share > 0.0:
        u_bar = mpc.max_nominal_input * min(
            1.0, mpc.max_nominal_input_effort_share / share.max()
        )
        if mpc.max_nominal_input_configurations == "joint_ranges":
            u_bar = min(u_bar, _workspace_input_bound(setting))
        mpc = dataclasses.replace(mpc, max_nominal_input=float(u_bar))
        share = share * u_bar / setting.params.mpc.max_nominal_input
    over = np.flatnonzero(share > 1.0)
    if over.size:
        joints = ", ".join(f"{j + 1} ({share[j]:.0%})" for j in over)
        warn(
            f"M̂ ū (ū = mpc.max_nominal_input = "
            f"{mpc.max_nominal_input:g} rad/s²) needs more than the effort "
            f"limit of driven joint(s) {joints} (counted from 1); lower "
            "mpc.max_nominal_input, or set mpc.max_nominal_input_effort_share"
        )
    return mpc


# Configurations sampled in the joints' ranges for ū (joint_ranges).
WORKSPACE_SAMPLES = 512


def _workspace_input_bound(setting: ControllerSetting) -> float:
    """s · min over q and j of (τ_max,j − |G_j(q)|) / Σ_k |M̂_jk(q)| on the
    controller's model with its model payload, q drawn in the driven
    joints' ranges (a fixed draw; 2π beyond a finite end of a range open
    on that side, ±π for a joint without one) and q_d(0): the deceleration
    left everywhere after holding the arm
    (``max_nominal_input_configurations: joint_ranges``). ConfigError
    naming the joint where gravity alone takes the effort."""
    params = setting.params
    robot, tool = controller_arm_model(setting)
    model = ConfigurationInertia(
        robot,
        setting.num_joints,
        tool,
        params.auxiliary.inertia_model_payload_kg,
    )
    lower, upper = sampled_span(setting.scenario.constraints.position_ranges())
    generator = np.random.default_rng(0)
    samples = generator.uniform(lower, upper, (WORKSPACE_SAMPLES, len(lower)))
    effort = setting.limits.effort_nm
    bound = np.inf
    for positions in [setting.reference.value(0.0)[:, 0], *samples]:
        left = effort - np.abs(model.gravity_at(positions))
        if np.any(left <= 0.0):
            joint = driven_joint_labels(robot)[int(np.argmin(left))]
            raise ConfigError(
                f"the arm's gravity alone exceeds {joint}'s effort limit at "
                f"q = {np.round(positions, 3).tolist()}: "
                "mpc.max_nominal_input_configurations: joint_ranges finds "
                "no ū; narrow constraints.position_rad"
            )
        rows = np.abs(model.matrix_at(positions)).sum(axis=1)
        bound = min(bound, float((left / rows).min()))
    return params.mpc.max_nominal_input_effort_share * bound


def tube_mpc(
    setting: ControllerSetting,
    qp: NominalMpcQp,
    mpc_name: str,
    a0: np.ndarray,
    a1: np.ndarray,
    inertia: np.ndarray,
) -> TubeMpcController:
    """The tube MPC around ``qp``; ``inertia``: M̂ at q_d(0)
    (``start_inertia``)."""
    # In the sampled form the table is already servo_controller_params'.
    servo = setting.servo
    params = setting.params.auxiliary
    robot = tool = None
    if params.inertia_model == "configuration":
        robot, tool = controller_arm_model(setting)
    position_ranges, velocity_limit = constraint_arrays(setting)
    auxiliary = NodeAdaptiveAuxiliaryController(
        params,
        a0,
        a1,
        setting.limits.effort_nm,
        # A diagonal inertia_estimate_kg_m2, or no M̂ at all (v1), the
        # controller takes from params itself.
        inertia_estimate=inertia if needs_inertia_model(params) else None,
        position_limit_rad=position_ranges,
        velocity_limit_rad_s=velocity_limit,
        controller_plant=robot,
        tool_body=tool,
        sample_period_s=None if servo is None else servo.period_s,
    )
    hofa_model = (
        HofaNominalModel(a0, a1)
        if servo is None
        else SampledHofaModel(a0, a1, servo.period_s)
    )
    solve_ahead_s = (
        0.5 * servo.period_s
        if servo is not None and servo.mpc_solve == "between_ticks"
        else 0.0
    )
    return TubeMpcController(
        NominalMpc(qp, a0, a1, solve_ahead_s), hofa_model, auxiliary, mpc_name
    )


def build_sm_atmpc(setting: ControllerSetting) -> TubeMpcController:
    """The paper's SM-ATMPC: sliding-mode MPC + tube controller."""
    params, n = setting.params, setting.num_joints
    a0, a1, a_bar, b_bar = hofa_matrices(setting)
    sliding_gain = (
        np.asarray(params.mpc.sliding_gain, dtype=float)
        if params.mpc.sliding_gain
        else np.full(n, params.mpc.default_sliding_gain)
    )
    inertia = start_inertia(setting)
    qp = SlidingModeQp(
        a_bar,
        b_bar,
        mpc_params_for_arm(setting, inertia),
        sliding_gain,
        *constraint_arrays(setting),
    )
    return tube_mpc(setting, qp, "sliding_mode_mpc", a0, a1, inertia)


# The parameter table's sections the tube MPCs read (the CMPCs also cmpc).
TUBE_MPC_SECTIONS = ("hofa", "mpc", "auxiliary")


def _validate_tube_mpc(params: ControllerParams, num_joints: int) -> None:
    params.validate_tube_mpc(num_joints)


SM_ATMPC_ENTRY = ControllerEntry(
    "sm-atmpc",
    build_sm_atmpc,
    label="SM-ATMPC",
    summary="the paper's sliding-mode adaptive tube MPC",
    validate=_validate_tube_mpc,
    tube_mpc=True,
    sections=TUBE_MPC_SECTIONS,
)
