"""Goal sampling: uniform over the goal region (or its part beside the obstacle), skipping goals
no safe pose can reach."""

from __future__ import annotations

import math

import numpy as np
from gymnasium.utils import seeding

from dasmr.envs.config import EnvConfig


def goal_problem(config: EnvConfig, goal_xy: tuple[float, float]) -> str | None:
    """Why a goal cannot be used, or None when it is valid."""
    x, y = goal_xy
    if not (math.isfinite(x) and math.isfinite(y)):
        return f"goal {goal_xy} is not finite"
    if not config.scene.in_workspace(x, y):
        half = config.scene.half_size_m
        return f"goal {goal_xy} lies outside the workspace |x|, |y| <= {half} m"
    ox, oy = config.scene.obstacle_xy_m
    gap = math.hypot(x - ox, y - oy)
    if gap < config.goal_exclusion_radius_m:
        return (
            f"goal {goal_xy} is {gap:.3f} m from the obstacle centre: no collision-free pose "
            f"brings the robot within d_th of it (goals must be >= "
            f"{config.goal_exclusion_radius_m:.3f} m away)"
        )
    return None


def validate_goal(config: EnvConfig, goal_xy: tuple[float, float]) -> tuple[float, float]:
    """Return the goal as floats, or raise ValueError saying why it cannot be used."""
    goal = (float(goal_xy[0]), float(goal_xy[1]))
    problem = goal_problem(config, goal)
    if problem is not None:
        raise ValueError(problem)
    return goal


def sample_goal(config: EnvConfig, rng: np.random.Generator) -> tuple[float, float]:
    """Draw goals uniformly from the goal region until one is reachable."""
    for _ in range(10_000):
        x = float(rng.uniform(*config.goal_x_range_m))
        y = float(rng.uniform(*config.goal_y_range_m))
        if goal_problem(config, (x, y)) is None:
            return (x, y)
    raise ValueError(
        "no reachable goal found in 10,000 draws: the goal region lies inside the obstacle's "
        "exclusion zone; move the goal region"
    )


def sample_goal_near_obstacle(
    config: EnvConfig, rng: np.random.Generator, radius_m: float
) -> tuple[float, float]:
    """Draw a goal uniformly from the reachable goals of the goal region that lie within
    ``radius_m`` of the obstacle centre.

    Drawn from the part of the goal region inside the disc's bounding square, so that most draws
    land in the disc whatever the region's size; the result is uniform over the band all the same.
    """
    ox, oy = config.scene.obstacle_xy_m
    x0, x1 = max(config.goal_x_range_m[0], ox - radius_m), min(config.goal_x_range_m[1], ox + radius_m)
    y0, y1 = max(config.goal_y_range_m[0], oy - radius_m), min(config.goal_y_range_m[1], oy + radius_m)
    if x0 < x1 and y0 < y1:
        for _ in range(10_000):
            x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            if math.hypot(x - ox, y - oy) <= radius_m and goal_problem(config, (x, y)) is None:
                return (x, y)
    raise ValueError(
        f"no reachable goal of the goal region lies within {radius_m} m of the obstacle centre "
        f"(goals must be >= {config.goal_exclusion_radius_m:.3f} m from it): choose a larger radius"
    )


def goal_sequence(config: EnvConfig, seed: int, count: int) -> list[tuple[float, float]]:
    """The goals of the first ``count`` episodes of an env reset with ``seed`` and then unseeded.

    The env's random generator serves only goal sampling, so this sequence is the one a training
    run that seeds its env once (as SB3 does) meets, whatever the policy does.
    """
    rng, _ = seeding.np_random(seed)
    return [sample_goal(config, rng) for _ in range(count)]
