"""A controller driving a robot over Drake's LCM messages, the way
drake-franka-driver runs a Panda in torque mode: the robot publishes
``lcmt_panda_status`` every servo period and applies the torque of the
last ``lcmt_panda_command`` it received.

Two Drake Diagrams, each with its LCM publisher and subscriber, so each
draws with ``diagram_dot``:

- ``build_simulated_robot``: the scenario's arm (its masses, payload,
  damping, disturbance and the firmware's gravity feed-forward, as in
  ``build_closed_loop``) behind Drake's ``PandaCommandReceiver`` and
  ``PandaStatusSender``.
- ``build_served_controller``: Drake's ``PandaStatusReceiver`` → the
  scenario's controller in its sampled form (``servo:``, docs/method.md
  §15) → ``PandaCommandSender``.

``run_lockstep`` runs both in one process, one servo tick per status
message: the robot steps to t_k and publishes its status; the controller
takes it, runs its tick at t_k and publishes its command; the robot
applies it over [t_k, t_(k+1)). Over ``memq://`` this is the in-process
sampled loop (``simulate`` with ``servo:``) bit for bit: the sampled
controller's own latency buffer holds the torque, the transport adds none.
One difference: at t = 0 the robot has no command yet, so its torque log
reads 0 there, where the in-process loop logs τ(s_0) for a controller
whose torque needs no tick (PD, ANNC at latency 0); both apply τ(s_0)
over [0, T). The plant must be continuous (``plant.time_step_s`` 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import (
    PandaCommandReceiver,
    PandaCommandSender,
    PandaControlMode,
    PandaStatusReceiver,
    PandaStatusSender,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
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
    make_arm_plant,
)
from drake_smpc.closed_loop.conditions import RunConditions
from drake_smpc.closed_loop.constructors import make_controller
from drake_smpc.closed_loop.logs import add_loggers, logs_from_loggers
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
from drake_smpc.systems.reference import make_reference
from drake_smpc.systems.servo import require_periodic_program

# The channels drake-franka-driver uses by default.
STATUS_CHANNEL = "PANDA_STATUS"
COMMAND_CHANNEL = "PANDA_COMMAND"
TORQUE_MODE = PandaControlMode.kTorque


def _add_publisher(builder, name: str, channel: str, lcm_type, lcm):
    """A publisher of Drake's C++ message type that publishes only when
    told (``run_lockstep``: at each tick)."""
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


@dataclass
class SimulatedRobot:
    """The robot side, for ``scenario`` on ``lcm``: ``diagram`` holds
    ``plant`` (with the firmware's gravity feed-forward unless
    ``models_gravity``, and the scenario's disturbance),
    ``command_subscriber`` → ``command_receiver`` (Drake's
    ``PandaCommandReceiver``, torque mode) → the plant's actuation, and
    the plant's state → ``status_sender`` (``PandaStatusSender``: q, q̇,
    the commanded torque) → ``status_publisher`` (published when told:
    ``run_lockstep``, at each tick); ``loggers`` record ``state`` and
    ``actuation`` (the commanded torque) as ``simulate`` logs them."""

    diagram: Diagram
    plant: MultibodyPlant
    status_publisher: LcmPublisherSystem
    loggers: dict[str, VectorLogSink]
    conditions: RunConditions
    scenario: Scenario
    lcm: DrakeLcmInterface
    models_gravity: bool


def build_simulated_robot(
    scenario: Scenario,
    lcm: DrakeLcmInterface,
    models_gravity: bool = False,
    status_channel: str = STATUS_CHANNEL,
    command_channel: str = COMMAND_CHANNEL,
) -> SimulatedRobot:
    """The scenario's arm as a Panda-driver robot on ``lcm``: the torque of
    the last command (zero before the first) plus the firmware's gravity
    feed-forward (off with ``models_gravity``) drives the plant; its status
    carries q, q̇ and the commanded torque."""
    _check_servo(scenario)
    builder = DiagramBuilder()
    plant = add_arm(builder, scenario.plant)
    n = plant.num_actuators()
    subscriber = _add_subscriber(
        builder, "command_subscriber", command_channel, lcmt_panda_command, lcm
    )
    receiver = builder.AddNamedSystem(
        "command_receiver", PandaCommandReceiver(n, TORQUE_MODE)
    )
    state = builder.AddNamedSystem("state_split", Demultiplexer([n, n]))
    builder.Connect(plant.get_state_output_port(), state.get_input_port())
    builder.Connect(
        subscriber.get_output_port(),
        receiver.GetInputPort("lcmt_panda_command"),
    )
    builder.Connect(
        state.get_output_port(0), receiver.GetInputPort("position_measured")
    )
    torque = receiver.GetOutputPort("torque")
    add_actuation(builder, plant, scenario, torque, models_gravity)
    add_disturbance(builder, plant, scenario)
    sender = builder.AddNamedSystem("status_sender", PandaStatusSender(n))
    zeros = builder.AddNamedSystem(
        "unreported", ConstantVectorSource(np.zeros(n))
    )
    sources = {
        "position_commanded": state.get_output_port(0),
        "position_measured": state.get_output_port(0),
        "velocity_measured": state.get_output_port(1),
        "torque_commanded": torque,
    }
    for index in range(sender.num_input_ports()):
        port = sender.get_input_port(index)
        source = sources.get(port.get_name(), zeros.get_output_port())
        builder.Connect(source, port)
    publisher = _add_publisher(
        builder, "status_publisher", status_channel, lcmt_panda_status, lcm
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    loggers = add_loggers(
        builder,
        {"state": plant.get_state_output_port(), "actuation": torque},
        scenario.log_period_s,
    )
    diagram = builder.Build()
    diagram.set_name("simulated_robot")
    conditions = RunConditions.of(scenario, make_reference(scenario.reference))
    return SimulatedRobot(
        diagram,
        plant,
        publisher,
        loggers,
        conditions,
        scenario,
        lcm,
        models_gravity,
    )


@dataclass
class ServedController:
    """The controller side on ``lcm``: ``diagram`` holds
    ``status_subscriber`` → ``status_receiver`` (``PandaStatusReceiver``)
    → ``estimated_state`` (q, q̇) → ``controller`` (its sampled form,
    named as the controller) → ``command_sender`` (``PandaCommandSender``,
    torque mode) → ``command_publisher`` (published when told:
    ``run_lockstep``, after each tick), with the ``desired_trajectory``
    and the firmware's gravity model of q as ``feedforward_torque``."""

    diagram: Diagram
    controller: Diagram
    command_publisher: LcmPublisherSystem
    lcm: DrakeLcmInterface
    models_gravity: bool


def build_served_controller(
    scenario: Scenario,
    params: ControllerParams,
    controller: str,
    lcm: DrakeLcmInterface,
    status_channel: str = STATUS_CHANNEL,
    command_channel: str = COMMAND_CHANNEL,
) -> ServedController:
    """The scenario's ``controller`` (sampled form, its own model of the
    arm: nominal masses, no payload) on ``lcm``: the status's q and q̇ are
    its ``estimated_state``, the firmware's gravity model of q its
    ``feedforward_torque``; its torque goes out as a torque command."""
    _check_servo(scenario)
    builder = DiagramBuilder()
    subscriber = _add_subscriber(
        builder, "status_subscriber", status_channel, lcmt_panda_status, lcm
    )
    robot = make_arm_plant(scenario.plant)
    n = robot.num_actuators()
    receiver = builder.AddNamedSystem("status_receiver", PandaStatusReceiver(n))
    builder.Connect(
        subscriber.get_output_port(), receiver.GetInputPort("lcmt_panda_status")
    )
    state = builder.AddNamedSystem("estimated_state", Multiplexer([n, n]))
    builder.Connect(
        receiver.GetOutputPort("position_measured"), state.get_input_port(0)
    )
    builder.Connect(
        receiver.GetOutputPort("velocity_measured"), state.get_input_port(1)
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
        "command_sender", PandaCommandSender(n, TORQUE_MODE)
    )
    builder.Connect(
        system.GetOutputPort("actuation"), sender.GetInputPort("torque")
    )
    publisher = _add_publisher(
        builder, "command_publisher", command_channel, lcmt_panda_command, lcm
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    diagram = builder.Build()
    diagram.set_name("served_controller")
    return ServedController(
        diagram, system, publisher, lcm, entry.models_gravity
    )


def run_lockstep(
    robot: SimulatedRobot, served: ServedController, duration_s: float
) -> dict[str, np.ndarray]:
    """Both sides in this process over one ``memq://`` LCM, one tick per
    status: returns the robot's logs (``time``, ``q``, ``v``,
    ``actuation``). Between processes (``udpm://``) a tick must wait for
    its status; this driver does not."""
    url = robot.lcm.get_lcm_url()
    if served.lcm is not robot.lcm or not url.startswith("memq://"):
        raise ConfigError(
            "run_lockstep runs both sides on one memq:// LCM, got "
            f"{url!r}" + ("" if served.lcm is robot.lcm else " and another")
        )
    if served.models_gravity != robot.models_gravity:
        raise ConfigError(
            "the robot's firmware gravity feed-forward must be off exactly "
            "when the controller models gravity itself (models_gravity)"
        )
    lcm, scenario = robot.lcm, robot.scenario
    period = scenario.servo.period_s
    config = scenario.chosen_simulator_config()
    robot_simulator = Simulator(robot.diagram)
    context = robot_simulator.get_mutable_context()
    robot.conditions.apply(robot.diagram, robot.plant, context)
    ApplySimulatorConfig(config, robot_simulator)
    served_simulator = Simulator(served.diagram)
    ApplySimulatorConfig(config, served_simulator)

    def publish(publisher: LcmPublisherSystem, root) -> None:
        publisher.ForcedPublish(publisher.GetMyContextFromRoot(root))
        lcm.HandleSubscriptions(0)

    publish(robot.status_publisher, context)  # the status at t = 0
    # Initialization twice: the status subscriber takes the first status in
    # the first pass, the controller's own initialization (x̄(0) = x(0),
    # v̂(0) = q̇(0)) reads it in the second. A served process must likewise
    # wait for the first status before it initializes.
    served.diagram.ExecuteInitializationEvents(
        served_simulator.get_mutable_context()
    )
    served_simulator.Initialize()
    served_simulator.AdvancePendingEvents()  # the tick at t = 0
    # The robot starts without a command (its torque log reads 0 at t = 0)
    # and applies the first over [0, T).
    robot_simulator.Initialize()
    publish(served.command_publisher, served_simulator.get_context())
    for tick in range(1, int(round(duration_s / period)) + 1):
        time = tick * period
        robot_simulator.AdvanceTo(time)
        publish(robot.status_publisher, context)
        served_simulator.AdvanceTo(time)
        served_simulator.AdvancePendingEvents()  # the tick at t_k itself
        publish(served.command_publisher, served_simulator.get_context())
    n = robot.plant.num_actuators()
    return logs_from_loggers(robot.loggers, context, n)
