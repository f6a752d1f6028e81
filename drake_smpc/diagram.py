"""One function that wires a closed loop (the paper's Fig. 1/2).

With SM-ATMPC (the default controller; baselines swap in by name, see
``controllers.py``):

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
from pydrake.geometry import Meshcat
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
from drake_smpc.controllers import (
    SM_ATMPC,
    ControllerPorts,
    ControllerSetting,
    controller_adders,
)
from drake_smpc.hofa_model import HofaNominalModel
from drake_smpc.mpc import NominalMpc
from drake_smpc.plant import (
    JointLimits,
    add_arm,
    add_firmware_gravity_compensation,
    joint_limits,
)
from drake_smpc.reference import make_reference
from drake_smpc.sensors import NoisyPositionSensor
from drake_smpc.visualization import add_meshcat_visualizers


@dataclass
class ClosedLoop:
    """The built diagram and the handles a user needs."""

    diagram: Diagram
    plant: MultibodyPlant
    controller: str
    ports: ControllerPorts
    reference: Trajectory
    limits: JointLimits
    initial_state: np.ndarray
    seed: int
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)

    @property
    def hofa_model(self) -> HofaNominalModel | None:
        return self.ports.systems.get("hofa_model")

    @property
    def mpc(self) -> NominalMpc | None:
        return self.ports.systems.get("mpc")

    @property
    def auxiliary(self) -> NodeAdaptiveAuxiliaryController | None:
        return self.ports.systems.get("auxiliary")

    def create_context(self) -> Context:
        """A fresh root context with the scenario's initial conditions."""
        context = self.diagram.CreateDefaultContext()
        self.set_initial_conditions(context)
        return context

    def set_initial_conditions(self, context: Context) -> None:
        """Seeds the random sources, sets x(0), x̄(0) = x(0) and the
        identifier's v̂(0) = q̇(0)."""
        self.diagram.SetRandomContext(context, RandomGenerator(self.seed))
        self.plant.SetPositionsAndVelocities(
            self.plant.GetMyMutableContextFromRoot(context),
            self.initial_state,
        )
        if self.hofa_model is not None:
            self.hofa_model.set_initial_state(
                self.hofa_model.GetMyMutableContextFromRoot(context),
                self.initial_state,
            )
        if self.auxiliary is not None:
            self.auxiliary.set_initial_velocity(
                self.auxiliary.GetMyMutableContextFromRoot(context),
                self.initial_state[self.plant.num_positions() :],
            )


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
    controller: str = SM_ATMPC,
    meshcat: Meshcat | None = None,
) -> ClosedLoop:
    """Builds the closed loop of ``controller`` (default SM-ATMPC).

    With ``meshcat``, the arm (and the nominal arm as a ghost) is drawn
    there; see ``visualization.py``.

    Raises ValueError, before anything is simulated, for an unknown
    controller or inconsistent configurations (sizes, signs, limits beyond
    the URDF's, a reference outside the constraints).
    """
    options = simulator_options or SimulatorOptions()
    adders = controller_adders(params)
    if controller not in adders:
        raise ValueError(
            f"unknown controller '{controller}'; choose one of: "
            f"{', '.join(adders)}"
        )
    validate_plant_options(scenario.plant)
    builder = DiagramBuilder()
    plant = add_arm(builder, scenario.plant)
    n = plant.num_actuators()
    validate_scenario(scenario, n)
    validate_controller(params, n, controller)
    limits = joint_limits(plant)
    position_limit = np.asarray(scenario.constraints.position_rad)
    if np.any(position_limit > limits.position_rad):
        raise ValueError(
            f"constraints.position_rad {list(position_limit)} exceed the URDF "
            f"joint limits {limits.position_rad.tolist()}"
        )
    reference = make_reference(scenario.reference)
    _check_reference_inside_limits(reference, position_limit, scenario)
    setting = ControllerSetting(scenario, params, reference, limits, n)
    ports = adders[controller](builder, setting)

    desired = builder.AddNamedSystem(
        "desired_trajectory",
        TrajectorySource(reference, output_derivative_order=1),
    )
    for port in ports.desired_state:
        builder.Connect(desired.get_output_port(), port)
    if ports.desired_acceleration:
        acceleration = builder.AddNamedSystem(
            "desired_acceleration",
            TrajectorySource(reference.MakeDerivative(2)),
        )
        for port in ports.desired_acceleration:
            builder.Connect(acceleration.get_output_port(), port)
    measured_state = _add_position_sensor(builder, plant, scenario)
    for port in ports.estimated_state:
        builder.Connect(measured_state, port)
    _add_actuation(builder, plant, scenario, ports)
    _add_disturbance(builder, plant, scenario)

    if meshcat is not None:
        add_meshcat_visualizers(
            builder, meshcat, scenario.plant.model, ports.nominal_state
        )

    loggers = {
        "state": plant.get_state_output_port(),
        "desired_state": desired.get_output_port(),
        "torque": ports.actuation,
        "nominal_state": ports.nominal_state,
        "nominal_input": ports.nominal_input,
        "mpc_statistics": ports.solver_statistics,
        "diagnostics": ports.tube_diagnostics,
    }
    sinks = {}
    for name, port in loggers.items():
        if port is None:
            continue
        sink = LogVectorOutput(port, builder, options.log_period_s)
        sink.set_name(f"{name}_logger")
        sinks[name] = sink
    diagram = builder.Build()
    diagram.set_name(controller.replace("-", "_"))
    return ClosedLoop(
        diagram=diagram,
        plant=plant,
        controller=controller,
        ports=ports,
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
    ports: ControllerPorts,
) -> None:
    """Controller torque (+ the firmware's gravity feed-forward) → plant.

    A controller that models gravity itself (computed torque) runs with the
    firmware's feed-forward off.
    """
    fraction = scenario.plant.gravity_compensation
    if fraction == 0.0 or ports.models_gravity:
        builder.Connect(ports.actuation, plant.get_actuation_input_port())
        return
    gravity = add_firmware_gravity_compensation(
        builder, scenario.plant.model, fraction, plant.get_state_output_port()
    )
    total = builder.AddNamedSystem(
        "actuation_sum", Adder(2, plant.num_actuators())
    )
    builder.Connect(ports.actuation, total.get_input_port(0))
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
