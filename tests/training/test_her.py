"""HER relabelling on the real env keeps the safety penalties when copy_info_dict is on."""

import pickle

import numpy as np
import pytest
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from dasmr.envs import DASMRGoalEnv, EnvConfig
from dasmr.sim import SceneConfig
from dasmr.training.her_buffer import RewardFlags, RewardFlagStore, SafetyHerReplayBuffer
from tests.conftest import action_for

# A small workspace with the obstacle ahead-left: one scripted episode grazes the obstacle,
# the other leaves the workspace.
CONFIG = EnvConfig(
    scene=SceneConfig(workspace_size_m=5.0, obstacle_xy_m=(1.3, 0.35)),
    goal_x_range_m=(-2.0, 2.0),
    goal_y_range_m=(-2.0, 2.0),
    max_episode_steps=200,
    terminate_on_success=False,
)


def fill_buffer(copy_info_dict: bool) -> tuple[SafetyHerReplayBuffer, list[dict]]:
    venv = DummyVecEnv([lambda: Monitor(DASMRGoalEnv(CONFIG))])
    buffer = SafetyHerReplayBuffer(
        10_000,
        venv.observation_space,
        venv.action_space,
        env=venv,
        n_sampled_goal=16,
        goal_selection_strategy="future",
        copy_info_dict=copy_info_dict,
    )
    env = venv.envs[0].unwrapped
    infos_seen = []
    for v in (0.5, -0.66):  # forward into the obstacle, then backwards out of the workspace
        obs = venv.reset()
        for _ in range(200):
            action = action_for(env, v, 0.0)[None]
            next_obs, reward, done, infos = venv.step(action)
            real_next = infos[0]["terminal_observation"] if done[0] else next_obs
            real_next = {k: np.asarray(x)[None] if np.ndim(x) == 1 else x for k, x in real_next.items()}
            buffer.add(obs, real_next, action, reward, done, infos)
            infos_seen.append(infos[0])
            obs = next_obs
            if done[0]:
                break
    return buffer, infos_seen


def test_relabelled_transitions_keep_collision_and_out_of_bounds_penalties():
    buffer, infos = fill_buffer(copy_info_dict=True)
    flags = [(i["collision"], i["out_of_bounds"]) for i in infos]
    assert any(c for c, _ in flags) and any(o for _, o in flags), "scripted episodes must hit both"
    n = buffer.size()
    indices = np.repeat(np.arange(n), 8)
    samples = buffer._get_virtual_samples(indices, np.zeros_like(indices))
    rewards = samples.rewards.numpy().ravel()
    env = buffer.env.envs[0].unwrapped
    stored = buffer.infos[indices, 0]
    assert stored.dtype.names == ("collision", "out_of_bounds")  # the lean copy: two flags
    assert [(i["collision"], i["out_of_bounds"]) for i in buffer.infos[:n, 0]] == flags
    for k, (reward, info) in enumerate(zip(rewards, stored, strict=True)):
        if info["out_of_bounds"]:
            assert reward == -100.0
        elif info["collision"]:
            assert reward == -10.0
        expected = env.compute_reward(
            samples.next_observations["achieved_goal"][k].numpy(),
            samples.observations["desired_goal"][k].numpy(),
            info,
        )
        assert reward == pytest.approx(float(expected))
    # Relabelling really happened: many goals differ from the episodes' original goals.
    original = np.array([i for i in buffer.next_observations["desired_goal"][indices, 0]])
    assert (np.abs(samples.observations["desired_goal"].numpy() - original).max(axis=1) > 1e-6).mean() > 0.5


def test_without_copied_infos_the_penalties_are_lost():
    buffer, infos = fill_buffer(copy_info_dict=False)
    assert any(i["collision"] for i in infos)
    indices = np.arange(buffer.size())
    assert all(i == {} for i in buffer.infos[indices, 0])  # nothing stored
    samples = buffer._get_virtual_samples(indices, np.zeros_like(indices))
    assert set(np.unique(samples.rewards.numpy())) <= {-1.0, 1.0}


def test_goal_inside_the_state_is_relabelled_too():
    buffer, _ = fill_buffer(copy_info_dict=True)
    indices = np.arange(buffer.size())
    samples = buffer._get_virtual_samples(indices, np.zeros_like(indices))
    for obs in (samples.observations, samples.next_observations):
        assert np.array_equal(obs["observation"][:, 2:4].numpy(), obs["desired_goal"].numpy())
    buffer.goal_in_observation = None
    plain = buffer._get_virtual_samples(indices, np.zeros_like(indices))
    state_goal = plain.observations["observation"][:, 2:4].numpy()
    assert not np.array_equal(state_goal, plain.observations["desired_goal"].numpy())


def test_relabelled_successes_end_the_transition_when_asked():
    buffer, _ = fill_buffer(copy_info_dict=True)
    indices = np.repeat(np.arange(buffer.size()), 4)
    env_indices = np.zeros_like(indices)
    threshold = CONFIG.distance_threshold_m
    buffer.success_threshold_m = None
    rng_state = np.random.get_state()
    plain = buffer._get_virtual_samples(indices, env_indices)
    np.random.set_state(rng_state)  # same relabelled goals for both calls
    buffer.success_threshold_m = threshold
    ended = buffer._get_virtual_samples(indices, env_indices)
    goals = ended.observations["desired_goal"].numpy()
    assert np.array_equal(plain.observations["desired_goal"].numpy(), goals)
    distance = np.linalg.norm(
        ended.next_observations["achieved_goal"].numpy() - ended.observations["desired_goal"].numpy(), axis=1
    )
    reached = distance <= threshold
    assert 0 < reached.sum() < len(reached), "the scripted episodes must give both kinds"
    dones = ended.dones.numpy().ravel()
    assert np.all(dones[reached] == 1.0)
    np.testing.assert_array_equal(dones[~reached], plain.dones.numpy().ravel()[~reached])
    assert plain.dones.numpy().ravel()[reached].min() == 0.0  # SB3 alone would bootstrap on


def test_a_buffer_pickled_before_the_options_existed_still_samples():
    buffer, _ = fill_buffer(copy_info_dict=True)
    indices = np.arange(buffer.size())
    rng_state = np.random.get_state()
    current = buffer._get_virtual_samples(indices, np.zeros_like(indices))
    del buffer.success_threshold_m  # as in a checkpoint from before the option
    # Before session 12 the infos were SB3's object array, holding one RewardFlags per transition.
    store = buffer.infos
    buffer.infos = np.array(
        [[RewardFlags(zip(i.dtype.names, map(bool, i), strict=True))] for i in store.flags[:, 0]]
    )
    old = pickle.loads(pickle.dumps(buffer))
    old.set_env(buffer.env)  # as model.load_replay_buffer does
    assert isinstance(old.infos, RewardFlagStore)
    np.testing.assert_array_equal(old.infos.flags, store.flags)
    np.random.set_state(rng_state)
    samples = old._get_virtual_samples(indices, np.zeros_like(indices))
    assert samples.dones.shape[0] == len(indices)
    np.testing.assert_array_equal(samples.rewards.numpy(), current.rewards.numpy())
