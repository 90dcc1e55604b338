"""A HerReplayBuffer for the DASMR env: lean infos, and the goal relabelled inside the state too.

Three changes to SB3's buffer, all leaving its sampling untouched:

* Lean infos. ``HerReplayBuffer(copy_info_dict=True)`` stores every info dict and deep-copies the
  sampled ones on every batch, so that ``compute_reward`` sees the collision and out-of-bounds
  flags of relabelled transitions. The env's infos hold about twenty entries (and, at episode
  ends, the terminal observation), which makes that copy a large share of an update on a CPU.
  This buffer stores a two-entry :class:`RewardFlags` instead, which the copy hands back as is
  (the env's ``compute_reward`` only reads infos): the relabelled rewards are exactly the same,
  the copy nearly free and the pickled checkpoint much smaller.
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

from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples

from dasmr.envs.success import goal_reached

REWARD_INFO_KEYS = ("collision", "out_of_bounds")
"""The info entries :func:`dasmr.envs.reward.compute_reward` reads."""


class RewardFlags(dict[str, bool]):
    """The reward's info entries of one stored transition. Never changed after it is stored, so
    SB3's per-batch ``copy.deepcopy`` of the sampled infos may share it instead of copying it
    (copying the ~2,000 small dicts of an 8-update block cost ~0.7 ms per ``fast`` step, ~6 %;
    ``benchmarks/her_sampling.py``)."""

    def __deepcopy__(self, memo: dict[int, Any]) -> RewardFlags:
        return self


class SafetyHerReplayBuffer(HerReplayBuffer):
    """HerReplayBuffer storing only ``REWARD_INFO_KEYS`` of each info (when copy_info_dict),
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

    def add(  # type: ignore[override]
        self,
        obs: dict[str, np.ndarray],
        next_obs: dict[str, np.ndarray],
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        position = self.pos
        super().add(obs, next_obs, action, reward, done, infos)
        if self.copy_info_dict:
            self.infos[position] = [
                RewardFlags((key, bool(info[key])) for key in REWARD_INFO_KEYS if key in info)
                for info in infos
            ]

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
