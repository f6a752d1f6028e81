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


@dataclass(frozen=True)
class RobotInterface:
    """One robot's messages and the pydrake systems that speak them.

    ``status_velocity_port``: the status receiver's and sender's q̇ port;
    ``command_position``: True when the torque command also carries a
    position (the iiwa's: the measured one, so its impedance holds still).
    """

    name: str
    status_type: Any
    command_type: Any
    status_channel: str
    command_channel: str
    status_velocity_port: str
    command_position: bool

    # The robot's side (robot-sim).
    def command_receiver(self, num_joints: int) -> LeafSystem:
        if self.name == "panda":
            return PandaCommandReceiver(num_joints, PandaControlMode.kTorque)
        return IiwaCommandReceiver(
            num_joints, IiwaControlMode.kPositionAndTorque
        )

    def status_sender(self, num_joints: int) -> LeafSystem:
        if self.name == "panda":
            return PandaStatusSender(num_joints)
        return IiwaStatusSender(num_joints)

    # The controller's side (serve).
    def status_receiver(self, num_joints: int) -> LeafSystem:
        if self.name == "panda":
            return PandaStatusReceiver(num_joints)
        return IiwaStatusReceiver(num_joints)

    def command_sender(self, num_joints: int) -> LeafSystem:
        if self.name == "panda":
            return PandaCommandSender(num_joints, PandaControlMode.kTorque)
        return IiwaCommandSender(num_joints, IiwaControlMode.kPositionAndTorque)

    def decode_status(self, data: bytes) -> StatusSample:
        """The status message ``data`` as q, q̇ and the robot's time."""
        message = self.status_type.decode(data)
        if self.name == "panda":
            positions, velocities = (
                message.joint_position,
                message.joint_velocity,
            )
        else:
            positions = message.joint_position_measured
            velocities = message.joint_velocity_estimated
        return StatusSample(
            message.utime * 1e-6,
            np.asarray(positions, dtype=float),
            np.asarray(velocities, dtype=float),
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
        n = len(positions)
        message = self.command_type()
        message.utime = int(round(time_s * 1e6))
        if self.name == "panda":
            message.control_mode_expected = (
                lcmt_panda_status.CONTROL_MODE_TORQUE
            )
            message.num_joint_torque = n
            message.joint_torque = [0.0] * n
        else:
            message.num_joints = n
            message.joint_position = [float(value) for value in positions]
            message.num_torques = n
            message.joint_torque = [0.0] * n
        return message.encode()


PANDA = RobotInterface(
    name="panda",
    status_type=lcmt_panda_status,
    command_type=lcmt_panda_command,
    status_channel="PANDA_STATUS",
    command_channel="PANDA_COMMAND",
    status_velocity_port="velocity_measured",
    command_position=False,
)
IIWA = RobotInterface(
    name="iiwa",
    status_type=lcmt_iiwa_status,
    command_type=lcmt_iiwa_command,
    status_channel="IIWA_STATUS",
    command_channel="IIWA_COMMAND",
    status_velocity_port="velocity_estimated",
    command_position=True,
)
ROBOT_INTERFACES = {interface.name: interface for interface in (PANDA, IIWA)}


def robot_interface(name: str) -> RobotInterface:
    """The interface called ``name`` (``panda`` or ``iiwa``)."""
    if name not in ROBOT_INTERFACES:
        raise ConfigError(
            f"unknown robot '{name}': choose {' or '.join(ROBOT_INTERFACES)}"
        )
    return ROBOT_INTERFACES[name]
