"""The pieces ``build_closed_loop`` (and the LCM loop's two sides) add
around the controller: the desired trajectory, the position sensor, the
actuation sum with the firmware's gravity feed-forward, the disturbance.
"""

from __future__ import annotations

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, System
from pydrake.systems.primitives import (
    Adder,
    AffineSystem,
    RandomSource,
)

from drake_smpc.arm.plant import (
    add_firmware_gravity_compensation,
)
from drake_smpc.config.scenario import Scenario
from drake_smpc.systems.contract import INPUT_PORTS
from drake_smpc.systems.sensors import NoisyPositionSensor
from drake_smpc.systems.sources import DesiredTrajectory


def output_or_none(system: System, name: str):
    return system.GetOutputPort(name) if system.HasOutputPort(name) else None


def add_position_sensor(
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


# Contract inputs the loop itself feeds (the others come from the
# desired trajectory).
LOOP_INPUTS = ("estimated_state", "feedforward_torque")


def add_desired_trajectory(
    builder: DiagramBuilder, reference, controller: System
) -> DesiredTrajectory:
    """``desired_trajectory`` (q_d, q̇_d, q̈_d and the trajectory itself)
    connected to every contract input of ``controller`` it feeds."""
    desired = builder.AddNamedSystem(
        "desired_trajectory", DesiredTrajectory(reference)
    )
    for name in INPUT_PORTS:
        if name in LOOP_INPUTS or not controller.HasInputPort(name):
            continue
        builder.Connect(
            desired.GetOutputPort(name), controller.GetInputPort(name)
        )
    return desired


def firmware_gravity_fraction(
    scenario: Scenario, models_gravity: bool
) -> float:
    """The share of G(q) the robot's firmware adds to the torque: the
    scenario's, 0 for a controller that models gravity itself (computed
    torque runs with the firmware's feed-forward off)."""
    return 0.0 if models_gravity else scenario.plant.gravity_compensation


def add_actuation(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    scenario: Scenario,
    actuation,
    models_gravity: bool,
):
    """Controller torque (+ the firmware's gravity feed-forward) → plant;
    returns the feed-forward's output port (None without one).

    A controller that models gravity itself (computed torque) runs with the
    firmware's feed-forward off.
    """
    fraction = firmware_gravity_fraction(scenario, models_gravity)
    if fraction == 0.0:
        builder.Connect(actuation, plant.get_actuation_input_port())
        return None
    gravity = add_firmware_gravity_compensation(
        builder, scenario.plant, fraction, plant.get_state_output_port()
    )
    total = builder.AddNamedSystem(
        "actuation_sum", Adder(2, plant.num_actuators())
    )
    builder.Connect(actuation, total.get_input_port(0))
    builder.Connect(gravity, total.get_input_port(1))
    builder.Connect(total.get_output_port(), plant.get_actuation_input_port())
    return gravity


def add_disturbance(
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
