"""DASMRGoalEnv: API conformance, observation, reward consistency, episode ends, bad input."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from dasmr.envs import OBSERVATION_LABELS, DASMRGoalEnv, EnvConfig
from dasmr.sim import SceneConfig
from tests.conftest import action_for


def test_gymnasium_and_sb3_checkers_pass():
    env = gym.make("DASMR-v0")
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env, warn=True)
    env.close()


def test_spaces_and_observation_layout(env):
    assert env.action_space.shape == (2,)
    assert env.observation_space["observation"].shape == (16,)
    assert len(OBSERVATION_LABELS) == 16
    obs, info = env.reset(seed=3)
    o = obs["observation"]
    assert o.dtype == np.float32
    assert o[0:2].tolist() == [0.0, 0.0] or np.abs(o[0:2]).max() < 1e-3
    assert np.array_equal(o[2:4], obs["desired_goal"])
    assert np.array_equal(o[0:2], obs["achieved_goal"])
    assert o[14:16].tolist() == pytest.approx([0.0, 0.8])
    assert abs(o[4]) < 1e-3 and np.abs(o[5:14]).max() < 1e-2
    for key in ("is_success", "collision", "out_of_bounds", "distance", "obstacle_distance", "path_length"):
        assert key in info


def test_observation_signs_on_a_left_turn(open_field_env):
    env = open_field_env
    env.reset(options={"goal": (2.0, 2.0)})
    for _ in range(80):
        obs, _, _, _, info = env.step(action_for(env, 0.4, 0.4))
    o = obs["observation"]
    assert o[5] > 0 and o[6] > 0  # wheels roll forward
    assert o[6] > o[5]  # the right (outer) wheel spins faster
    assert o[7] > o[8] > 0  # left turn: both angles positive, inner larger
    assert o[13] > 0  # counter-clockwise yaw rate
    assert o[4] > 0 and o[1] > 0  # heading and position turned left
    assert info["path_length"] == pytest.approx(0.4 * (80 / 40 - 0.35), rel=0.15)


def test_step_reward_equals_compute_reward_single_and_batched(env):
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    ags, dgs, infos, rewards = [], [], [], []
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        assert len(terms) == 3 and sum(terms) == reward
        single = env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        assert float(single) == reward
        ags.append(obs["achieved_goal"])
        dgs.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(reward)
        if terminated or truncated:
            env.reset()
    batch = env.unwrapped.compute_reward(np.array(ags), np.array(dgs), np.array(infos))
    assert batch.tolist() == rewards


def test_reaching_the_goal_terminates_with_success(open_field_env):
    env = open_field_env
    env.reset(options={"goal": (1.5, 0.0)})
    for step in range(400):  # noqa: B007  (read after the loop)
        _obs, reward, terminated, truncated, info = env.step(action_for(env, 0.5, 0.0))
        if terminated:
            break
    assert terminated and not truncated
    assert reward == 1.0 and info["is_success"] and info["distance"] <= 0.15
    assert step < 200


def test_success_termination_is_a_switch():
    env = DASMRGoalEnv(EnvConfig(scene=SceneConfig(obstacle_xy_m=(3.5, -3.5)), terminate_on_success=False))
    env.reset(options={"goal": (1.5, 0.0)})
    rewards = [env.step(action_for(env, 0.5, 0.0))[1] for _ in range(200)]
    assert 1.0 in rewards and rewards[-1] == -1.0  # reached, drove through, no end
    env.close()


def test_collision_penalised_and_spoils_success():
    # Obstacle straight ahead; the goal just behind it.
    env = DASMRGoalEnv(EnvConfig(scene=SceneConfig(obstacle_xy_m=(1.2, 0.0)), goal_x_range_m=(-2, 2)))
    env.reset(options={"goal": (1.9, 0.0)})
    collided_reward = None
    for _ in range(200):
        _, reward, _terminated, _truncated, info = env.step(action_for(env, 0.5, 0.0))
        if info["collision"]:
            collided_reward = reward
            assert info["obstacle_distance"] < 0.05
            assert not info["is_success"]
            break
    assert collided_reward == -10.0
    env.close()


def test_leaving_the_workspace_truncates_with_minus_100():
    config = EnvConfig(
        scene=SceneConfig(workspace_size_m=4.0, obstacle_xy_m=(1.0, 1.5)),
        goal_x_range_m=(-1.5, 1.5),
        goal_y_range_m=(0.5, 1.8),
    )
    env = DASMRGoalEnv(config)
    env.reset(options={"goal": (-1.5, 1.0)})
    for _ in range(400):
        _, reward, terminated, truncated, info = env.step(action_for(env, 0.6, 0.0))
        if truncated:
            break
    assert truncated and not terminated
    assert reward == -100.0 and info["out_of_bounds"] and not info["is_success"]
    env.close()


def test_time_limit_truncates_at_800_steps(env):
    env.reset(seed=0)
    zero = np.zeros(2, dtype=np.float32)
    for step in range(1, 801):  # noqa: B007  (read after the loop)
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated
        if truncated:
            break
    assert step == 800


def test_bad_actions(env):
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.inf, 0.0]))


def test_out_of_range_actions_are_clipped():
    a, b = DASMRGoalEnv(), DASMRGoalEnv()
    a.reset(seed=4)
    b.reset(seed=4)
    for _ in range(30):
        oa = a.step(np.array([5.0, -3.0]))[0]["observation"]
        ob = b.step(np.array([1.0, -1.0]))[0]["observation"]
    assert np.array_equal(oa, ob)
    a.close()
    b.close()


def test_reset_with_goal_option(env):
    obs, _ = env.reset(options={"goal": (1.0, 1.5)})
    assert obs["desired_goal"].tolist() == pytest.approx([1.0, 1.5])
    with pytest.raises(ValueError, match="obstacle"):
        env.reset(options={"goal": (0.0, 1.0)})
    with pytest.raises(ValueError, match="workspace"):
        env.reset(options={"goal": (9.0, 1.0)})


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"distance_threshold_m": -0.1}, "distance_threshold_m"),
        ({"goal_x_range_m": (-5.0, 2.0)}, "goal_x_range_m"),
        ({"goal_y_range_m": (2.0, 0.8)}, "low <= high"),
        ({"scene": SceneConfig(obstacle_xy_m=(0.0, 0.3))}, "covers the start"),
        ({"reward_type": "shaped"}, "reward_type"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
    ],
)
def test_invalid_configs_fail_at_construction(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EnvConfig(**kwargs)


def test_invalid_scene_fails():
    with pytest.raises(ValueError, match="workspace_size_m"):
        SceneConfig(workspace_size_m=-8.0)


def test_seeded_runs_are_bit_identical_interleaved_and_after_many_resets():
    a, b = DASMRGoalEnv(), DASMRGoalEnv()
    rng = np.random.default_rng(7)
    actions = rng.uniform(-1, 1, (12, 60, 2))
    trajectories = {id(a): [], id(b): []}
    for env in (a, b):
        env.reset(seed=11)
    for episode in actions:
        for action in episode:  # interleaved stepping of two envs in one process
            for env in (a, b):
                trajectories[id(env)].append(env.step(action)[0]["observation"].copy())
        for env in (a, b):
            env.reset()
    assert np.array_equal(np.array(trajectories[id(a)]), np.array(trajectories[id(b)]))
    fresh = DASMRGoalEnv()
    fresh.reset(seed=11)
    for _ in range(11):  # reach the 12th episode's goal the same way
        fresh.reset()
    last = [fresh.step(action)[0]["observation"].copy() for action in actions[-1]]
    assert np.array_equal(np.array(last), np.array(trajectories[id(a)][-60:]))
    for env in (a, b, fresh):
        env.close()


def _rss_kib() -> int:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * 4


def test_memory_flat_over_500_resets(env):
    env.reset(seed=0)
    for _ in range(50):
        env.reset()
        env.step(np.ones(2, dtype=np.float32))
    before = _rss_kib()
    for _ in range(500):
        env.reset()
        env.step(np.ones(2, dtype=np.float32))
    assert _rss_kib() - before < 2048  # less than 2 MiB over 500 resets


def test_rgb_array_render():
    env = gym.make("DASMR-v0", render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (480, 480, 3) and image.std() > 5
    env.close()
    with pytest.raises(ValueError, match="render_mode"):
        DASMRGoalEnv(render_mode="video")
