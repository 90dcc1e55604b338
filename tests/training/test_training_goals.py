"""Training goals beside the obstacle: the wrapper's draws, its start, its seeding, and a run."""

from dataclasses import replace

import numpy as np
import pytest

from dasmr.envs import DASMRGoalEnv, EnvConfig
from dasmr.envs.goals import goal_sequence
from dasmr.training.config import apply_overrides
from dasmr.training.presets import smoke
from dasmr.training.train import build_model, make_env
from dasmr.training.training_goals import NearObstacleGoals, near_obstacle_goals

C = EnvConfig()


def _gap(goal) -> float:
    return float(np.hypot(goal[0] - C.scene.obstacle_xy_m[0], goal[1] - C.scene.obstacle_xy_m[1]))


def _wrapped(share: float, start_step: int = 0, seed: int = 0) -> NearObstacleGoals:
    return NearObstacleGoals(
        DASMRGoalEnv(C), C, share=share, radius_m=0.6, start_step=start_step, rng=np.random.default_rng(seed)
    )


def test_a_share_of_the_episodes_get_a_goal_beside_the_obstacle_and_the_rest_the_envs_own():
    env = _wrapped(share=0.5)
    try:
        goals = [env.reset(seed=11)[0]["desired_goal"]] + [env.reset()[0]["desired_goal"] for _ in range(59)]
        expected, given = goal_sequence(C, 11, 60), []
        for goal in goals:  # the env's uniform sequence in order, none of it skipped, ...
            if np.allclose(goal, expected[0], atol=1e-6):
                expected.pop(0)
            else:  # ... and the wrapper's goals between its goals
                given.append(goal)
        assert len(given) == env.near_obstacle_episodes
        assert 15 <= len(given) <= 45  # about half of 60
        gaps = [_gap(g) for g in given]
        assert min(gaps) >= C.goal_exclusion_radius_m and max(gaps) <= 0.6
    finally:
        env.close()


def test_nothing_is_drawn_before_the_start_step_and_a_named_goal_is_kept():
    env = _wrapped(share=1.0, start_step=5)
    try:
        state = env.rng.bit_generator.state
        env.reset(seed=3)
        assert env.near_obstacle_episodes == 0 and env.rng.bit_generator.state == state  # not drawn
        for _ in range(5):
            env.step(np.zeros(2, dtype=np.float32))
        assert env.num_timesteps == 5
        obs, _ = env.reset()
        assert env.near_obstacle_episodes == 1 and _gap(obs["desired_goal"]) <= 0.6
        obs, _ = env.reset(options={"goal": (1.5, 1.9)})  # evaluation-style reset: left as it is
        assert np.allclose(obs["desired_goal"], (1.5, 1.9)) and env.near_obstacle_episodes == 1
    finally:
        env.close()


def test_a_resumed_run_counts_from_its_step_and_reseeds_from_it():
    config = apply_overrides(
        smoke(),
        ["training_goals.near_obstacle_share=0.5", "training_goals.near_obstacle_start_fraction=0.5"],
    )
    fresh, resumed = (
        near_obstacle_goals(DASMRGoalEnv(C), config, 0),
        near_obstacle_goals(DASMRGoalEnv(C), config, 400),
    )
    again = near_obstacle_goals(DASMRGoalEnv(C), config, 400)
    try:
        assert (fresh.num_timesteps, resumed.num_timesteps) == (0, 400)
        assert fresh.start_step == resumed.start_step == 300  # half of smoke's 600 steps
        draws = [w.rng.random(4).tolist() for w in (fresh, resumed, again)]
        assert draws[1] == draws[2] != draws[0]  # one stream per resume step, repeatable
    finally:
        for w in (fresh, resumed, again):
            w.close()


@pytest.mark.parametrize("share", [0.0, 1.0])
def test_training_stores_the_goals_it_was_given(tmp_path, share):
    base = apply_overrides(smoke(), [f"training_goals.near_obstacle_share={share}"])
    config = replace(base, algo=replace(base.algo, total_timesteps=400))
    model = build_model(config, make_env(config), tmp_path / "tb")
    model.learn(total_timesteps=400)
    stored = model.replay_buffer.observations["desired_goal"][: model.replay_buffer.pos, 0]
    gaps = np.hypot(stored[:, 0] - C.scene.obstacle_xy_m[0], stored[:, 1] - C.scene.obstacle_xy_m[1])
    if share == 1.0:
        assert gaps.max() <= 0.6 + 1e-5  # every real transition's goal lies beside the obstacle
    else:
        assert np.mean(gaps > 0.6) > 0.5  # the paper's uniform goals: mostly far from it
