"""Exploration actions drawn from a numpy copy of the actor instead of a JAX call per step.

During training SB3 asks the policy for one stochastic action per environment step. SBX answers
with an un-jitted key split and a jitted call on a one-row batch: about 0.5 ms per step inside a
``fast`` run on this project's CPU, against well under 0.1 ms for the same squashed Gaussian in
numpy (``benchmarks/exploration_actions.py``). The numpy copy is the actor in inference mode, as
SBX samples it (BatchRenorm with its running statistics, folded into the dense layers by
:func:`dasmr.deploy.export.fold_actor`), refreshed whenever the actor's parameters have changed.
Only the random numbers differ: SBX's come from a JAX key, these from a numpy generator seeded
with the model's seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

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

    def sample(self, observation: dict[str, np.ndarray], rng: np.random.Generator) -> np.ndarray:
        """Stochastic actions in the action box, shape (n, action dim) or (action dim,) for one
        observation."""
        h, single = self.policy.features(observation)
        mean, std = self._heads(h)
        noise = rng.standard_normal(mean.shape, dtype=np.float32)
        action = self.policy.scale(np.tanh(mean + std * noise))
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


class NumpyExploration:
    """Mixin for SBX's SAC and CrossQ: ``predict(..., deterministic=False)`` samples from a numpy
    copy of the actor (see the module docstring). Deterministic predictions, gSDE (held noise,
    ``algo.exploration_hold_steps`` > 1) and ``numpy_exploration = False`` go to SBX unchanged."""

    numpy_exploration: bool = True
    """Sample exploration actions in numpy; set per run from ``algo.numpy_exploration``."""
    # Provided by the SB3 algorithm class this is mixed into.
    policy: Any
    use_sde: bool
    seed: int | None
    _NUMPY_CACHE = ("_numpy_actor", "_numpy_actor_source", "_numpy_rng")

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3's ``predict``; stochastic actions of a dict observation come from numpy."""
        if deterministic or not self.numpy_exploration or self.use_sde or not isinstance(observation, dict):
            return super().predict(observation, state, episode_start, deterministic)
        return self._current_numpy_actor().sample(observation, self._numpy_generator()), state

    def _current_numpy_actor(self) -> GaussianNumpyActor:
        # SBX replaces the actor's TrainState at every update, so identity tells a stale copy.
        source = self.policy.actor_state
        if getattr(self, "_numpy_actor_source", None) is not source:
            self._numpy_actor = gaussian_actor(self)
            self._numpy_actor_source = source
        return self._numpy_actor

    def _numpy_generator(self) -> np.random.Generator:
        if getattr(self, "_numpy_rng", None) is None:
            self._numpy_rng = np.random.default_rng(self.seed)
        return self._numpy_rng

    def set_random_seed(self, seed: int | None = None) -> None:
        """SB3's seeding, and the numpy sampler's generator reseeded with it."""
        super().set_random_seed(seed)
        self._numpy_rng = np.random.default_rng(seed)

    def _excluded_save_params(self) -> list[str]:
        # The copy is rebuilt from the actor on demand; saving it would duplicate the actor.
        return [*super()._excluded_save_params(), *self._NUMPY_CACHE]
