"""The Reeds-Shepp planner: valid, collision-free, goal-reaching paths; clean failures."""

import math

import numpy as np
import pytest
from ompl import base as ob

from dasmr.envs import DASMRGoalEnv, EnvConfig
from dasmr.evaluation.metrics import succeeded
from dasmr.evaluation.rollout import rollout
from dasmr.planning.reeds_shepp import PlannerConfig, plan, pose_is_valid
from dasmr.planning.tracker import PathTracker, split_at_cusps
from dasmr.robot.footprint import rectangle_circle_distance

C = EnvConfig()
# A generous wall-clock budget: BIT* returned after about 1.3 s (0.9 s of CPU) for these goals on
# a loaded 2-core machine, where 0.5 s found no path when the CI shared it with a training run
# (session 15).
FAST = PlannerConfig(time_budget_s=5.0)


def reeds_shepp_distance(start, goal_pose) -> float:
    space = ob.ReedsSheppStateSpace(C.robot.min_turning_radius_m)
    a, b = space.allocState(), space.allocState()
    for s, (x, y, yaw) in ((a, start), (b, goal_pose)):
        s.setX(x)
        s.setY(y)
        s.setYaw(yaw)
    return space.distance(a, b)


@pytest.mark.parametrize("goal", [(-1.0, 1.5), (1.5, 1.0), (-1.8, 0.9)])
def test_paths_are_feasible_and_reach_the_goal(goal):
    path = plan(C, (0.0, 0.0, 0.0), goal, FAST)
    assert path.solved, path.message
    assert np.allclose(path.poses[0], [0, 0, 0], atol=1e-9)
    assert math.hypot(*(path.poses[-1, :2] - goal)) <= C.distance_threshold_m + 1e-9
    spacing = np.hypot(*np.diff(path.poses[:, :2], axis=0).T)
    assert spacing.max() < 0.03  # densely sampled: every pose checked below
    for pose in path.poses:
        clearance = rectangle_circle_distance(
            C.robot, tuple(pose), C.scene.obstacle_xy_m, C.scene.obstacle_radius_m
        )
        assert clearance >= C.collision_margin_m - 1e-6
        assert pose_is_valid(C, tuple(pose))
    # Without the obstacle the shortest way to the path's final pose is the Reeds-Shepp distance,
    # itself at least the straight line.
    end = tuple(path.poses[-1])
    free = reeds_shepp_distance((0.0, 0.0, 0.0), end)
    assert path.length_m >= free - 1e-6
    assert free >= math.hypot(end[0], end[1]) - 1e-9
    assert spacing.sum() == pytest.approx(path.length_m, rel=1e-3)


def test_unreachable_goal_fails_cleanly():
    boxed = EnvConfig(goal_x_range_m=(-2, 2), goal_y_range_m=(0.8, 2.0))
    # A goal whose every pose within d_th would leave the workspace's footprint bounds.
    path = plan(boxed, (0.0, 0.0, 0.0), (3.95, 3.95), PlannerConfig(time_budget_s=0.3))
    assert not path.solved and math.isinf(path.length_m) and path.message


def test_invalid_start_fails_cleanly():
    path = plan(C, (0.0, 0.7, 0.0), (1.0, 1.5), FAST)
    assert not path.solved and "start" in path.message


def test_cusps_split_forward_and_reverse():
    path = plan(C, (0.0, 0.0, 0.0), (-1.0, 1.5), FAST)
    segments = split_at_cusps(path)
    assert sum(len(p) for p, _ in segments) >= len(path.poses)
    assert all(d in (-1, 1) for _, d in segments)


@pytest.mark.parametrize("goal", [(1.5, 1.0), (-1.8, 0.9)])
def test_tracker_reaches_easy_goals_in_the_env(goal):
    env = DASMRGoalEnv()
    episode = rollout(env, PathTracker(FAST), goal)
    env.close()
    assert succeeded(episode)
    assert not episode.collision.any()
