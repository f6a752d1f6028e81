"""A controller as a robot runs it (docs/method.md §15): a periodic program
that samples its inputs every servo period T, from quantised encoder
positions and a velocity differentiated from them, and whose torque acts
one latency after the measurement.

``SampledController`` wraps any controller of the port contract
(``systems/contract.py``) into that form; a controller with a sampled form
of its own (SM-ATMPC and the CMPCs: discrete HOFA model and auxiliary law,
``ControllerSetting.servo``) then computes its torque once per period from
the held samples.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import (
    Context,
    Diagram,
    DiagramBuilder,
    DiscreteValues,
    State,
    System,
)
from pydrake.systems.primitives import DiscreteTimeDelay, ZeroOrderHold

from drake_smpc.config.scenario import ServoConfig
from drake_smpc.errors import ConfigError
from drake_smpc.systems.contract import (
    DIAGNOSTIC_PORTS,
    INPUT_PORTS,
    check_port_contract,
)
from drake_smpc.systems.leaf_systems import (
    LeafSystemWithoutContinuousState,
    first_tick,
)

# The contract's vector inputs the servo samples besides the state.
HELD_INPUTS = ("desired_state", "desired_acceleration", "feedforward_torque")


def velocity_filter_pole(servo: ServoConfig) -> float:
    """α of the velocity low-pass v_k = α v_(k−1) + (1 − α) v_raw,k: the
    exact discretisation e^(−2π f T) of a first-order filter of ``f`` Hz
    (0 without a filter)."""
    if servo.velocity_filter_hz == 0.0:
        return 0.0
    return math.exp(-2.0 * math.pi * servo.velocity_filter_hz * servo.period_s)


class ServoSensor(LeafSystemWithoutContinuousState):
    """The robot's sensing at the servo rate: every T the joint positions
    are quantised (q_k = r round(q(t_k) / r)), the velocity is the plant's
    q̇(t_k) (``velocity: measured``) or (q_k − q_(k−1))/T low-passed by
    ``velocity_filter_pole`` (``differentiated``), and the other vector
    inputs are sampled; every output holds its sample until the next tick.

    Why not Drake's ``ZeroOrderHold`` → ``StateInterpolatorWithDiscrete
    Derivative`` → discrete filter: each of them outputs its state, so a
    chain of them delays the sample by one period per block, and the
    latency would be a side effect of the wiring; here the torque's one
    delay block gives exactly ``servo.latency_s``. And the samples
    are taken at initialization too (an unrestricted event, which Drake
    runs before discrete ones), so a controller's own start (x̄(0) = x(0))
    reads the measurement, not zeros.

    Inputs:
        state: the arm's [q; q̇] (plant or noisy sensor), size 2n
            [rad, rad/s].
        desired_state (2n), desired_acceleration (n), feedforward_torque
            (n) [N·m]: sampled as they are; each optional.
    Outputs:
        measured_state: [q_k; v_k], size 2n [rad, rad/s].
        desired_state, desired_acceleration, feedforward_torque: the held
            samples.
    State:
        discrete: [q_k (n); v_k (n)], and one group per held input.
    """

    def __init__(self, num_joints: int, servo: ServoConfig) -> None:
        super().__init__()
        n = num_joints
        self._num_joints = n
        self._period = servo.period_s
        self._resolution = servo.position_resolution_rad
        self._differentiates = servo.velocity == "differentiated"
        self._pole = velocity_filter_pole(servo)
        self._state_port = self.DeclareVectorInputPort("state", 2 * n)
        self._measured_index = self.DeclareDiscreteState(2 * n)
        self.DeclareStateOutputPort("measured_state", self._measured_index)
        self._held = []
        for name in HELD_INPUTS:
            size = INPUT_PORTS[name] * n
            port = self.DeclareVectorInputPort(name, size)
            index = self.DeclareDiscreteState(size)
            self.DeclareStateOutputPort(name, index)
            self._held.append((port, index))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._first_sample)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._period,
            offset_sec=0.0,
            update=self._sample,
        )

    def _quantised(self, positions: np.ndarray) -> np.ndarray:
        if self._resolution == 0.0:
            return positions.copy()
        return self._resolution * np.round(positions / self._resolution)

    def _measurement(
        self, context: Context, last: np.ndarray | None
    ) -> np.ndarray:
        """[q_k; v_k] from the input now and the last sample (None at
        initialization: the velocity is then the plant's q̇(0); every
        scenario starts at rest, where a robot's estimator also reads
        0)."""
        n = self._num_joints
        state = self._state_port.Eval(context)
        positions = self._quantised(state[:n])
        if not self._differentiates or last is None:
            return np.concatenate([positions, state[n:]])
        raw = (positions - last[:n]) / self._period
        velocity = self._pole * last[n:] + (1.0 - self._pole) * raw
        return np.concatenate([positions, velocity])

    def _write_held(self, context: Context, values: DiscreteValues) -> None:
        for port, index in self._held:
            if port.HasValue(context):
                values.get_mutable_vector(index).SetFromVector(
                    port.Eval(context)
                )

    def _first_sample(self, context: Context, state: State) -> None:
        values = state.get_mutable_discrete_state()
        values.get_mutable_vector(self._measured_index).SetFromVector(
            self._measurement(context, None)
        )
        self._write_held(context, values)

    def _sample(self, context: Context, values: DiscreteValues) -> None:
        if first_tick(context, self._period):
            return  # the sample at t = 0 is initialization's
        last = context.get_discrete_state(self._measured_index).value()
        values.get_mutable_vector(self._measured_index).SetFromVector(
            self._measurement(context, last)
        )
        self._write_held(context, values)


def served_sensing(servo: ServoConfig) -> ServoConfig:
    """The sensing left to a served controller: the robot's status
    carries the quantised q and its velocity estimate, so the controller's
    sensor holds them as they come (no quantisation, ``measured``)."""
    return dataclasses.replace(
        servo, position_resolution_rad=0.0, velocity="measured"
    )


def actuation_latency(servo: ServoConfig, num_joints: int) -> System:
    """The torque's delay (``servo.latency_periods`` ≥ 1): a block
    updated at the ticks reads the torque of the sample held since the
    last tick, so it already delays by one period (a ``ZeroOrderHold``);
    each further period is one step of Drake's ``DiscreteTimeDelay``."""
    periods = servo.latency_periods
    if periods == 1:
        return ZeroOrderHold(servo.period_s, num_joints)
    return DiscreteTimeDelay(servo.period_s, periods - 1, num_joints)


class SampledController(Diagram):
    """Any controller of the port contract as a periodic program at
    ``servo.period_s``: its vector inputs come from a ``ServoSensor``, its
    torque is delayed by ``servo.latency_s`` (Drake's ``ZeroOrderHold``
    for one period, ``DiscreteTimeDelay`` for more; none at 0). A
    controller built with the same ``servo`` in its ``ControllerSetting``
    (SM-ATMPC, the CMPCs, ANNC) is discrete itself: its torque is then
    constant over each period. Others (computed torque: Drake's
    ``InverseDynamicsController`` keeps its integral as continuous state at
    any ki; registered controllers) still integrate their own ODEs on the
    held samples; a latency of at least one period then holds their
    torque too, and a latency of 0 is refused.

    At the start, Drake's hold and delay blocks take their first sample at
    t = 0 (the controller's blocks skip that tick): with one period of
    latency τ(s_0) acts over [0, 2T); with d ≥ 2, zero torque acts for the
    first d − 1 periods, then τ(s_0) for two. From t = dT + T on, the
    torque over [t_k, t_(k+1)) is τ(s_(k−d)).

    Inputs and outputs: the wrapped controller's (the port contract); the
    diagnostics (``nominal_state``, ``deviation``, ...) are the inner
    controller's, unheld.
    Subsystems: ``servo_sensor`` → ``control_law`` (the controller) →
    ``actuation_latency``. ``servo`` is validated where it enters
    (``Scenario.validate``, ``make_controller``).

    ``served``: the robot's firmware does the sensing and the delay (a
    served controller, ``robot/lcm_loop.py``): the status already carries
    the quantised q and the estimated q̇, so the sensor only holds them
    (``served_sensing``), and the torque leaves at its tick, undelayed,
    for the robot to apply ``servo.latency_s`` later. The simulated robot
    puts this module's ``ServoSensor`` before its status sender and its
    delay block after its command receiver: the same arithmetic, on the
    robot's side. The gains are designed for the full ``servo`` either
    way.
    """

    def __init__(
        self,
        controller: System,
        servo: ServoConfig,
        num_joints: int,
        discrete: bool,
        served: bool = False,
    ) -> None:
        super().__init__()
        if servo.latency_periods == 0 and not discrete:
            raise ConfigError(
                "this controller has no sampled form "
                "of its own (its state is continuous), so servo.latency_s = "
                "0 cannot hold its torque over a period; give a latency of "
                "at least one servo.period_s"
            )
        n = num_joints
        self.inner = controller
        self.servo = servo
        builder = DiagramBuilder()
        sensor = builder.AddNamedSystem(
            "servo_sensor",
            ServoSensor(n, served_sensing(servo) if served else servo),
        )
        builder.AddSystem(controller)
        builder.ExportInput(sensor.GetInputPort("state"), "estimated_state")
        builder.Connect(
            sensor.GetOutputPort("measured_state"),
            controller.GetInputPort("estimated_state"),
        )
        for name in HELD_INPUTS:
            if controller.HasInputPort(name):
                builder.ExportInput(sensor.GetInputPort(name), name)
                builder.Connect(
                    sensor.GetOutputPort(name), controller.GetInputPort(name)
                )
        if controller.HasInputPort("reference_trajectory"):
            builder.ExportInput(
                controller.GetInputPort("reference_trajectory"),
                "reference_trajectory",
            )
        actuation = controller.GetOutputPort("actuation")
        if servo.latency_periods > 0 and not served:
            delay = builder.AddNamedSystem(
                "actuation_latency", actuation_latency(servo, n)
            )
            builder.Connect(actuation, delay.get_input_port())
            actuation = delay.get_output_port()
        builder.ExportOutput(actuation, "actuation")
        for name in DIAGNOSTIC_PORTS:
            if controller.HasOutputPort(name):
                builder.ExportOutput(controller.GetOutputPort(name), name)
        builder.BuildInto(self)

    # The closed loop's handles on a tube MPC's blocks (ClosedLoop.mpc, ...).
    @property
    def hofa_model(self):
        return getattr(self.inner, "hofa_model", None)

    @property
    def mpc(self):
        return getattr(self.inner, "mpc", None)

    @property
    def auxiliary(self):
        return getattr(self.inner, "auxiliary", None)


def require_periodic_program(system: System, name: str, purpose: str) -> None:
    """ConfigError unless the sampled form ``system`` of controller
    ``name`` is a periodic program (discrete state only). ``purpose``: what
    needs it, for the message."""
    if system.num_continuous_states():
        raise ConfigError(
            f"controller '{name}' keeps continuous state in the servo form "
            "(it integrates its own ODEs between ticks; Drake's "
            "InverseDynamicsController keeps its integral at any ki); "
            f"{purpose} need a periodic program: SM-ATMPC, a CMPC, PD or ANNC"
        )


def sampled_form(
    controller: System,
    name: str,
    servo: ServoConfig | None,
    num_joints: int,
    served: bool = False,
) -> System:
    """``controller`` (built with ``servo`` in its setting) as the servo
    runs it: a ``SampledController`` around it, or itself when ``servo``
    is None (the continuous-time design). ``name``: the controller's name,
    for messages; ``served``: as ``SampledController``'s."""
    if servo is None:
        return controller
    check_port_contract(controller, name, num_joints)
    controller.set_name("control_law")
    return SampledController(
        controller,
        servo,
        num_joints,
        discrete=controller.num_continuous_states() == 0,
        served=served,
    )
