"""Configuration of the DASMR goal-reaching task (robot, scene, goals, reward, episode)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from dasmr.robot.footprint import rectangle_circle_distance
from dasmr.robot.params import RobotParams
from dasmr.sim.scene import SceneConfig
from dasmr.validation import require_positive

RewardType = Literal["sparse", "dense"]


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines the task; defaults are the paper's (Sections II-IV)."""

    robot: RobotParams = field(default_factory=RobotParams)
    """The robot's geometry, masses and actuator limits."""
    scene: SceneConfig = field(default_factory=SceneConfig)
    """Workspace, obstacle, start pose and physics rates."""
    goal_x_range_m: tuple[float, float] = (-2.0, 2.0)
    """Goals are drawn uniformly with x in this range [m]."""
    goal_y_range_m: tuple[float, float] = (0.8, 2.0)
    """Goals are drawn uniformly with y in this range [m]."""
    distance_threshold_m: float = 0.15
    """d_th: the goal is reached when the centre is this close to it [m]."""
    collision_margin_m: float = 0.05
    """A step is a collision when the robot is closer than this to the obstacle [m]."""
    reward_type: RewardType = "sparse"
    """"sparse": the paper's eq. (5). "dense": minus the distance to the goal [m], plus the same
    safety penalties (the standard-DRL baseline's reward)."""
    goal_reward: float = 1.0
    """Sparse reward while within d_th of the goal."""
    step_reward: float = -1.0
    """Sparse reward while farther than d_th from the goal."""
    collision_reward: float = -10.0
    """Reward of a collision step (replaces the goal term in the sparse reward)."""
    out_of_bounds_reward: float = -100.0
    """Reward of a step that ends outside the workspace (replaces every other term)."""
    max_episode_steps: int = 800
    """Episodes are truncated after this many control steps (800 at 40 Hz: 20 s)."""
    terminate_on_success: bool = True
    """End the episode (terminated=True) when the goal is reached; else drive on to the limit."""

    def __post_init__(self) -> None:
        require_positive(self, "distance_threshold_m", "collision_margin_m")
        if self.reward_type not in ("sparse", "dense"):
            raise ValueError(f"EnvConfig.reward_type must be 'sparse' or 'dense', got {self.reward_type!r}")
        if self.max_episode_steps <= 0:
            raise ValueError(f"EnvConfig.max_episode_steps must be positive, got {self.max_episode_steps}")
        half = self.scene.half_size_m
        for name in ("goal_x_range_m", "goal_y_range_m"):
            low, high = getattr(self, name)
            if not low <= high:
                raise ValueError(f"EnvConfig.{name} must be (low, high) with low <= high, got {(low, high)}")
            if low < -half or high > half:
                raise ValueError(
                    f"EnvConfig.{name} {(low, high)} leaves the {self.scene.workspace_size_m} m "
                    "workspace: shrink the goal region or enlarge scene.workspace_size_m"
                )
        start = (*self.scene.start_xy_m, self.scene.start_yaw_rad)
        clearance = rectangle_circle_distance(
            self.robot, start, self.scene.obstacle_xy_m, self.scene.obstacle_radius_m
        )
        if clearance < self.collision_margin_m:
            raise ValueError(
                f"the obstacle at {self.scene.obstacle_xy_m} covers the start pose (clearance "
                f"{clearance:.3f} m < margin {self.collision_margin_m} m): move the obstacle or "
                "the start"
            )

    @property
    def goal_exclusion_radius_m(self) -> float:
        """Goals closer than this to the obstacle centre cannot be reached safely [m].

        The centre can come no closer to the obstacle than obstacle radius + collision margin +
        the footprint's half-width (its narrowest side), and a goal counts as reached from d_th
        away: for the paper, 0.2 + 0.05 + 0.325 - 0.15 = 0.425 m.
        """
        half_width = min(abs(v) for v in self.robot.footprint_m[2:])
        return self.scene.obstacle_radius_m + self.collision_margin_m + half_width - self.distance_threshold_m
