"""A path tracker that drives a planned Reeds-Shepp path in the env through its action interface.

At each reset it plans from the robot's pose to the episode's goal (:func:`plan`), splits the path
at its cusps into forward and reverse segments, and then follows one segment at a time with a
pure-pursuit law: the arc tangent to the robot's heading through a look-ahead point on the
segment has curvature kappa = 2 y / (x^2 + y^2) (the point in the robot frame), whichever way the
robot drives. The speed ramps down towards each cusp and the goal; at a cusp the tracker switches
to the next segment, and the env's ramps bring the robot to a stop and reverse it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.planning.reeds_shepp import PlannedPath, PlannerConfig, plan


@dataclass(frozen=True)
class TrackerConfig:
    """Gains and limits of the path tracker."""

    lookahead_m: float = 0.3
    """Pure-pursuit look-ahead along the segment [m]."""
    cruise_speed_m_s: float = 0.5
    """Speed away from cusps and the goal [m/s]."""
    min_speed_m_s: float = 0.08
    """Speed floor while a segment is not finished [m/s]."""
    braking_m_s2: float = 0.8
    """Deceleration the speed profile plans with before cusps and the goal [m/s^2]."""
    switch_distance_m: float = 0.04
    """A segment is done when the robot is this close to its end [m]."""
    max_replans: int = 3
    """Replans allowed per episode when the plan ends and the goal is not reached."""


TRACKING_PLANNER = PlannerConfig(turning_radius_factor=1.2)
"""Plans for tracking keep 20 % off the tightest turn: the steering ramp (full lock in 1.1 s) makes
the robot lag a minimum-radius arc and miss goals beside it."""


class PathTracker:
    """Plans per episode and tracks the plan; usable wherever a policy is (``predict``)."""

    def __init__(self, planner: PlannerConfig | None = None, tracker: TrackerConfig | None = None):
        self.planner_config = planner or TRACKING_PLANNER
        self.config = tracker or TrackerConfig()
        self.path: PlannedPath | None = None
        """The plan being tracked (after a replan, the newest)."""
        self.initial_path: PlannedPath | None = None
        """The episode's first plan, from the start pose."""
        self._segments: list[tuple[np.ndarray, int]] = []
        self._segment = 0
        self._v_max = 1.0
        self._omega_max = 1.0
        self._env: DASMRGoalEnv | None = None
        self.replans = 0

    def reset(self, env: DASMRGoalEnv) -> None:
        """Plan from the robot's current pose to the env's goal."""
        if env.goal is None:
            raise RuntimeError("reset the env before the tracker")
        self._env = env
        self.replans = 0
        self._v_max = env.config.robot.max_speed_m_s
        self._omega_max = env.config.robot.max_yaw_rate_rad_s
        self._plan_from_here()
        self.initial_path = self.path

    def _plan_from_here(self) -> None:
        env = self._env
        assert env is not None and env.goal is not None
        state = env.world.state()
        self.path = plan(env.config, (state.x_m, state.y_m, state.yaw_rad), env.goal, self.planner_config)
        self._segments = split_at_cusps(self.path) if self.path.solved else []
        self._segment = 0

    def predict(
        self, observation: dict[str, np.ndarray], deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        """The normalised action (v, omega) that follows the plan from this observation."""
        if not self._segments:
            return np.zeros(2, dtype=np.float32), None  # no plan: stand still (a failure)
        o = observation["observation"].astype(np.float64)
        x, y, yaw = o[0], o[1], o[4]
        points, direction = self._segments[self._segment]
        nearest = int(np.argmin(np.hypot(points[:, 0] - x, points[:, 1] - y)))
        remaining = _arc_length(points[nearest:])
        last = self._segment == len(self._segments) - 1
        finished = remaining < self.config.switch_distance_m or nearest == len(points) - 1
        if finished and not last:
            self._segment += 1
            return self.predict(observation, deterministic)
        if finished and self.replans < self.config.max_replans:
            # The plan is used up but the goal was missed (tracking error): plan again from here.
            self.replans += 1
            self._plan_from_here()
            return self.predict(observation, deterministic)
        target = _point_ahead(points, nearest, self.config.lookahead_m)
        dx, dy = target[0] - x, target[1] - y
        lx = math.cos(yaw) * dx + math.sin(yaw) * dy
        ly = -math.sin(yaw) * dx + math.cos(yaw) * dy
        kappa = 2.0 * ly / max(lx * lx + ly * ly, 1e-6)
        to_stop = remaining if not last else math.hypot(*(points[-1, :2] - (x, y)))
        speed = min(self.config.cruise_speed_m_s, math.sqrt(2.0 * self.config.braking_m_s2 * to_stop))
        v = direction * max(speed, self.config.min_speed_m_s)
        action = np.array([v / self._v_max, kappa * v / self._omega_max], dtype=np.float32)
        return np.clip(action, -1.0, 1.0), None


def split_at_cusps(path: PlannedPath) -> list[tuple[np.ndarray, int]]:
    """The path's forward and reverse stretches, each as (poses, +1 or -1)."""
    segments = []
    start = 0
    d = path.directions
    for i in range(1, len(d)):
        if d[i] != d[i - 1]:
            segments.append((path.poses[start : i + 1], int(d[start])))
            start = i
    segments.append((path.poses[start:], int(d[start])))
    return [s for s in segments if len(s[0]) >= 2]


def _arc_length(points: np.ndarray) -> float:
    return float(np.hypot(*np.diff(points[:, :2], axis=0).T).sum()) if len(points) > 1 else 0.0


def _point_ahead(points: np.ndarray, start: int, distance: float) -> np.ndarray:
    """The path point about ``distance`` along the path from index ``start`` (or the end)."""
    steps = np.hypot(*np.diff(points[start:, :2], axis=0).T)
    reach = np.cumsum(steps)
    index = int(np.searchsorted(reach, distance))
    return points[min(start + index + 1, len(points) - 1), :2]
