"""Exploration actions drawn from a numpy copy of the actor instead of a JAX call per step.

During training SB3 asks the policy for one stochastic action per environment step. SBX answers
with an un-jitted key split and a jitted call on a one-row batch: about 0.5 ms per step inside a
``fast`` run on this project's CPU, against well under 0.1 ms for the same squashed Gaussian in
numpy (``benchmarks/exploration_actions.py``). The numpy copy is the actor in inference mode, as
SBX samples it (BatchRenorm with its running statistics, folded into the dense layers by
:func:`dasmr.deploy.export.fold_actor`), refreshed whenever the actor's parameters have changed.
Only the random numbers differ: SBX's come from a JAX key, these from a numpy generator seeded
with the model's seed.

The same mixin runs a share of the training episodes greedily (``algo.greedy_episode_share``):
their actions are the actor's mode, the deterministic action that evaluation rolls out, so that
the states the evaluated actor drives into reach the replay buffer. It also holds SB3's random
warm-up actions for ``algo.warmup_hold_steps`` steps each, so that they survive the actuators'
ramps, and can colour the actor's exploration noise (``algo.exploration_noise_exponent``): one
Gaussian (1/f)^beta sequence per episode from the ``colorednoise`` library, as pink-noise
exploration (Eberhard et al., "Pink Noise Is All You Need", ICLR 2023) draws it, in place of a
fresh standard normal draw per step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from colorednoise import powerlaw_psd_gaussian

from dasmr.deploy.export import export_policy, fold_actor
from dasmr.deploy.numpy_policy import NumpyPolicy


@dataclass(frozen=True)
class GaussianNumpyActor:
    """tanh(N(mean(s), exp(log_std(s))^2)) scaled to the action box, as SBX's actor samples it."""

    policy: NumpyPolicy
    """The mean path (hidden layers and mean head) with the observation layout and action box."""
    log_std_weight: np.ndarray
    log_std_bias: np.ndarray
    log_std_min: float
    log_std_max: float
    """The clip SBX's actor applies to its log standard deviation."""

    def distribution(self, observation: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation of the pre-tanh Gaussian, each shape (n, action dim)."""
        return self._heads(self.policy.features(observation)[0])

    def sample(self, observation: dict[str, np.ndarray], noise: np.ndarray) -> np.ndarray:
        """Stochastic actions in the action box, shape (n, action dim) or (action dim,) for one
        observation, from ``noise``: standard normal draws of the actions' shape, the
        reparametrisation's epsilon."""
        h, single = self.policy.features(observation)
        mean, std = self._heads(h)
        action = self.policy.scale(np.tanh(mean + std * noise.astype(np.float32, copy=False)))
        return action[0] if single else action

    def _heads(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mean = h @ self.policy.weights[-1] + self.policy.biases[-1]
        log_std = np.clip(h @ self.log_std_weight + self.log_std_bias, self.log_std_min, self.log_std_max)
        return mean, np.exp(log_std)


def gaussian_actor(model: Any) -> GaussianNumpyActor:
    """The stochastic actor of an SBX CrossQ or SAC model as :class:`GaussianNumpyActor`."""
    folded = fold_actor(model)
    return GaussianNumpyActor(
        policy=export_policy(model, {}, folded),
        log_std_weight=folded.log_std_head[0],
        log_std_bias=folded.log_std_head[1],
        log_std_min=float(model.policy.actor.log_std_min),
        log_std_max=float(model.policy.actor.log_std_max),
    )


GREEDY_STREAM = 1
"""Second entry of the seed of the generator that draws the greedy episodes, so that its draws
never share a stream with the exploration noise's (seeded with the model's seed alone)."""


class NumpyExploration:
    """Mixin for SBX's SAC and CrossQ: ``predict(..., deterministic=False)`` samples from a numpy
    copy of the actor (see the module docstring). Deterministic predictions, gSDE (held noise,
    ``algo.exploration_hold_steps`` > 1) and ``numpy_exploration = False`` go to SBX unchanged.

    With ``greedy_episode_share`` > 0 each training episode from ``greedy_episode_start_step``
    on is drawn, when its first action is asked for, to be greedy with that probability; a greedy
    episode's actions are the deterministic ones (from the numpy copy too, where it samples).

    With ``warmup_hold_steps`` > 1 each of SB3's uniform warm-up actions (before
    ``learning_starts``) is kept for that many environment steps, counted from the run's first.

    With ``exploration_noise_exponent`` > 0 the sampled actions' noise is coloured: each training
    episode draws, at its first sampled action, one (1/f)^exponent Gaussian sequence of
    ``noise_sequence_steps`` steps per action dimension (unit variance), and its k-th sampled
    action takes the sequence's k-th value (with several envs, a new sequence starts whenever any
    of them ends an episode). Episodes that start at or after ``exploration_noise_end_step``
    sample white noise instead."""

    numpy_exploration: bool = True
    """Sample exploration actions in numpy; set per run from ``algo.numpy_exploration``."""
    greedy_episode_share: float = 0.0
    """Probability that a training episode acts greedily; set by ``train()`` from
    ``algo.greedy_episode_share`` and never saved, so a model loaded outside training, where SB3
    counts no episodes, samples every action."""
    greedy_episode_start_step: int = 0
    """Environment step from which episodes may be drawn greedy (an episode that starts before it
    samples throughout); set by ``train()`` from ``algo.greedy_episode_start_fraction``, never saved."""
    warmup_hold_steps: int = 1
    """Environment steps each random warm-up action is held; set per run from
    ``algo.warmup_hold_steps`` (an instance attribute, saved with the model)."""
    exploration_noise_exponent: float = 0.0
    """Colour of the exploration noise, beta of its (1/f)^beta power spectrum (0: white); set per
    run from ``algo.exploration_noise_exponent`` (saved with the model)."""
    noise_sequence_steps: int = 800
    """Length of each episode's coloured sequence [steps]: the env's step limit, set per run from
    ``env.max_episode_steps`` (saved with the model)."""
    exploration_noise_end_step: int | None = None
    """Environment step from which episodes sample white noise although the exponent colours it
    (an episode that starts before it keeps its sequence to its end); set by ``train()`` from
    ``algo.exploration_noise_end_fraction``, never saved. None: coloured throughout."""
    # Provided by the SB3 algorithm class this is mixed into.
    policy: Any
    action_space: Any
    num_timesteps: int
    use_sde: bool
    seed: int | None
    _episode_num: int
    _numpy_rng: np.random.Generator
    """Draws the numpy sampler's exploration noise; (re)made by :meth:`set_random_seed`."""
    _greedy_rng: np.random.Generator
    """Draws the greedy episodes; (re)made by :meth:`set_random_seed`."""
    _greedy_episode: tuple[int, bool] | None
    """The episode number the last greedy draw was made for, and its outcome."""
    _warmup_action: tuple[np.ndarray, np.ndarray] | None = None
    """The warm-up action being held, as SB3's ``_sample_action`` returned it."""
    _noise_sequence: tuple[int, np.ndarray | None, int] | None = None
    """The episode number the coloured sequence was drawn for, the sequence (action shape plus
    time; None for an episode from ``exploration_noise_end_step`` on, which samples white) and how
    many of its values were used."""
    _UNSAVED = (
        "_numpy_actor",
        "_numpy_actor_source",
        "_numpy_rng",
        "greedy_episode_share",
        "greedy_episode_start_step",
        "_greedy_rng",
        "_greedy_episode",
        "_warmup_action",
        "exploration_noise_end_step",
        "_noise_sequence",
    )

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3's ``predict``; stochastic actions of a dict observation come from numpy, and in a
        greedy training episode the deterministic ones are returned instead."""
        greedy = not deterministic and self.greedy_episode_share > 0 and self._acting_greedily()
        if deterministic or not self.numpy_exploration or self.use_sde or not isinstance(observation, dict):
            return super().predict(observation, state, episode_start, deterministic or greedy)
        actor = self._current_numpy_actor()
        if greedy:
            return actor.policy.action(observation), state
        rows = np.shape(next(iter(observation.values())))[:-1]  # () for one observation, (n,) for n
        return actor.sample(observation, self._exploration_noise((*rows, *self.action_space.shape))), state

    def _exploration_noise(self, shape: tuple[int, ...]) -> np.ndarray:
        # White: a fresh draw per step. Coloured: the next value of this episode's sequence; SB3
        # counts finished episodes in _episode_num, so a new count starts a new sequence.
        if self.exploration_noise_exponent <= 0:
            return self._numpy_rng.standard_normal(shape, dtype=np.float32)
        episode = self._episode_num
        if self._noise_sequence is None or self._noise_sequence[0] != episode:
            end = self.exploration_noise_end_step
            if end is not None and self.num_timesteps >= end:
                sequence = None  # decided once per episode, so no episode mixes the two
            else:
                beta, size = self.exploration_noise_exponent, (*shape, self.noise_sequence_steps)
                sequence = powerlaw_psd_gaussian(beta, size, random_state=self._numpy_rng)
            self._noise_sequence = (episode, sequence, 0)
        _, sequence, used = self._noise_sequence
        if sequence is None:
            return self._numpy_rng.standard_normal(shape, dtype=np.float32)
        # Past the sequence's end (only if an episode outlasts it) the sequence starts over.
        self._noise_sequence = (episode, sequence, used + 1)
        return sequence[..., used % self.noise_sequence_steps]

    def _sample_action(
        self, learning_starts: int, action_noise: Any = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """SB3's exploration action; a warm-up one is drawn every ``warmup_hold_steps`` steps
        and repeated in between."""
        if self.warmup_hold_steps <= 1 or self.num_timesteps >= learning_starts:
            return super()._sample_action(learning_starts, action_noise, n_envs)
        # Counted from the run's first step, so a resume keeps the holds' boundaries; one inside
        # a hold (nothing held in memory) draws afresh.
        if self._warmup_action is None or self.num_timesteps % self.warmup_hold_steps == 0:
            self._warmup_action = super()._sample_action(learning_starts, action_noise, n_envs)
        action, buffer_action = self._warmup_action
        return action.copy(), buffer_action.copy()

    def _acting_greedily(self) -> bool:
        # SB3 counts finished episodes in _episode_num, so a new count is a new episode: its draw
        # is made once, from a generator of its own, leaving the exploration noise's stream alone.
        # An episode begun before the start step samples to its end, with no draw spent on it.
        episode = self._episode_num
        if self._greedy_episode is None or self._greedy_episode[0] != episode:
            started = self.num_timesteps >= self.greedy_episode_start_step
            greedy = started and bool(self._greedy_rng.random() < self.greedy_episode_share)
            self._greedy_episode = (episode, greedy)
        return self._greedy_episode[1]

    def _current_numpy_actor(self) -> GaussianNumpyActor:
        # SBX replaces the actor's TrainState at every update, so identity tells a stale copy.
        source = self.policy.actor_state
        if getattr(self, "_numpy_actor_source", None) is not source:
            self._numpy_actor = gaussian_actor(self)
            self._numpy_actor_source = source
        return self._numpy_actor

    def set_random_seed(self, seed: int | None = None) -> None:
        """SB3's seeding, and the numpy sampler's and the greedy draw's generators reseeded with it
        (a coloured sequence is drawn afresh from the next action on).

        SBX's model setup calls this on construction and on load, so both generators exist
        before the first action."""
        super().set_random_seed(seed)
        self._numpy_rng = np.random.default_rng(seed)
        self._greedy_rng = _greedy_generator(seed)
        self._greedy_episode = None
        self._noise_sequence = None

    def _excluded_save_params(self) -> list[str]:
        # The copy is rebuilt from the actor on demand (saving it would duplicate the actor), the
        # generators are reseeded when a run resumes, and the greedy share is training's alone.
        return [*super()._excluded_save_params(), *self._UNSAVED]


def _greedy_generator(seed: int | None) -> np.random.Generator:
    return np.random.default_rng(None if seed is None else (seed, GREEDY_STREAM))
