"""The learning-rate schedule (SB3's progress convention, the step size at a given step) and the
greedy episodes' start step."""

import pickle
from dataclasses import replace

import pytest

from dasmr.training.config import AlgoConfig, HerConfig
from dasmr.training.schedule import (
    LinearAnneal,
    critic_target_pessimism_late_step,
    exploration_noise_end_step,
    gamma_late_step,
    greedy_episode_start_step,
    learning_rate_schedule,
    n_sampled_goal_late_step,
    step_size_at,
    target_entropy_late_step,
    value_at,
)

LATE = AlgoConfig(total_timesteps=500, learning_rate_final=3e-5, learning_rate_anneal_start_fraction=0.8)


def test_linear_anneal_holds_then_falls_to_the_final_rate():
    late = LinearAnneal(3e-4, 3e-5, start_fraction=0.8)
    assert [late(p) for p in (1.0, 0.5, 0.2)] == [3e-4, 3e-4, 3e-4]  # progress remaining
    assert late(0.1) == pytest.approx(1.65e-4) and late(0.0) == pytest.approx(3e-5)
    assert learning_rate_schedule(LATE) == late
    assert learning_rate_schedule(AlgoConfig()) == 3e-4


def test_step_size_at_reads_the_schedule_by_environment_step():
    assert [step_size_at(LATE, s) for s in (0, 400)] == [3e-4, 3e-4]
    assert step_size_at(LATE, 450) == pytest.approx(1.65e-4)
    assert step_size_at(LATE, 500) == pytest.approx(3e-5)
    assert step_size_at(LATE, 900) == pytest.approx(3e-5)  # past the end: the final rate
    assert step_size_at(AlgoConfig(learning_rate=1e-3), 123) == 1e-3


def test_schedules_pickled_under_the_old_module_still_load():
    """Model zips saved before session 9 name the schedule ``dasmr.training.algorithms``."""
    late = LinearAnneal(3e-4, 3e-5, start_fraction=0.8)
    old = pickle.dumps(late, protocol=0).replace(b"dasmr.training.schedule", b"dasmr.training.algorithms")
    assert b"dasmr.training.algorithms" in old
    assert pickle.loads(old) == late


def test_greedy_episodes_start_at_their_share_of_the_run():
    assert greedy_episode_start_step(AlgoConfig(total_timesteps=500_000)) == 0
    half = AlgoConfig(total_timesteps=500_000, greedy_episode_start_fraction=0.5)
    assert greedy_episode_start_step(half) == 250_000
    assert greedy_episode_start_step(AlgoConfig(total_timesteps=7, greedy_episode_start_fraction=0.5)) == 4


def test_coloured_noise_ends_at_its_share_of_the_run():
    assert exploration_noise_end_step(AlgoConfig(exploration_noise_exponent=1.0)) is None  # never
    pink = AlgoConfig(total_timesteps=500_000, exploration_noise_exponent=1.0)
    assert exploration_noise_end_step(replace(pink, exploration_noise_end_fraction=0.5)) == 250_000
    assert exploration_noise_end_step(replace(pink, exploration_noise_end_fraction=0.0)) == 0


def test_the_late_entropy_target_starts_at_its_share_of_the_run():
    assert target_entropy_late_step(AlgoConfig(total_timesteps=500_000)) is None  # no late target
    late = AlgoConfig(total_timesteps=500_000, target_entropy_late=-4.0)
    assert target_entropy_late_step(late) == 250_000
    assert target_entropy_late_step(replace(late, target_entropy_late_start_fraction=0.8)) == 400_000


def test_the_late_discount_starts_at_its_share_of_the_run():
    assert gamma_late_step(AlgoConfig(total_timesteps=500_000)) is None  # gamma throughout
    late = AlgoConfig(total_timesteps=500_000, gamma_late=0.997)
    assert gamma_late_step(late) == 250_000
    assert gamma_late_step(replace(late, gamma_late_start_fraction=0.8)) == 400_000


def test_the_late_critic_target_pessimism_starts_at_its_share_of_the_run():
    assert critic_target_pessimism_late_step(AlgoConfig(total_timesteps=500_000)) is None
    late = AlgoConfig(total_timesteps=500_000, critic_target_pessimism_late=0.0)
    assert critic_target_pessimism_late_step(late) == 250_000  # a late value of 0 is on, not off
    assert (
        critic_target_pessimism_late_step(replace(late, critic_target_pessimism_late_start_fraction=0.2))
        == 100_000
    )


def test_a_late_setting_takes_over_from_its_step():
    assert [value_at(step, 1.0, 0.0, 250_000) for step in (0, 249_999, 250_000, 400_000)] == [
        1.0,
        1.0,
        0.0,
        0.0,
    ]
    assert value_at(400_000, 0.995, None, None) == 0.995  # no late value
    assert value_at(400_000, 0.995, 0.99, None) == 0.995  # no step it starts at


def test_the_late_number_of_relabelled_goals_starts_at_its_share_of_the_run():
    algo = AlgoConfig(total_timesteps=500_000)
    assert n_sampled_goal_late_step(HerConfig(), algo) is None  # n_sampled_goal throughout
    late = HerConfig(n_sampled_goal_late=8)
    assert n_sampled_goal_late_step(late, algo) == 250_000
    assert n_sampled_goal_late_step(replace(late, n_sampled_goal_late_start_fraction=0.8), algo) == 400_000
