"""A HerReplayBuffer for the DASMR env: lean infos, and the goal relabelled inside the state too.

Three changes to SB3's buffer, all leaving its sampling untouched:

* Lean infos. ``HerReplayBuffer(copy_info_dict=True)`` stores every info dict and deep-copies the
  sampled ones on every batch, so that ``compute_reward`` sees the collision and out-of-bounds
  flags of relabelled transitions. The env's infos hold about twenty entries (and, at episode
  ends, the terminal observation), which makes that copy a large share of an update on a CPU.
  This buffer keeps only those two flags, in one structured numpy array
  (:class:`RewardFlagStore`): SB3's per-batch copy is then a memory copy, the env's
  ``compute_reward`` reads the flags column by column, the relabelled rewards are exactly the
  same, and the pickled checkpoint is smaller.
* The paper's 16-number state holds the goal X_d itself (entries 2-3), besides the goal env's
  ``desired_goal``. SB3 relabels only ``desired_goal``, so a relabelled transition would show the
  networks two different goals. With ``goal_in_observation`` set, the state's goal entries are
  relabelled too, so every sample is a transition the env could really have produced.
* SB3 keeps a relabelled transition's stored ``done``, so one whose next centre lies within d_th of
  its new goal bootstraps on past the goal, while the env itself ends such an episode
  (``terminate_on_success``). With ``success_threshold_m`` set, such transitions are terminal,
  again as the env would have produced them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples

from dasmr.envs.success import goal_reached

REWARD_INFO_KEYS = ("collision", "out_of_bounds")
"""The info entries :func:`dasmr.envs.reward.compute_reward` reads."""


REWARD_FLAGS_DTYPE = np.dtype([(key, np.bool_) for key in REWARD_INFO_KEYS])
"""One stored transition's reward flags: a structured record with one boolean per key."""


class RewardFlags(dict[str, bool]):
    """The reward's info entries of one transition, as buffers pickled before session 12 stored
    them (one object per transition); such checkpoints still load, converted to
    :class:`RewardFlagStore`."""


class RewardFlagStore:
    """The buffer's ``infos`` slot: the ``REWARD_INFO_KEYS`` of every stored transition in one
    structured array of shape (buffer_size, n_envs).

    SB3 writes a step's infos as ``infos[pos] = [info, ...]`` and reads a batch as
    ``copy.deepcopy(infos[batch_indices, env_indices])``; the write keeps the two flags, the read
    returns a structured array, which :func:`dasmr.envs.reward.compute_reward` accepts. Deep-copying
    the object array of ~2,000 per-transition dicts of an 8-update block, and reading the flags back
    out of them, had cost ~3 ms per block (``benchmarks/her_sampling.py``).
    """

    def __init__(self, buffer_size: int, n_envs: int) -> None:
        self.flags = np.zeros((buffer_size, n_envs), REWARD_FLAGS_DTYPE)

    def __setitem__(self, position: int, infos: Sequence[Mapping[str, Any]]) -> None:
        self.flags[position] = [
            tuple(bool(info.get(key, False)) for key in REWARD_INFO_KEYS) for info in infos
        ]

    def __getitem__(self, index: Any) -> np.ndarray:
        return self.flags[index]

    @classmethod
    def from_infos(cls, infos: np.ndarray) -> RewardFlagStore:
        """A store holding the flags of an object array of info dicts (SB3's own layout)."""
        store = cls(*infos.shape)
        for position, row in enumerate(infos):
            store[position] = row
        return store


def her_ratio(n_sampled_goal: int) -> float:
    """The share of each batch SB3's HER buffer relabels for ``n_sampled_goal`` relabelled goals
    per real transition (its own formula: one real transition for every ``n_sampled_goal``)."""
    return 1.0 - 1.0 / (n_sampled_goal + 1)


class SafetyHerReplayBuffer(HerReplayBuffer):
    """HerReplayBuffer storing only ``REWARD_INFO_KEYS`` of each info (when copy_info_dict, in a
    :class:`RewardFlagStore`),
    relabelling ``observation[goal_in_observation]`` with the new goal (unless None), and ending
    relabelled transitions that reach their new goal within ``success_threshold_m`` (unless None)."""

    # Class-level default: buffers pickled in checkpoints written before this option existed load
    # without the instance attribute and then behave as before it existed.
    success_threshold_m: float | None = None

    def __init__(
        self,
        *args: Any,
        goal_in_observation: tuple[int, int] | None = (2, 4),
        success_threshold_m: float | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(*args, **kwargs)
        self.goal_in_observation = goal_in_observation
        self.success_threshold_m = success_threshold_m
        if self.copy_info_dict:
            self.infos = RewardFlagStore(self.buffer_size, self.n_envs)  # type: ignore[assignment]

    def __setstate__(self, state: dict[str, Any]) -> None:
        """SB3's unpickling; infos of a checkpoint written before the store are converted."""
        super().__setstate__(state)
        if self.copy_info_dict and isinstance(self.infos, np.ndarray):
            self.infos = RewardFlagStore.from_infos(self.infos)  # type: ignore[assignment]

    def _get_virtual_samples(
        self, batch_indices: np.ndarray, env_indices: np.ndarray, env: Any = None
    ) -> DictReplayBufferSamples:
        samples = super()._get_virtual_samples(batch_indices, env_indices, env)
        if self.goal_in_observation is not None:
            start, stop = self.goal_in_observation
            for observations in (samples.observations, samples.next_observations):
                observations["observation"][:, start:stop] = observations["desired_goal"]
        if self.success_threshold_m is not None:
            offset = samples.next_observations["achieved_goal"] - samples.observations["desired_goal"]
            reached = goal_reached(offset.norm(dim=1, keepdim=True), self.success_threshold_m)
            samples = samples._replace(dones=th.maximum(samples.dones, reached.to(samples.dones.dtype)))
        return samples
