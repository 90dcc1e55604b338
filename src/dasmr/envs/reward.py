"""Reward of the DASMR task: the paper's sparse eq. (5) with safety penalties, or a dense variant.

Sparse reward, with this precedence where cases overlap:

======================  ==========================  ======
case                    condition                   reward
======================  ==========================  ======
out of bounds           X_c outside P               -100
collision               clearance < 0.05 m          -10
goal                    ||X_d - X_c|| <= d_th       +1
otherwise                                           -1
======================  ==========================  ======

Each case is one term below; exactly one term is non-zero, and the reward is their sum. The
dense reward (the standard-DRL baseline) is -||X_d - X_c|| plus the collision and out-of-bounds
penalties, added.

All functions are pure and batched: they take scalars or arrays of any matching shape, so the
same code scores a live step and a batch of transitions relabelled by HER.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dasmr.envs.config import EnvConfig
from dasmr.envs.success import goal_reached

Info = Mapping[str, Any]
Number = float | np.ndarray
"""A distance or reward: one float (a live step) or an array (a batch)."""
Flag = bool | np.ndarray
"""A condition: one bool or a boolean array."""


# The terms use arithmetic on booleans rather than np.where, so the same code scores one step on
# plain Python numbers (fast, inside env.step) and batches on arrays (compute_reward).


def out_of_bounds_term(config: EnvConfig, out_of_bounds: Flag) -> Number:
    """-100 where the centre left the workspace."""
    return out_of_bounds * config.out_of_bounds_reward


def collision_term(config: EnvConfig, collision: Flag, out_of_bounds: Flag) -> Number:
    """-10 where the robot is within the collision margin (sparse: unless out of bounds)."""
    if config.reward_type == "dense":
        return collision * config.collision_reward
    return collision * (1 - out_of_bounds) * config.collision_reward


def goal_term(config: EnvConfig, distance: Number, collision: Flag, out_of_bounds: Flag) -> Number:
    """Sparse: +1 within d_th, -1 otherwise, where no safety term applies. Dense: -distance."""
    if config.reward_type == "dense":
        return -distance
    reached = goal_reached(distance, config.distance_threshold_m)
    value = reached * config.goal_reward + (1 - reached) * config.step_reward
    return value * (1 - (collision | out_of_bounds))


def reward_terms(
    config: EnvConfig, distance: Number, collision: Flag, out_of_bounds: Flag
) -> dict[str, Number]:
    """Every reward term by name; the reward is their sum."""
    return {
        "goal": goal_term(config, distance, collision, out_of_bounds),
        "collision": collision_term(config, collision, out_of_bounds),
        "out_of_bounds": out_of_bounds_term(config, out_of_bounds),
    }


def goal_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
    """Euclidean distance over the last axis, in float64 whatever the inputs' precision.

    The env computes its step distance with the same operations on the same float32 goals, so
    the step reward and compute_reward agree bit for bit, even at the d_th boundary.
    """
    delta = np.asarray(achieved_goal, dtype=np.float64) - np.asarray(desired_goal, dtype=np.float64)
    return np.sqrt(delta[..., 0] * delta[..., 0] + delta[..., 1] * delta[..., 1])


def _flags(info: Info | Sequence[Info] | np.ndarray, key: str, shape: tuple[int, ...]) -> np.ndarray:
    """Read a boolean flag from one info dict, a sequence or array of them, or a numpy structured
    array (or record) with one boolean field per flag; a missing key reads False.

    SB3's HerReplayBuffer passes the stored info dicts only with ``copy_info_dict=True``; without
    it every info is empty, and the relabelled rewards carry no safety term. The project's buffer
    stores the flags as a structured array (``dasmr.training.her_buffer.RewardFlagStore``).
    """
    if isinstance(info, Mapping):
        return np.full(shape, bool(info.get(key, False)))
    if isinstance(info, np.ndarray | np.void) and info.dtype.names is not None:
        if key not in info.dtype.names:
            return np.zeros(shape, dtype=bool)
        return np.broadcast_to(np.asarray(info[key], dtype=bool), shape)
    flags = np.fromiter((bool(i.get(key, False)) for i in np.ravel(info)), dtype=bool)
    return flags.reshape(shape)


def compute_reward(
    config: EnvConfig,
    achieved_goal: np.ndarray,
    desired_goal: np.ndarray,
    info: Info | Sequence[Info] | np.ndarray,
) -> np.ndarray:
    """Reward of reaching ``achieved_goal`` when aiming at ``desired_goal`` (batched).

    The collision and out-of-bounds flags come from ``info`` (one dict, one per row, or a structured
    array with a boolean field per flag), since they depend on the robot's whole body and not on
    the goal.
    """
    distance = goal_distance(achieved_goal, desired_goal)
    shape = distance.shape
    terms = reward_terms(
        config, distance, _flags(info, "collision", shape), _flags(info, "out_of_bounds", shape)
    )
    return sum(terms.values())  # type: ignore[return-value]
