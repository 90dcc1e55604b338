"""Gymnasium environment of the DASMR task; importing this module registers ``DASMR-v0``."""

from gymnasium.envs.registration import register, registry

from dasmr.envs.config import EnvConfig
from dasmr.envs.dasmr_env import OBSERVATION_LABELS, DASMRGoalEnv

ENV_ID = "DASMR-v0"

if ENV_ID not in registry:
    # gym.make returns the env itself, unwrapped: the 800-step limit is the env's own
    # (EnvConfig.max_episode_steps, so a config with another limit is honoured), the env already
    # refuses step() before reset(), and GoalEnv users (SB3's HER and check_env) call
    # env.compute_reward directly, which Gymnasium 1.x wrappers do not forward.
    register(
        id=ENV_ID,
        entry_point="dasmr.envs.dasmr_env:DASMRGoalEnv",
        order_enforce=False,
        disable_env_checker=True,
    )

__all__ = ["ENV_ID", "OBSERVATION_LABELS", "DASMRGoalEnv", "EnvConfig"]
