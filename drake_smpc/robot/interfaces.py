"""The two robots' LCM interfaces, as Drake's drivers speak them:
drake-franka-driver (``lcmt_panda_status`` / ``lcmt_panda_command``, torque
control mode) and drake-iiwa-driver (``lcmt_iiwa_status`` /
``lcmt_iiwa_command``, torque mode: the position command holds the
measured position, the torque is added to it).

A ``RobotInterface`` says which of pydrake's systems build and read each
message on each side, which ports carry q, q̇ and the torque, and what the
hold command is. ``robot/lcm_loop.py`` builds both sides from it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from drake import (
    lcmt_iiwa_command,
    lcmt_iiwa_status,
    lcmt_panda_command,
    lcmt_panda_status,
)
from pydrake.manipulation import (
    IiwaCommandReceiver,
    IiwaCommandSender,
    IiwaControlMode,
    IiwaStatusReceiver,
    IiwaStatusSender,
    PandaCommandReceiver,
    PandaCommandSender,
    PandaControlMode,
    PandaStatusReceiver,
    PandaStatusSender,
)
from pydrake.systems.framework import LeafSystem

from drake_smpc.errors import ConfigError


@dataclass(frozen=True)
class StatusSample:
    """One status message, decoded: the robot's time [s] (its ``utime``)
    and the measured q [rad] and q̇ [rad/s]."""

    time_s: float
    positions: np.ndarray
    velocities: np.ndarray


def _panda_hold(message: Any, positions: np.ndarray) -> None:
    """Zero torque in torque control mode (the firmware compensates
    gravity)."""
    n = len(positions)
    message.control_mode_expected = lcmt_panda_status.CONTROL_MODE_TORQUE
    message.num_joint_torque = n
    message.joint_torque = [0.0] * n


def _iiwa_hold(message: Any, positions: np.ndarray) -> None:
    """The position command at ``positions`` with zero torque: the iiwa's
    joint impedance holds the arm there."""
    n = len(positions)
    message.num_joints = n
    message.joint_position = [float(value) for value in positions]
    message.num_torques = n
    message.joint_torque = [0.0] * n


@dataclass(frozen=True)
class RobotInterface:
    """One robot's messages and the pydrake systems that speak them, each
    made for a number of joints: on the robot's side (``robot-sim``) the
    ``command_receiver`` and ``status_sender``, on the controller's
    (``serve``) the ``status_receiver`` and ``command_sender``, all in
    torque mode.

    ``status_position_field`` / ``status_velocity_field``: the status
    message's q and q̇; ``status_velocity_port``: the status receiver's and
    sender's q̇ port; ``command_position``: True when the torque command
    also carries a position (the iiwa's: the measured one, so its impedance
    holds still); ``fill_hold``: writes the hold command into a message.
    """

    name: str
    status_type: Any
    command_type: Any
    status_channel: str
    command_channel: str
    command_receiver: Callable[[int], LeafSystem]
    status_sender: Callable[[int], LeafSystem]
    status_receiver: Callable[[int], LeafSystem]
    command_sender: Callable[[int], LeafSystem]
    status_position_field: str
    status_velocity_field: str
    status_velocity_port: str
    command_position: bool
    fill_hold: Callable[[Any, np.ndarray], None]

    def decode_status(self, data: bytes) -> StatusSample:
        """The status message ``data`` as q, q̇ and the robot's time."""
        message = self.status_type.decode(data)
        return StatusSample(
            message.utime * 1e-6,
            np.asarray(getattr(message, self.status_position_field), float),
            np.asarray(getattr(message, self.status_velocity_field), float),
        )

    @staticmethod
    def command_time_s(message: Any) -> float:
        """The time [s] a command message carries (its ``utime``): the
        time of the status it answers."""
        return message.utime * 1e-6

    def hold_command(self, time_s: float, positions: np.ndarray) -> bytes:
        """The command that holds the arm, encoded: zero torque on top of
        the robot's gravity compensation (Panda), and the iiwa's position
        command at ``positions`` (the last finite measurement) with zero
        torque, so its joint impedance holds the arm there."""
        message = self.command_type()
        message.utime = int(round(time_s * 1e6))
        self.fill_hold(message, positions)
        return message.encode()


PANDA = RobotInterface(
    name="panda",
    status_type=lcmt_panda_status,
    command_type=lcmt_panda_command,
    status_channel="PANDA_STATUS",
    command_channel="PANDA_COMMAND",
    command_receiver=lambda n: PandaCommandReceiver(
        n, PandaControlMode.kTorque
    ),
    status_sender=PandaStatusSender,
    status_receiver=PandaStatusReceiver,
    command_sender=lambda n: PandaCommandSender(n, PandaControlMode.kTorque),
    status_position_field="joint_position",
    status_velocity_field="joint_velocity",
    status_velocity_port="velocity_measured",
    command_position=False,
    fill_hold=_panda_hold,
)
IIWA = RobotInterface(
    name="iiwa",
    status_type=lcmt_iiwa_status,
    command_type=lcmt_iiwa_command,
    status_channel="IIWA_STATUS",
    command_channel="IIWA_COMMAND",
    command_receiver=lambda n: IiwaCommandReceiver(
        n, IiwaControlMode.kPositionAndTorque
    ),
    status_sender=IiwaStatusSender,
    status_receiver=IiwaStatusReceiver,
    command_sender=lambda n: IiwaCommandSender(
        n, IiwaControlMode.kPositionAndTorque
    ),
    status_position_field="joint_position_measured",
    status_velocity_field="joint_velocity_estimated",
    status_velocity_port="velocity_estimated",
    command_position=True,
    fill_hold=_iiwa_hold,
)
ROBOT_INTERFACES = {interface.name: interface for interface in (PANDA, IIWA)}


def robot_interface(name: str) -> RobotInterface:
    """The interface called ``name`` (``panda`` or ``iiwa``)."""
    if name not in ROBOT_INTERFACES:
        raise ConfigError(
            f"unknown robot '{name}': choose {' or '.join(ROBOT_INTERFACES)}"
        )
    return ROBOT_INTERFACES[name]
