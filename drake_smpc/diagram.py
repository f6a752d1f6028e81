"""One function that wires the SM-ATMPC closed loop (the paper's Fig. 1/2).

    reference ─► sliding_mode_mpc ─► hofa_nominal_model ─┐
                        │ nominal_input                  │ nominal_state
                        ▼                                ▼
    plant.state ─► [position_sensor] ─► auxiliary_controller ─► actuation_sum
         ▲                                        firmware gravity ─┘   │
         └──────────── plant.actuation ◄───────────────────────────────┘

Every system is named after the paper's blocks, so the graphviz drawing
reads like the block diagram.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    AffineSystem,
    LogVectorOutput,
    RandomSource,
    TrajectorySource,
    VectorLogSink,
)
from pydrake.trajectories import Trajectory

from drake_smpc.auxiliary import NodeAdaptiveAuxiliaryController
from drake_smpc.config import (
    ControllerParams,
    Scenario,
    SimulatorOptions,
    validate_controller,
    validate_plant_options,
    validate_scenario,
)
from drake_smpc.hofa_model import HofaNominalModel
from drake_smpc.mpc import SlidingModeMpc, SlidingModeQp
from drake_smpc.plant import (
    JointLimits,
    add_arm,
    add_firmware_gravity_compensation,
    joint_limits,
)
from drake_smpc.reference import make_reference
from drake_smpc.sensors import NoisyPositionSensor


@dataclass
class ClosedLoop:
    """The built diagram and the handles a user needs."""

    diagram: Diagram
    plant: MultibodyPlant
    hofa_model: HofaNominalModel
    mpc: SlidingModeMpc
    auxiliary: NodeAdaptiveAuxiliaryController
    reference: Trajectory
    limits: JointLimits
    initial_state: np.ndarray
    seed: int
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)

    def create_context(self) -> Context:
        """A fresh root context with the scenario's initial conditions."""
        context = self.diagram.CreateDefaultContext()
        self.set_initial_conditions(context)
        return context

    def set_initial_conditions(self, context: Context) -> None:
        """Seeds the random sources, sets x(0) and x̄(0) = x(0)."""
        self.diagram.SetRandomContext(context, RandomGenerator(self.seed))
        self.plant.SetPositionsAndVelocities(
            self.plant.GetMyMutableContextFromRoot(context),
            self.initial_state,
        )
        self.hofa_model.set_initial_state(
            self.hofa_model.GetMyMutableContextFromRoot(context),
            self.initial_state,
        )


def _diagonal(values: list[float], size: int) -> np.ndarray:
    return np.asarray(values, dtype=float) if values else np.zeros(size)


def initial_state(scenario: Scenario, reference: Trajectory) -> np.ndarray:
    """x(0) = [q_d(0) + initial_offset; 0]."""
    positions = reference.value(0.0)[:, 0] + np.asarray(scenario.initial_offset)
    return np.concatenate([positions, np.zeros_like(positions)])


def _check_reference_inside_limits(
    reference: Trajectory, constraints: np.ndarray, scenario: Scenario
) -> None:
    times = np.linspace(0.0, scenario.duration_s, 2001)
    peak = np.max(
        np.abs(np.column_stack([reference.value(t)[:, 0] for t in times])),
        axis=1,
    )
    if np.any(peak > constraints):
        raise ValueError(
            f"the reference leaves the position constraints: peak |q_d| "
            f"{np.round(peak, 3).tolist()} > constraints.position_rad "
            f"{list(constraints)}"
        )


def build_closed_loop(
    scenario: Scenario,
    params: ControllerParams,
    simulator_options: SimulatorOptions | None = None,
) -> ClosedLoop:
    """Builds the SM-ATMPC diagram for ``scenario``.

    Raises ValueError, before anything is simulated, for inconsistent
    configurations (sizes, signs, limits beyond the URDF's).
    """
    options = simulator_options or SimulatorOptions()
    validate_plant_options(scenario.plant)
    builder = DiagramBuilder()
    plant = add_arm(builder, scenario.plant)
    n = plant.num_actuators()
    validate_scenario(scenario, n)
    validate_controller(params, n)
    limits = joint_limits(plant)
    position_limit = np.asarray(scenario.constraints.position_rad)
    velocity_limit = np.asarray(scenario.constraints.velocity_rad_s)
    if np.any(position_limit > limits.position_rad):
        raise ValueError(
            f"constraints.position_rad {list(position_limit)} exceed the URDF "
            f"joint limits {limits.position_rad.tolist()}"
        )
    reference = make_reference(scenario.reference)
    _check_reference_inside_limits(reference, position_limit, scenario)
    a0 = _diagonal(params.hofa.a0, n)
    a1 = _diagonal(params.hofa.a1, n)

    hofa_model = builder.AddNamedSystem(
        "hofa_nominal_model", HofaNominalModel(a0, a1)
    )
    a_bar, b_bar = hofa_model.state_space()
    sliding_gain = (
        np.asarray(params.mpc.sliding_gain, dtype=float)
        if params.mpc.sliding_gain
        else np.full(n, params.mpc.default_sliding_gain)
    )
    qp = SlidingModeQp(
        a_bar, b_bar, params.mpc, sliding_gain, position_limit, velocity_limit
    )
    mpc = builder.AddNamedSystem(
        "sliding_mode_mpc", SlidingModeMpc(qp, reference, a0, a1)
    )
    auxiliary = builder.AddNamedSystem(
        "auxiliary_controller",
        NodeAdaptiveAuxiliaryController(
            params.auxiliary, a0, a1, limits.effort_nm
        ),
    )
    desired = builder.AddNamedSystem(
        "desired_trajectory",
        TrajectorySource(reference, output_derivative_order=1),
    )
    builder.Connect(
        hofa_model.GetOutputPort("nominal_state"),
        mpc.GetInputPort("nominal_state"),
    )
    builder.Connect(
        mpc.GetOutputPort("nominal_input"),
        hofa_model.GetInputPort("nominal_input"),
    )
    builder.Connect(
        mpc.GetOutputPort("nominal_input"),
        auxiliary.GetInputPort("nominal_input"),
    )
    builder.Connect(
        hofa_model.GetOutputPort("nominal_state"),
        auxiliary.GetInputPort("nominal_state"),
    )
    measured_state = _add_position_sensor(builder, plant, scenario)
    builder.Connect(measured_state, auxiliary.GetInputPort("estimated_state"))
    _add_actuation(builder, plant, scenario, auxiliary)
    _add_disturbance(builder, plant, scenario)

    loggers = {
        "state": plant.get_state_output_port(),
        "desired_state": desired.get_output_port(),
        "nominal_state": hofa_model.GetOutputPort("nominal_state"),
        "nominal_input": mpc.GetOutputPort("nominal_input"),
        "mpc_statistics": mpc.GetOutputPort("solver_statistics"),
        "torque": auxiliary.GetOutputPort("actuation"),
        "diagnostics": auxiliary.GetOutputPort("diagnostics"),
    }
    sinks = {}
    for name, port in loggers.items():
        sink = LogVectorOutput(port, builder, options.log_period_s)
        sink.set_name(f"{name}_logger")
        sinks[name] = sink
    diagram = builder.Build()
    diagram.set_name("sm_atmpc")
    return ClosedLoop(
        diagram=diagram,
        plant=plant,
        hofa_model=hofa_model,
        mpc=mpc,
        auxiliary=auxiliary,
        reference=reference,
        limits=limits,
        initial_state=initial_state(scenario, reference),
        seed=scenario.seed,
        loggers=sinks,
    )


def _add_position_sensor(
    builder: DiagramBuilder, plant: MultibodyPlant, scenario: Scenario
):
    """The state the controller sees: true, or with 2 %-style noise."""
    noise = scenario.observation_noise
    if noise.relative == 0.0:
        return plant.get_state_output_port()
    n = plant.num_actuators()
    source = builder.AddNamedSystem(
        "observation_noise_source",
        RandomSource(RandomDistribution.kUniform, n, noise.period_s),
    )
    sensor = builder.AddNamedSystem(
        "position_sensor", NoisyPositionSensor(n, noise.relative)
    )
    builder.Connect(plant.get_state_output_port(), sensor.GetInputPort("state"))
    builder.Connect(
        source.get_output_port(), sensor.GetInputPort("uniform_sample")
    )
    return sensor.GetOutputPort("measured_state")


def _add_actuation(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    scenario: Scenario,
    controller,
) -> None:
    """Controller torque (+ the firmware's gravity feed-forward) → plant."""
    fraction = scenario.plant.gravity_compensation
    if fraction == 0.0:
        builder.Connect(
            controller.GetOutputPort("actuation"),
            plant.get_actuation_input_port(),
        )
        return
    gravity = add_firmware_gravity_compensation(
        builder, scenario.plant.model, fraction, plant.get_state_output_port()
    )
    total = builder.AddNamedSystem(
        "actuation_sum", Adder(2, plant.num_actuators())
    )
    builder.Connect(
        controller.GetOutputPort("actuation"), total.get_input_port(0)
    )
    builder.Connect(gravity, total.get_input_port(1))
    builder.Connect(total.get_output_port(), plant.get_actuation_input_port())


def _add_disturbance(
    builder: DiagramBuilder, plant: MultibodyPlant, scenario: Scenario
) -> None:
    """Uniform random joint torque in ±amplitude (plant's applied force)."""
    disturbance = scenario.disturbance
    if disturbance.amplitude_nm == 0.0:
        return
    n = plant.num_velocities()
    source = builder.AddNamedSystem(
        "disturbance_source",
        RandomSource(RandomDistribution.kUniform, n, disturbance.period_s),
    )
    # τ_d = a (2ξ' − 1): a stateless affine map of the U(0, 1) samples.
    scaling = builder.AddNamedSystem(
        "disturbance_torque",
        AffineSystem(
            A=np.zeros((0, 0)),
            B=np.zeros((0, n)),
            f0=np.zeros(0),
            C=np.zeros((n, 0)),
            D=2.0 * disturbance.amplitude_nm * np.eye(n),
            y0=-disturbance.amplitude_nm * np.ones(n),
        ),
    )
    builder.Connect(source.get_output_port(), scaling.get_input_port())
    builder.Connect(
        scaling.get_output_port(),
        plant.get_applied_generalized_force_input_port(),
    )
