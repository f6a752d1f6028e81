"""A controller driving a robot over Drake's LCM messages, the way
drake-franka-driver runs a Panda in torque mode (and drake-iiwa-driver an
iiwa): the robot publishes its status every servo period and applies the
torque of the last command it received (``robot/interfaces.py``).

Two Drake Diagrams, each with its LCM publisher and subscriber, so each
draws with ``diagram_dot``:

- ``build_simulated_robot``: the scenario's arm (its masses, payload,
  damping, disturbance and the firmware's gravity feed-forward, as in
  ``build_closed_loop``) behind Drake's command receiver, the servo's
  latency, the servo's encoders and Drake's status sender.
- ``build_served_controller``: Drake's status receiver → the scenario's
  controller in its sampled form (``servo:``, docs/method.md §15), its
  torque leaving at its tick → Drake's command sender.

Where the sensing and the latency live: on hardware both are the robot's.
Its firmware quantises the encoders and estimates q̇ (a Panda's status
carries both), and it applies a command in the cycle after the status it
answers. So the simulated robot's ``encoders`` are the in-process form's
``ServoSensor`` and its ``actuation_latency`` the same delay block; the
served controller holds the status's q and q̇ as they come and sends
τ(s_k) as soon as it has it (``make_controller(..., served=True)``). The
gains are designed for the full ``servo`` either way. (With the
differentiation in the controller, a status lost on the way made it
differentiate a repeated position: a velocity dip, then a spike, and
≈150 N·m torque jumps at real time.) ``robot/loops.py`` runs
the two sides: in lockstep (one process over ``memq://``, or two over
``udpm://``) this is the in-process sampled loop (``simulate`` with
``servo:``) bit for bit. One difference: at t = 0 the robot has no command
yet, so its torque log reads 0 there, where the in-process loop logs
τ(s_0) for a controller whose torque needs no tick (PD, ANNC at latency 0);
both apply τ(s_0) over [0, T). The plant must be continuous
(``plant.time_step_s`` 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.lcm import DrakeLcmInterface
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, TriggerType
from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    Multiplexer,
    VectorLogSink,
)

from drake_smpc.arm.plant import (
    add_arm,
    add_firmware_gravity_compensation,
    description_of,
    make_arm_plant,
)
from drake_smpc.closed_loop.conditions import RunConditions
from drake_smpc.closed_loop.constructors import make_controller
from drake_smpc.closed_loop.logs import add_loggers
from drake_smpc.closed_loop.registry import find_controller
from drake_smpc.closed_loop.wiring import (
    add_actuation,
    add_desired_trajectory,
    add_disturbance,
    firmware_gravity_fraction,
)
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import Scenario
from drake_smpc.errors import ConfigError
from drake_smpc.robot.interfaces import PANDA, RobotInterface
from drake_smpc.systems.reference import make_reference
from drake_smpc.systems.servo import (
    ServoSensor,
    actuation_latency,
    require_periodic_program,
)
from drake_smpc.systems.sources import DesiredTrajectory


def _add_publisher(builder, name: str, channel: str, lcm_type, lcm):
    """A publisher of Drake's C++ message type that publishes only when
    told (``robot/loops.py``: at each tick)."""
    return builder.AddNamedSystem(
        name,
        LcmPublisherSystem.Make(
            channel=channel,
            lcm_type=lcm_type,
            lcm=lcm,
            publish_triggers={TriggerType.kForced},
            use_cpp_serializer=True,
        ),
    )


def _add_subscriber(builder, name: str, channel: str, lcm_type, lcm):
    """A subscriber of Drake's C++ message type (its output: the last
    message received)."""
    return builder.AddNamedSystem(
        name,
        LcmSubscriberSystem.Make(
            channel=channel, lcm_type=lcm_type, lcm=lcm, use_cpp_serializer=True
        ),
    )


def _check_servo(scenario: Scenario) -> None:
    if scenario.plant.time_step_s > 0.0:
        raise ConfigError(
            f"scenario '{scenario.name}': plant.time_step_s must be 0 for the "
            "LCM loop (a discrete plant's own update at a tick runs before "
            "the command it receives there)"
        )
    if scenario.servo is None:
        raise ConfigError(
            f"scenario '{scenario.name}' has no servo: section; a robot runs "
            "the controller as a periodic program (docs/method.md §15)"
        )
    if scenario.observation_noise.relative > 0.0:
        raise ConfigError(
            f"scenario '{scenario.name}': observation noise is not modelled "
            "over LCM (the robot's status carries its encoders' values)"
        )


@dataclass(frozen=True)
class Channels:
    """The LCM channels of one robot: its status and its command (default:
    the ones Drake's drivers use, ``RobotInterface``)."""

    status: str
    command: str

    @staticmethod
    def of(
        interface: RobotInterface,
        status: str | None = None,
        command: str | None = None,
    ) -> Channels:
        return Channels(
            status or interface.status_channel,
            command or interface.command_channel,
        )


@dataclass
class SimulatedRobot:
    """The robot side, for ``scenario`` on ``lcm``: ``diagram`` holds
    ``plant`` (with the firmware's gravity feed-forward unless
    ``models_gravity``, and the scenario's disturbance),
    ``command_subscriber`` → ``command_receiver`` (Drake's, torque mode) →
    ``actuation_latency`` (``servo.latency_s``; none at 0) → the plant's
    actuation, and the plant's state → ``encoders`` (the firmware's
    sensing at the ticks: ``servo``'s quantised q and velocity estimate,
    ``ServoSensor``) → ``status_sender`` (q, q̇, the commanded torque) →
    ``status_publisher`` (published when told);
    ``loggers`` record ``state``, ``actuation`` (the torque applied, the
    firmware's feed-forward aside) and ``desired_state`` (the scenario's
    reference, for the metrics) as ``simulate`` logs them."""

    diagram: Diagram
    plant: MultibodyPlant
    status_publisher: LcmPublisherSystem
    loggers: dict[str, VectorLogSink]
    conditions: RunConditions
    scenario: Scenario
    lcm: DrakeLcmInterface
    models_gravity: bool
    interface: RobotInterface
    channels: Channels


def build_simulated_robot(
    scenario: Scenario,
    lcm: DrakeLcmInterface,
    models_gravity: bool = False,
    interface: RobotInterface = PANDA,
    channels: Channels | None = None,
) -> SimulatedRobot:
    """The scenario's arm as a ``interface`` robot (a Panda by default) on
    ``lcm``: the torque of the last command (zero before the first),
    delayed by ``servo.latency_s``, plus the firmware's gravity
    feed-forward (off with ``models_gravity``) drives the plant; its status
    carries q, q̇ and the commanded torque."""
    _check_servo(scenario)
    channels = channels or Channels.of(interface)
    builder = DiagramBuilder()
    plant = add_arm(builder, scenario.plant)
    n = plant.num_actuators()
    subscriber = _add_subscriber(
        builder,
        "command_subscriber",
        channels.command,
        interface.command_type,
        lcm,
    )
    receiver = builder.AddNamedSystem(
        "command_receiver", interface.command_receiver(n)
    )
    state = builder.AddNamedSystem("state_split", Demultiplexer([n, n]))
    builder.Connect(plant.get_state_output_port(), state.get_input_port())
    builder.Connect(subscriber.get_output_port(), receiver.get_input_port(0))
    builder.Connect(
        state.get_output_port(0), receiver.GetInputPort("position_measured")
    )
    commanded = receiver.GetOutputPort("torque")
    torque = commanded
    if scenario.servo.latency_periods > 0:
        latency = builder.AddNamedSystem(
            "actuation_latency", actuation_latency(scenario.servo, n)
        )
        builder.Connect(commanded, latency.get_input_port())
        torque = latency.get_output_port()
    add_actuation(builder, plant, scenario, torque, models_gravity)
    add_disturbance(builder, plant, scenario)
    # The firmware's sensing: quantised encoders and the velocity estimate
    # at the servo ticks, the arithmetic of the in-process servo form.
    encoders = builder.AddNamedSystem(
        "encoders", ServoSensor(n, scenario.servo)
    )
    builder.Connect(
        plant.get_state_output_port(), encoders.GetInputPort("state")
    )
    measured = builder.AddNamedSystem("measured_split", Demultiplexer([n, n]))
    builder.Connect(
        encoders.GetOutputPort("measured_state"), measured.get_input_port()
    )
    sender = builder.AddNamedSystem("status_sender", interface.status_sender(n))
    zeros = builder.AddNamedSystem(
        "unreported", ConstantVectorSource(np.zeros(n))
    )
    sources = {
        "position_commanded": (
            receiver.GetOutputPort("position")
            if interface.command_position
            else measured.get_output_port(0)
        ),
        "position_measured": measured.get_output_port(0),
        interface.status_velocity_port: measured.get_output_port(1),
        "torque_commanded": commanded,
    }
    for index in range(sender.num_input_ports()):
        port = sender.get_input_port(index)
        if port.get_name() == "time_measured":
            continue  # optional: the message's time is the context's
        source = sources.get(port.get_name(), zeros.get_output_port())
        builder.Connect(source, port)
    publisher = _add_publisher(
        builder,
        "status_publisher",
        channels.status,
        interface.status_type,
        lcm,
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    reference = make_reference(scenario.reference)
    desired = builder.AddNamedSystem(
        "desired_trajectory", DesiredTrajectory(reference)
    )
    loggers = add_loggers(
        builder,
        {
            "state": plant.get_state_output_port(),
            "actuation": torque,
            "desired_state": desired.GetOutputPort("desired_state"),
        },
        scenario.log_period_s,
    )
    diagram = builder.Build()
    diagram.set_name("simulated_robot")
    conditions = RunConditions.of(scenario, reference)
    return SimulatedRobot(
        diagram,
        plant,
        publisher,
        loggers,
        conditions,
        scenario,
        lcm,
        models_gravity,
        interface,
        channels,
    )


@dataclass
class ServedController:
    """The controller side on ``lcm``: ``diagram`` holds
    ``status_subscriber`` → ``status_receiver`` (Drake's) →
    ``estimated_state`` (q, q̇) → ``controller`` (its sampled form, the
    torque undelayed, named as the controller) → ``command_sender``
    (Drake's, torque mode; the iiwa's position command is the measured
    position) → ``command_publisher`` (published when told), with the
    ``desired_trajectory`` and the firmware's gravity model of q as
    ``feedforward_torque``."""

    diagram: Diagram
    controller: Diagram
    command_publisher: LcmPublisherSystem
    lcm: DrakeLcmInterface
    models_gravity: bool
    scenario: Scenario
    name: str
    interface: RobotInterface
    channels: Channels


def build_served_controller(
    scenario: Scenario,
    params: ControllerParams,
    controller: str,
    lcm: DrakeLcmInterface,
    interface: RobotInterface = PANDA,
    channels: Channels | None = None,
) -> ServedController:
    """The scenario's ``controller`` (sampled form, its own model of the
    arm: nominal masses, no payload) on ``lcm``: the status's q and q̇ are
    its ``estimated_state``, the firmware's gravity model of q its
    ``feedforward_torque``; its torque goes out as a torque command at
    its tick (the robot applies the latency, ``servo.latency_s``)."""
    _check_servo(scenario)
    channels = channels or Channels.of(interface)
    builder = DiagramBuilder()
    subscriber = _add_subscriber(
        builder,
        "status_subscriber",
        channels.status,
        interface.status_type,
        lcm,
    )
    robot = make_arm_plant(description_of(scenario.plant))
    n = robot.num_actuators()
    receiver = builder.AddNamedSystem(
        "status_receiver", interface.status_receiver(n)
    )
    builder.Connect(subscriber.get_output_port(), receiver.get_input_port(0))
    state = builder.AddNamedSystem("estimated_state", Multiplexer([n, n]))
    position = receiver.GetOutputPort("position_measured")
    builder.Connect(position, state.get_input_port(0))
    builder.Connect(
        receiver.GetOutputPort(interface.status_velocity_port),
        state.get_input_port(1),
    )
    reference = make_reference(scenario.reference)
    system = builder.AddSystem(
        make_controller(
            robot,
            controller,
            params,
            scenario.constraints,
            initial_positions=reference.value(0.0)[:, 0],
            servo=scenario.servo,
            served=True,
        )
    )
    require_periodic_program(system, controller, "served controllers")
    builder.Connect(
        state.get_output_port(), system.GetInputPort("estimated_state")
    )
    add_desired_trajectory(builder, reference, system)
    entry = find_controller(controller)
    fraction = firmware_gravity_fraction(scenario, entry.models_gravity)
    if system.HasInputPort("feedforward_torque") and fraction > 0.0:
        gravity = add_firmware_gravity_compensation(
            builder, scenario.plant, fraction, state.get_output_port()
        )
        builder.Connect(gravity, system.GetInputPort("feedforward_torque"))
    sender = builder.AddNamedSystem(
        "command_sender", interface.command_sender(n)
    )
    builder.Connect(
        system.GetOutputPort("actuation"), sender.GetInputPort("torque")
    )
    if interface.command_position:
        builder.Connect(position, sender.GetInputPort("position"))
    publisher = _add_publisher(
        builder,
        "command_publisher",
        channels.command,
        interface.command_type,
        lcm,
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    diagram = builder.Build()
    diagram.set_name("served_controller")
    return ServedController(
        diagram,
        system,
        publisher,
        lcm,
        entry.models_gravity,
        scenario,
        controller,
        interface,
        channels,
    )
