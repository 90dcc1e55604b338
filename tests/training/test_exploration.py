"""The numpy exploration sampler: the same squashed Gaussian as SBX's actor, kept current."""

from dataclasses import replace

import numpy as np
import pytest
from colorednoise import powerlaw_psd_gaussian
from stable_baselines3.common.save_util import load_from_zip_file

from dasmr.training.config import RunConfig
from dasmr.training.exploration import gaussian_actor
from dasmr.training.presets import smoke
from dasmr.training.train import build_model, make_env


def _model(tmp_path, algorithm: str = "crossq", **algo_changes):
    base = smoke()
    config: RunConfig = replace(base, algo=replace(base.algo, algorithm=algorithm, **algo_changes))
    model = build_model(config, make_env(config), tmp_path / "tb")
    # Past learning_starts, so the actor and its BatchRenorm statistics have moved from their init.
    model.learn(total_timesteps=config.algo.learning_starts + 100)
    return model


def _observations(model, n: int, seed: int = 0) -> dict[str, np.ndarray]:
    space = model.observation_space
    space.seed(seed)
    rows = [space.sample() for _ in range(n)]
    return {k: np.stack([r[k] for r in rows]) for k in space.spaces}


def _sbx_distribution(model, obs):
    flat, _ = model.policy.prepare_obs(obs)
    state = model.policy.actor_state
    if hasattr(state, "batch_stats"):  # CrossQ's actor, applied as SBX's sampler applies it
        dist = state.apply_fn({"params": state.params, "batch_stats": state.batch_stats}, flat, train=False)
    else:  # SAC's holds its "params" collection itself
        dist = state.apply_fn(state.params, flat)
    dist = dist.distribution
    return np.asarray(dist.loc), np.asarray(dist.stddev())


@pytest.mark.parametrize("algorithm", ["crossq", "sac"])
def test_numpy_actor_has_sbx_mean_and_spread(tmp_path, algorithm):
    model = _model(tmp_path, algorithm)
    obs = _observations(model, 256)
    mean, std = gaussian_actor(model).distribution(obs)
    sbx_mean, sbx_std = _sbx_distribution(model, obs)
    np.testing.assert_allclose(mean, sbx_mean, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(std, sbx_std, rtol=1e-5, atol=1e-5)


def test_samples_follow_the_actor_distribution(tmp_path):
    model = _model(tmp_path)
    one = {k: v[0] for k, v in _observations(model, 1, seed=4).items()}
    ours = np.array([model.predict(one, deterministic=False)[0] for _ in range(3000)])
    model.numpy_exploration = False
    theirs = np.array([model.predict(one, deterministic=False)[0] for _ in range(3000)])
    assert ours.shape == theirs.shape == (3000, 2)
    assert np.all(ours >= model.action_space.low) and np.all(ours <= model.action_space.high)
    # Same distribution: means and spreads of the two samplers agree to a few standard errors.
    spread = theirs.std(axis=0)
    np.testing.assert_allclose(ours.mean(axis=0), theirs.mean(axis=0), atol=float(4 * spread.max() / 30))
    np.testing.assert_allclose(ours.std(axis=0), spread, rtol=0.1, atol=1e-3)


def test_the_copy_is_rebuilt_after_every_update(tmp_path):
    model = _model(tmp_path)
    obs = _observations(model, 64, seed=1)
    model.predict({k: v[0] for k, v in obs.items()}, deterministic=False)
    before = model._current_numpy_actor().distribution(obs)[0]
    model.learn(total_timesteps=50, reset_num_timesteps=False)
    after = model._current_numpy_actor().distribution(obs)[0]
    assert not np.allclose(before, after), "the updates should have moved the actor"
    np.testing.assert_allclose(after, _sbx_distribution(model, obs)[0], rtol=1e-5, atol=1e-5)


def test_sbx_sampler_when_switched_off_or_noise_is_held(tmp_path):
    off = _model(tmp_path / "off", numpy_exploration=False)
    held = _model(tmp_path / "held", exploration_hold_steps=4, train_freq=4, gradient_steps=4)
    for model in (off, held):
        model.predict({k: v[0] for k, v in _observations(model, 1).items()}, deterministic=False)
        assert getattr(model, "_numpy_actor", None) is None


def test_saved_model_holds_no_numpy_copy(tmp_path):
    model = _model(tmp_path)
    model.predict({k: v[0] for k, v in _observations(model, 1).items()}, deterministic=False)
    assert model._numpy_actor is not None
    model.save(tmp_path / "model.zip")
    data, _, _ = load_from_zip_file(tmp_path / "model.zip")
    assert data["numpy_exploration"] is True
    assert not {"_numpy_actor", "_numpy_actor_source", "_numpy_rng"} & set(data)


def _greedy_flags(model, one, episodes: int) -> list[bool]:
    """For each episode number, whether all of three training actions were the deterministic one
    (a greedy episode) or all differed from it (a sampled one); fails on a mixed episode."""
    flags = []
    for episode in range(episodes):
        model._episode_num = episode  # what SB3's rollout loop counts finished episodes in
        mode = model.predict(one, deterministic=True)[0]
        close = [np.allclose(model.predict(one, deterministic=False)[0], mode, atol=1e-5) for _ in range(3)]
        assert len(set(close)) == 1, f"episode {episode} mixed greedy and sampled actions"
        flags.append(close[0])
    return flags


@pytest.mark.parametrize("numpy_exploration", [True, False])
def test_greedy_episodes_act_deterministically_at_the_drawn_share(tmp_path, numpy_exploration):
    model = _model(tmp_path, numpy_exploration=numpy_exploration)
    one = {k: v[0] for k, v in _observations(model, 1, seed=2).items()}
    assert not any(_greedy_flags(model, one, 30)), "share 0 must sample every episode"
    model.greedy_episode_share = 0.3
    flags = _greedy_flags(model, one, 300)
    assert 0.2 < np.mean(flags) < 0.4, np.mean(flags)  # 0.3 ± 4 binomial standard errors
    model.set_random_seed(7)  # a resume's reseeding: the draws repeat for the same seed
    first = _greedy_flags(model, one, 40)
    model.set_random_seed(7)
    assert _greedy_flags(model, one, 40) == first


def test_greedy_episodes_begin_at_the_start_step(tmp_path):
    """Episodes begun before greedy_episode_start_step sample throughout, spending no draw, so
    the first episodes from the start step on are drawn as a run's first episodes would be."""
    model = _model(tmp_path)
    one = {k: v[0] for k, v in _observations(model, 1, seed=4).items()}
    model.greedy_episode_share = 0.5
    model.set_random_seed(3)
    from_the_start = _greedy_flags(model, one, 40)
    assert any(from_the_start)
    model.set_random_seed(3)
    model.greedy_episode_start_step = model.num_timesteps + 1
    assert not any(_greedy_flags(model, one, 40)), "no greedy episode before the start step"
    model.num_timesteps = model.greedy_episode_start_step  # episode 0 again: a new draw
    assert _greedy_flags(model, one, 40) == from_the_start


def test_a_saved_model_samples_every_episode_when_loaded(tmp_path):
    """The greedy share is training's (train() sets it from the config): saved, it would make a
    loaded model's sampled actions, outside SB3's rollout loop (which counts the episodes, so one
    draw would hold for all of them), greedy throughout or never."""
    model = _model(tmp_path)
    model.greedy_episode_share = 0.5
    one = {k: v[0] for k, v in _observations(model, 1, seed=3).items()}
    assert any(_greedy_flags(model, one, 20))
    model.save(tmp_path / "model.zip")
    data, _, _ = load_from_zip_file(tmp_path / "model.zip")
    unsaved = {"greedy_episode_share", "greedy_episode_start_step", "_greedy_rng", "_greedy_episode"}
    assert not unsaved & set(data)
    loaded = type(model).load(tmp_path / "model.zip", env=make_env(smoke()))  # as a resume loads it
    assert loaded.greedy_episode_share == 0.0 and not any(_greedy_flags(loaded, one, 20))


def _lag_one_correlation(series: np.ndarray) -> float:
    return float(np.corrcoef(series[:-1], series[1:])[0, 1])


def test_coloured_noise_is_one_sequence_per_episode(tmp_path):
    """With exploration_noise_exponent 1 (pink) an episode's sampled actions take their noise from
    one (1/f) sequence of the episode's length, drawn from the run's numpy generator; the next
    episode draws a new one. The white sampler's noise, as the control, is uncorrelated."""
    model = _model(tmp_path, exploration_noise_exponent=1.0)
    steps = model.noise_sequence_steps
    assert steps == smoke().env.max_episode_steps
    one = {k: v[0] for k, v in _observations(model, 1, seed=5).items()}
    actor = model._current_numpy_actor()
    model.set_random_seed(11)
    model._episode_num = 0
    actions = np.array([model.predict(one, deterministic=False)[0] for _ in range(steps)])
    expected = powerlaw_psd_gaussian(1.0, (2, steps), random_state=np.random.default_rng(11))
    np.testing.assert_allclose(actions, [actor.sample(one, expected[:, k]) for k in range(steps)], atol=1e-6)
    assert min(_lag_one_correlation(row) for row in expected) > 0.5
    model._episode_num = 1
    next_episode = model.predict(one, deterministic=False)[0]
    assert not np.allclose(next_episode, actions[-1], atol=1e-3)
    assert not np.allclose(next_episode, actor.sample(one, expected[:, 0]), atol=1e-3)

    white = _model(tmp_path / "white")
    white.set_random_seed(11)
    noise = np.array([white._exploration_noise((2,)) for _ in range(steps)])
    assert max(abs(_lag_one_correlation(row)) for row in noise.T) < 0.3


def test_coloured_noise_ends_at_the_end_step(tmp_path):
    """From exploration_noise_end_step on, a new episode samples white noise, fresh draws from the
    same generator; an episode begun before it keeps its sequence to its end."""
    model = _model(tmp_path, exploration_noise_exponent=1.0)
    steps = model.noise_sequence_steps
    one = {k: v[0] for k, v in _observations(model, 1, seed=6).items()}
    actor = model._current_numpy_actor()
    model.set_random_seed(13)
    model._episode_num = 0
    model.exploration_noise_end_step = model.num_timesteps + 1
    first = np.array([model.predict(one, deterministic=False)[0] for _ in range(3)])
    pink = powerlaw_psd_gaussian(1.0, (2, steps), random_state=np.random.default_rng(13))
    np.testing.assert_allclose(first, [actor.sample(one, pink[:, k]) for k in range(3)], atol=1e-6)
    model.num_timesteps = model.exploration_noise_end_step  # the episode goes on past the end step
    later = model.predict(one, deterministic=False)[0]
    np.testing.assert_allclose(later, actor.sample(one, pink[:, 3]), atol=1e-6)

    model.set_random_seed(13)
    model._episode_num = 1  # the first episode begun at the end step
    white = np.array([model.predict(one, deterministic=False)[0] for _ in range(steps)])
    draws = np.random.default_rng(13).standard_normal((steps, 2), dtype=np.float32)
    np.testing.assert_allclose(white, [actor.sample(one, draw) for draw in draws], atol=1e-6)
