"""The one rollout loop: any object with ``predict(obs, deterministic)`` drives the env.

Learned policies (SBX models, exported policies) and classical planners all go through
:func:`rollout`, so their episodes are recorded and judged identically.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.evaluation.episode import EpisodeRecord


class Policy(Protocol):
    """What evaluation needs of a controller (the SB3 ``predict`` signature)."""

    def predict(
        self, observation: dict[str, np.ndarray], deterministic: bool = True
    ) -> tuple[np.ndarray, Any]: ...


@runtime_checkable
class EpisodeAware(Protocol):
    """Controllers that plan per episode (the classical planner) also get told of each reset."""

    def reset(self, env: DASMRGoalEnv) -> None: ...


def rollout(
    env: DASMRGoalEnv, policy: Policy, goal: Sequence[float], deterministic: bool = True
) -> EpisodeRecord:
    """Drive one episode to ``goal`` and record it; ``deterministic=False`` samples the actions
    of a stochastic policy (SAC's exploring actor) instead of taking its mode."""
    obs, info = env.reset(options={"goal": (float(goal[0]), float(goal[1]))})
    if isinstance(policy, EpisodeAware):
        policy.reset(env)
    states = [_state_row(obs, info)]
    steps = []
    while True:
        action, _ = policy.predict(obs, deterministic=deterministic)
        action = np.asarray(action, dtype=np.float32).reshape(2)
        obs, reward, terminated, truncated, info = env.step(action)
        states.append(_state_row(obs, info))
        steps.append(
            (
                action,
                info["command_v"],
                info["command_omega"],
                reward,
                info["collision"],
                info["out_of_bounds"],
            )
        )
        if terminated or truncated:
            break
    columns = list(zip(*states, strict=True))
    step_columns = list(zip(*steps, strict=True))
    config = env.config
    return EpisodeRecord(
        goal=np.array(goal, dtype=np.float64),
        distance_threshold_m=config.distance_threshold_m,
        dt_s=config.scene.control_dt_s,
        max_steps=config.max_episode_steps,
        x=np.array(columns[0]),
        y=np.array(columns[1]),
        yaw=np.array(columns[2]),
        speed=np.array(columns[3]),
        steering=np.array(columns[4]),
        clearance=np.array(columns[5]),
        distance=np.array(columns[6]),
        action=np.array(step_columns[0]),
        command_v=np.array(step_columns[1]),
        command_omega=np.array(step_columns[2]),
        reward=np.array(step_columns[3]),
        collision=np.array(step_columns[4], dtype=bool),
        out_of_bounds=np.array(step_columns[5], dtype=bool),
    )


def _state_row(obs: dict[str, np.ndarray], info: dict[str, Any]) -> tuple:
    o = obs["observation"].astype(np.float64)
    speed = o[11] * np.cos(o[4]) + o[12] * np.sin(o[4])
    return (o[0], o[1], o[4], speed, info["steering"], info["obstacle_distance"], info["distance"])


def run_episodes(
    env: DASMRGoalEnv, policy: Policy, goals: Sequence[Sequence[float]], deterministic: bool = True
) -> list[EpisodeRecord]:
    """One recorded episode per goal, in order."""
    return [rollout(env, policy, goal, deterministic) for goal in goals]
