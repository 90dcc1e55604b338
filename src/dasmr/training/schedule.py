"""What a run's config schedules by environment step: the learning rate (a constant rate, as in
Table I, or a linear anneal), where greedy training episodes begin and where coloured exploration
noise ends, and where the late entropy target, discount factor and number of relabelled goals take
over.

Pure Python on the config, so that run-directory code (the resume checks in
:mod:`dasmr.training.rundir`) can read a run's step size without importing JAX or SBX."""

from __future__ import annotations

from dataclasses import dataclass

from dasmr.training.config import AlgoConfig, HerConfig


@dataclass(frozen=True)
class LinearAnneal:
    """An SB3 learning-rate schedule: ``initial`` until ``start_fraction`` of the run is done,
    then linear to ``final`` at its end. Called, as SB3 does, with the progress remaining (1 at
    the start, 0 at the end)."""

    initial: float
    """Step size before the anneal."""
    final: float
    """Step size at the run's last step."""
    start_fraction: float
    """Share of the run's steps done when the anneal begins, in [0, 1)."""

    def __call__(self, progress_remaining: float) -> float:
        done = 1.0 - progress_remaining
        if done <= self.start_fraction:
            return self.initial
        return self.initial + (self.final - self.initial) * (done - self.start_fraction) / (
            1.0 - self.start_fraction
        )


def learning_rate_schedule(algo: AlgoConfig) -> float | LinearAnneal:
    """The config's learning rate as SBX takes it: the constant ``learning_rate``, or its anneal
    to ``learning_rate_final`` from ``learning_rate_anneal_start_fraction`` of the run to its end."""
    if algo.learning_rate_final is None:
        return algo.learning_rate
    start = algo.learning_rate_anneal_start_fraction
    return LinearAnneal(algo.learning_rate, algo.learning_rate_final, start)


def step_size_at(algo: AlgoConfig, step: int) -> float:
    """The step size the config's schedule gives at environment step ``step`` of its run."""
    schedule = learning_rate_schedule(algo)
    if not callable(schedule):
        return schedule
    return schedule(1.0 - min(step, algo.total_timesteps) / algo.total_timesteps)


def greedy_episode_start_step(algo: AlgoConfig) -> int:
    """The environment step from which training episodes may be drawn greedy:
    ``greedy_episode_start_fraction`` of the run's ``total_timesteps`` (the new total after
    ``--total-steps``)."""
    return round(algo.greedy_episode_start_fraction * algo.total_timesteps)


def exploration_noise_end_step(algo: AlgoConfig) -> int | None:
    """The environment step from which training episodes sample white noise although
    ``exploration_noise_exponent`` colours it: ``exploration_noise_end_fraction`` of the run's
    ``total_timesteps``; None where the noise is coloured throughout (fraction 1)."""
    if algo.exploration_noise_end_fraction >= 1.0:
        return None
    return round(algo.exploration_noise_end_fraction * algo.total_timesteps)


def late_step(late_value: object, start_fraction: float, algo: AlgoConfig) -> int | None:
    """The environment step from which a late setting replaces its run-long value:
    ``start_fraction`` of the run's ``total_timesteps``; None where the setting is off
    (``late_value`` None)."""
    if late_value is None:
        return None
    return round(start_fraction * algo.total_timesteps)


def late_applies(step: int, late_value: object, start: int | None) -> bool:
    """Whether a setting's late value holds at an environment step: it is on (not None) and
    ``start`` (a late step as :func:`late_step` gives it) has been reached."""
    return late_value is not None and start is not None and step >= start


def value_at(step: int, value: float, late_value: float | None, start: int | None) -> float:
    """What a setting with a late value is at an environment step: ``late_value`` where
    :func:`late_applies`, ``value`` otherwise."""
    return late_value if late_value is not None and late_applies(step, late_value, start) else value


def gamma_late_step(algo: AlgoConfig) -> int | None:
    """The environment step from which updates discount with ``gamma_late``; None where
    ``gamma`` holds throughout."""
    return late_step(algo.gamma_late, algo.gamma_late_start_fraction, algo)


def target_entropy_late_step(algo: AlgoConfig) -> int | None:
    """The environment step from which updates steer the entropy coefficient to
    ``target_entropy_late``; None where ``target_entropy`` holds throughout."""
    return late_step(algo.target_entropy_late, algo.target_entropy_late_start_fraction, algo)


def critic_target_pessimism_late_step(algo: AlgoConfig) -> int | None:
    """The environment step from which updates bootstrap with ``critic_target_pessimism_late``;
    None where ``critic_target_pessimism`` holds throughout."""
    late = algo.critic_target_pessimism_late
    return late_step(late, algo.critic_target_pessimism_late_start_fraction, algo)


def n_sampled_goal_late_step(her: HerConfig, algo: AlgoConfig) -> int | None:
    """The environment step from which HER samples with ``her.n_sampled_goal_late``; None where
    ``her.n_sampled_goal`` holds throughout."""
    return late_step(her.n_sampled_goal_late, her.n_sampled_goal_late_start_fraction, algo)
