"""PyBullet simulation of the robot and its scene."""

from dasmr.sim.scene import SceneConfig
from dasmr.sim.world import RobotState, World

__all__ = ["RobotState", "SceneConfig", "World"]
