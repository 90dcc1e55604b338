"""The training episodes' goals: a share of them drawn from the band beside the obstacle.

A Gymnasium wrapper around the training env, so the env keeps its uniform goals (and its seen-goal
sequence) and only training, through ``reset(options={"goal": ...})``, asks for others.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from dasmr.envs.config import EnvConfig
from dasmr.envs.goals import sample_goal_near_obstacle
from dasmr.training.config import RunConfig

GOAL_STREAM = 2
"""Second entry of the seed of the generator that draws the near-obstacle goals, so that its
draws are not those of the run's other generators seeded from the same number."""


class NearObstacleGoals(gym.Wrapper):
    """Gives each episode that starts at or after ``start_step``, with probability ``share``, a
    goal drawn uniformly from the reachable goals within ``radius_m`` of the obstacle centre.

    Counts the environment steps it passes (``num_timesteps``, set to the model's count when a run
    resumes). An episode given such a goal draws none from the env's own generator, and a reset
    whose options name a goal is left as it is. Nothing is drawn before ``start_step``, so a run
    that gives these goals later trains exactly as one that never does until then.
    """

    def __init__(
        self,
        env: gym.Env,
        config: EnvConfig,
        *,
        share: float,
        radius_m: float,
        start_step: int,
        rng: np.random.Generator,
    ) -> None:
        super().__init__(env)
        self.config = config
        self.share = share
        self.radius_m = radius_m
        self.start_step = start_step
        self.rng = rng
        self.num_timesteps = 0
        """Environment steps passed so far (of the whole run, once set on resume)."""
        self.near_obstacle_episodes = 0
        """Episodes given a goal beside the obstacle so far (since this wrapper was made)."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        """Start an episode, with a goal beside the obstacle when drawn to."""
        if self._draws_near_goal(options):
            goal = sample_goal_near_obstacle(self.config, self.rng, self.radius_m)
            options = {**(options or {}), "goal": goal}
            self.near_obstacle_episodes += 1
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        """One env step, counted."""
        self.num_timesteps += 1
        return self.env.step(action)

    def _draws_near_goal(self, options: dict[str, Any] | None) -> bool:
        if self.share <= 0 or self.num_timesteps < self.start_step:
            return False
        if options and options.get("goal") is not None:
            return False
        return bool(self.rng.random() < self.share)


def near_obstacle_goals(env: gym.Env, config: RunConfig, step: int) -> NearObstacleGoals:
    """``env`` wrapped with the run's ``training_goals`` settings, at environment step ``step``
    of the run (0 for a new run, the checkpoint's for a resumed one), its generator seeded from
    the algorithm's seed, or for a resumed run from :meth:`~dasmr.training.config.AlgoConfig.resume_seed`
    at that step, as a resume reseeds the run's other streams."""
    g = config.training_goals
    wrapper = NearObstacleGoals(
        env,
        config.env,
        share=g.near_obstacle_share,
        radius_m=g.near_obstacle_radius_m,
        start_step=round(g.near_obstacle_start_fraction * config.algo.total_timesteps),
        rng=np.random.default_rng([config.algo.resume_seed(step) if step else config.algo.seed, GOAL_STREAM]),
    )
    wrapper.num_timesteps = step
    return wrapper
