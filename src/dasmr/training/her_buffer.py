"""A HerReplayBuffer that keeps, of each step's info, only what the reward needs.

SB3's ``HerReplayBuffer(copy_info_dict=True)`` stores every info dict and deep-copies the sampled
ones on every batch, so that ``compute_reward`` sees the collision and out-of-bounds flags of the
relabelled transitions. The DASMR env's infos hold about twenty entries (and, at episode ends,
the terminal observation), which makes that copy a large share of an update on a CPU. This buffer
stores a two-entry dict instead: the relabelled rewards are exactly the same, the copy and the
pickled checkpoint are much smaller.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3 import HerReplayBuffer

REWARD_INFO_KEYS = ("collision", "out_of_bounds")
"""The info entries :func:`dasmr.envs.reward.compute_reward` reads."""


class SafetyHerReplayBuffer(HerReplayBuffer):
    """HerReplayBuffer storing only ``REWARD_INFO_KEYS`` of each info (when copy_info_dict)."""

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
                {key: info[key] for key in REWARD_INFO_KEYS if key in info} for info in infos
            ]
