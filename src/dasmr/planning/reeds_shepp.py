"""A Reeds-Shepp motion planner for the robot (OMPL), with its footprint and the safety margin.

The state space is OMPL's Reeds-Shepp space with the robot's minimum turning radius (R_min,
0.708 m for the RR100), so reversing is allowed and every edge is drivable by a car-like robot;
the double-Ackermann robot drives the same paths (its centre follows arcs of radius >= R_min).
States are valid when the footprint rectangle keeps the collision margin to the obstacle and lies
inside the workspace. The goal is a region on position only: any heading within d_th of the goal.
An asymptotically optimal planner (BIT* by default) runs to its time budget.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from dasmr.envs.config import EnvConfig
from dasmr.robot.footprint import footprint_polygon, rectangle_circle_distance

PLANNERS = ("BITstar", "RRTstar", "AORRTC")


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of the motion planner."""

    planner: str = "BITstar"
    """OMPL planner: BITstar, RRTstar or AORRTC (all asymptotically optimal)."""
    time_budget_s: float = 1.0
    """Planning time per goal [s]; the best path found by then is returned."""
    check_resolution_m: float = 0.02
    """Spacing of validity checks along edges and of the returned path's states [m]."""
    seed: int = 0
    """Seed of OMPL's random generator, taken once per process (see ``_seed_once``)."""
    turning_radius_factor: float = 1.0
    """Plan with this multiple of the robot's minimum turning radius (> 1 leaves a tracker
    room to catch up with its steering ramp; 1 gives the shortest feasible paths)."""

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise ValueError(f"PlannerConfig.planner must be one of {PLANNERS}, got {self.planner!r}")
        if not (self.time_budget_s > 0 and self.check_resolution_m > 0):
            raise ValueError("PlannerConfig.time_budget_s and check_resolution_m must be positive")
        if not self.turning_radius_factor >= 1.0:
            raise ValueError("PlannerConfig.turning_radius_factor must be at least 1")


@dataclass(frozen=True)
class PlannedPath:
    """The planner's answer for one goal."""

    solved: bool
    """True when a collision-free path reaches the goal region."""
    poses: np.ndarray
    """(N, 3) centre x, y [m] and heading [rad] along the path, about check_resolution_m apart."""
    directions: np.ndarray
    """(N,) +1 where the robot drives forward towards the next pose, -1 reversing."""
    length_m: float
    """Path length of the centre [m] (inf when unsolved)."""
    planning_time_s: float
    message: str
    """Why planning failed, or 'exact solution'."""


class _PositionGoal(ob.GoalSampleableRegion):
    """Any heading within ``threshold`` of (x, y)."""

    def __init__(
        self,
        si: ob.SpaceInformation,
        xy: tuple[float, float],
        threshold: float,
        rng: random.Random,
        valid: Callable[[ob.State], bool],
    ) -> None:
        super().__init__(si)
        self.xy = xy
        self.rng = rng
        self.valid = valid
        self.setThreshold(threshold)

    def distanceGoal(self, state: ob.State) -> float:  # noqa: N802  (OMPL's name)
        return math.hypot(state.getX() - self.xy[0], state.getY() - self.xy[1])

    def sampleGoal(self, state: ob.State) -> None:  # noqa: N802
        # Uniform in the d_th disc, any heading; a few redraws to offer the planner a valid one.
        for _ in range(20):
            r = self.getThreshold() * math.sqrt(self.rng.random())
            a = self.rng.uniform(-math.pi, math.pi)
            state.setX(self.xy[0] + r * math.cos(a))
            state.setY(self.xy[1] + r * math.sin(a))
            state.setYaw(self.rng.uniform(-math.pi, math.pi))
            if self.valid(state):
                return

    def maxSampleCount(self) -> int:  # noqa: N802
        # Finite on purpose: OMPL keeps drawing goal samples up to this count, and a huge count
        # stalls planning in the Python callbacks.
        return 200


def pose_is_valid(config: EnvConfig, pose: tuple[float, float, float]) -> bool:
    """Footprint keeps the collision margin to the obstacle and stays inside the workspace."""
    scene = config.scene
    clearance = rectangle_circle_distance(config.robot, pose, scene.obstacle_xy_m, scene.obstacle_radius_m)
    if clearance < config.collision_margin_m:
        return False
    corners = footprint_polygon(config.robot, *pose)
    return bool(np.all(np.abs(corners) <= scene.half_size_m))


def plan(
    config: EnvConfig,
    start: tuple[float, float, float],
    goal_xy: tuple[float, float],
    planner_config: PlannerConfig | None = None,
) -> PlannedPath:
    """Plan a near-shortest feasible path from ``start`` (x, y, yaw) to within d_th of the goal."""
    pc = planner_config or PlannerConfig()
    _seed_once(pc.seed)
    space = ob.ReedsSheppStateSpace(pc.turning_radius_factor * config.robot.min_turning_radius_m)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-config.scene.half_size_m)
    bounds.setHigh(config.scene.half_size_m)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    def valid(s: ob.State) -> bool:
        return pose_is_valid(config, (s.getX(), s.getY(), s.getYaw()))

    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(pc.check_resolution_m / space.getMaximumExtent())
    si.setup()
    t0 = time.perf_counter()
    if not pose_is_valid(config, start):
        return _failure("the start pose collides or leaves the workspace", t0)
    pdef = ob.ProblemDefinition(si)
    state = si.allocState()
    state.setX(start[0])
    state.setY(start[1])
    state.setYaw(start[2])
    pdef.addStartState(state)
    goal = _PositionGoal(si, goal_xy, config.distance_threshold_m, random.Random(pc.seed), valid)
    pdef.setGoal(goal)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = getattr(og, pc.planner)(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    planner.solve(pc.time_budget_s)
    if not pdef.hasExactSolution():
        return _failure("no collision-free path to the goal region found within the budget", t0)
    path = pdef.getSolutionPath()
    length = path.length()
    path.interpolate(max(2, math.ceil(length / pc.check_resolution_m) + 1))
    poses = np.array(
        [
            [path.getState(i).getX(), path.getState(i).getY(), path.getState(i).getYaw()]
            for i in range(path.getStateCount())
        ]
    )
    steps = np.diff(poses[:, :2], axis=0)
    heading = np.column_stack([np.cos(poses[:-1, 2]), np.sin(poses[:-1, 2])])
    forward = np.where(np.einsum("ij,ij->i", steps, heading) >= 0, 1, -1)
    directions = np.append(forward, forward[-1] if len(forward) else 1)
    return PlannedPath(True, poses, directions, float(length), time.perf_counter() - t0, "exact solution")


_seeded: list[int] = []


def _seed_once(seed: int) -> None:
    """OMPL's generator takes a seed only before its first use in a process: later calls keep it.

    Planning to a time budget is not repeatable anyway (how far a planner gets depends on the
    machine), so the seed only makes a process's first plans repeatable on one machine.
    """
    ou.setLogLevel(ou.LOG_ERROR)
    if not _seeded:
        ou.RNG.setSeed(seed + 1)  # OMPL refuses seed 0
        _seeded.append(seed)


def _failure(message: str, t0: float) -> PlannedPath:
    return PlannedPath(
        False, np.zeros((0, 3)), np.zeros(0, dtype=int), math.inf, time.perf_counter() - t0, message
    )
