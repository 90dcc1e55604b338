import math

import numpy as np
import pytest

from dasmr.envs import DASMRGoalEnv, EnvConfig
from dasmr.envs.goals import goal_sequence, sample_goal, sample_goal_near_obstacle, validate_goal

C = EnvConfig()


def test_exclusion_radius_is_derived_from_the_config():
    assert C.goal_exclusion_radius_m == pytest.approx(0.2 + 0.05 + 0.3265 - 0.15)
    wider = EnvConfig(collision_margin_m=0.1)
    assert wider.goal_exclusion_radius_m == pytest.approx(C.goal_exclusion_radius_m + 0.05)


def test_sampled_goals_are_in_region_and_reachable():
    rng = np.random.default_rng(1)
    goals = np.array([sample_goal(C, rng) for _ in range(3000)])
    assert goals[:, 0].min() >= -2 and goals[:, 0].max() <= 2
    assert goals[:, 1].min() >= 0.8 and goals[:, 1].max() <= 2
    gaps = np.hypot(goals[:, 0], goals[:, 1] - 0.8)
    assert gaps.min() >= C.goal_exclusion_radius_m
    # Uniform: roughly a quarter of the goals in each x quarter.
    counts = np.histogram(goals[:, 0], bins=4, range=(-2, 2))[0]
    assert counts.min() > 600


def test_goal_sequence_is_what_a_seeded_env_meets():
    env = DASMRGoalEnv()
    try:
        expected = goal_sequence(C, 9527, 5)
        seen = [tuple(env.reset(seed=9527)[0]["desired_goal"])]
        seen += [tuple(env.reset()[0]["desired_goal"]) for _ in range(4)]
        assert np.allclose(seen, expected, atol=1e-6)
        assert goal_sequence(C, 9527, 5) == expected
        assert goal_sequence(C, 1, 5) != expected
    finally:
        env.close()


@pytest.mark.parametrize(
    ("goal", "message"),
    [((5.0, 0.0), "outside the workspace"), ((0.0, 1.0), "obstacle"), ((math.nan, 1.0), "finite")],
)
def test_invalid_goals_are_explained(goal, message):
    with pytest.raises(ValueError, match=message):
        validate_goal(C, goal)


def test_goals_near_the_obstacle_fill_the_band_beside_it_uniformly():
    rng = np.random.default_rng(2)
    goals = np.array([sample_goal_near_obstacle(C, rng, 0.6) for _ in range(3000)])
    gaps = np.hypot(goals[:, 0], goals[:, 1] - 0.8)
    assert gaps.min() >= C.goal_exclusion_radius_m and gaps.max() <= 0.6
    assert goals[:, 1].min() >= 0.8  # inside the goal region, which starts at the obstacle's y
    # Uniform over the half annulus: the share inside radius r grows with r^2 - r_min^2.
    r_min, r_mid = C.goal_exclusion_radius_m, 0.52
    inner = np.mean(gaps <= r_mid)
    assert inner == pytest.approx((r_mid**2 - r_min**2) / (0.6**2 - r_min**2), abs=0.03)
    # Both sides of the obstacle, in equal shares.
    assert np.mean(goals[:, 0] < 0) == pytest.approx(0.5, abs=0.03)


def test_a_radius_inside_the_exclusion_zone_is_refused_with_what_to_do():
    with pytest.raises(ValueError, match="choose a larger radius"):
        sample_goal_near_obstacle(C, np.random.default_rng(0), C.goal_exclusion_radius_m - 0.01)
