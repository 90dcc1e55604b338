"""Robot model: parameters, double-Ackermann kinematics, footprint. Pure Python, no simulator."""

from dasmr.robot.kinematics import (
    BodyTwist,
    SaturatedCommand,
    WheelCommands,
    forward_kinematics,
    inverse_kinematics,
    saturate,
    wheel_commands,
)
from dasmr.robot.params import RobotParams

__all__ = [
    "BodyTwist",
    "RobotParams",
    "SaturatedCommand",
    "WheelCommands",
    "forward_kinematics",
    "inverse_kinematics",
    "saturate",
    "wheel_commands",
]
