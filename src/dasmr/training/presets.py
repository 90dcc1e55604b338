"""Named training presets.

* ``paper``: Table I and Section IV of the paper exactly (SBX CrossQ + HER, 300k steps).
* ``baseline``: the paper's "standard DRL" comparison: plain SAC, no HER, dense reward (minus the
  distance to the goal plus the same safety penalties), the same networks and budget.
* ``smoke``: a few hundred steps with small networks and short episodes, for tests.
"""

from __future__ import annotations

from dasmr.envs.config import EnvConfig
from dasmr.training.config import AlgoConfig, HerConfig, LogConfig, NetworkConfig, RunConfig


def paper() -> RunConfig:
    """Table I: 2x256 actor, 2x1024 critics, lr 3e-4, buffer 1e6, batch 256, gamma 0.99,
    HER future with 16 goals, d_th 0.15 m, seed 9527, 300,000 steps.

    learning_starts = 1000: HER samples goals from finished episodes only, so the first update
    must come after the first episode can have ended (800 steps at most); 1000 adds a margin.
    """
    return RunConfig()


def baseline() -> RunConfig:
    """Plain SAC on the dense reward, no HER; otherwise as :func:`paper`."""
    return RunConfig(
        env=EnvConfig(reward_type="dense"),
        algo=AlgoConfig(algorithm="sac"),
        her=HerConfig(enabled=False),
    )


def smoke() -> RunConfig:
    """Seconds-long run of the whole pipeline: 600 steps, 100-step episodes, tiny networks."""
    return RunConfig(
        env=EnvConfig(max_episode_steps=100),
        algo=AlgoConfig(total_timesteps=600, learning_starts=200, buffer_size=10_000, batch_size=64),
        networks=NetworkConfig(actor_units=(32, 32), critic_units=(64, 64)),
        log=LogConfig(log_every_episodes=1, window_episodes=10, checkpoint_every_steps=200),
    )


PRESETS = {"paper": paper, "baseline": baseline, "smoke": smoke}


def preset(name: str) -> RunConfig:
    """The preset called ``name``; a clear error lists the known ones."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}") from None
