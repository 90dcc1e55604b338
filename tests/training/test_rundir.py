"""Resuming a run with a new total or schedule: what is refused, and that refusals write nothing."""

import functools
from dataclasses import replace

import pytest

from dasmr.configio import write_json
from dasmr.training.config import AlgoConfig, RunConfig
from dasmr.training.rundir import CONFIG, FINAL_MODEL, load_run_config, resume_config

ANNEALED = RunConfig(
    algo=AlgoConfig(total_timesteps=500, learning_rate_final=3e-5, learning_rate_anneal_start_fraction=0.8)
)


@pytest.fixture
def finished_run(tmp_path):
    """A run directory as a finished annealed run leaves it: its config and final model."""
    write_json(tmp_path / CONFIG, ANNEALED)
    (tmp_path / FINAL_MODEL).write_bytes(b"model")
    return tmp_path


def test_extending_an_annealed_run_is_refused_when_it_would_raise_the_step_size(finished_run):
    config_text = (finished_run / CONFIG).read_text()
    with pytest.raises(ValueError, match=r"raise the step size at step 500 from 3e-05 to 0.0003") as error:
        resume_config(finished_run, ANNEALED, step=500, total_timesteps=800, overrides=[])
    assert "algo.learning_rate_anneal_start_fraction=F" in str(error.value)
    assert (finished_run / CONFIG).read_text() == config_text
    assert (finished_run / FINAL_MODEL).read_bytes() == b"model"
    assert not list(finished_run.glob("model_step_*.zip"))


def test_extending_an_annealed_run_with_an_explicit_start_is_accepted(finished_run):
    new = resume_config(
        finished_run,
        ANNEALED,
        step=500,
        total_timesteps=800,
        overrides=["algo.learning_rate_anneal_start_fraction=0.625"],
    )
    assert new.algo.total_timesteps == 800 and new.algo.learning_rate_anneal_start_fraction == 0.625
    assert load_run_config(finished_run) == new
    assert (finished_run / "model_step_500.zip").read_bytes() == b"model"
    assert not (finished_run / FINAL_MODEL).exists()


def test_extending_before_the_anneal_began_keeps_the_step_size_and_is_accepted(tmp_path):
    write_json(tmp_path / CONFIG, ANNEALED)
    new = resume_config(tmp_path, ANNEALED, step=300, total_timesteps=1000, overrides=[])
    assert new.algo.total_timesteps == 1000
    assert load_run_config(tmp_path).algo.total_timesteps == 1000


def test_extending_a_constant_rate_run_needs_no_start(tmp_path):
    constant = replace(ANNEALED, algo=AlgoConfig(total_timesteps=500))
    write_json(tmp_path / CONFIG, constant)
    new = resume_config(tmp_path, constant, step=500, total_timesteps=800, overrides=[])
    assert new.algo.total_timesteps == 800 and new.algo.learning_rate_final is None


def test_a_resumed_run_may_change_its_share_of_greedy_episodes(tmp_path):
    """Greedy episodes act on the steps still to come only, so a resume may set them; other
    exploration settings stay refused."""
    write_json(tmp_path / CONFIG, ANNEALED)
    resume = functools.partial(resume_config, tmp_path, step=300, total_timesteps=None)
    new = resume(config=ANNEALED, overrides=["algo.greedy_episode_share=0.2"])
    assert new.algo.greedy_episode_share == 0.2 and new.algo.total_timesteps == 500
    assert load_run_config(tmp_path) == new
    later = resume(config=new, overrides=["algo.greedy_episode_start_fraction=0.8"])
    assert later.algo.greedy_episode_start_fraction == 0.8 and load_run_config(tmp_path) == later
    new = resume(config=later, overrides=["algo.greedy_episode_start_fraction=0"])
    with pytest.raises(ValueError, match="can change only"):
        resume(config=new, overrides=["algo.target_entropy=-4"])
    with pytest.raises(ValueError, match=r"greedy_episode_share must lie in \[0, 1\)"):
        resume(config=new, overrides=["algo.greedy_episode_share=1"])
    assert load_run_config(tmp_path) == new
    kept = resume(config=new, overrides=["validation.keep_policies=true"])
    assert kept.validation.keep_policies and load_run_config(tmp_path) == kept


def test_a_resumed_run_may_end_its_coloured_noise(tmp_path):
    """Where pink noise ends acts on the episodes still to come, so a resume may set it; the
    colour itself stays refused, and a refusal leaves config.json as it was."""
    pink = replace(ANNEALED, algo=replace(ANNEALED.algo, exploration_noise_exponent=1.0))
    write_json(tmp_path / CONFIG, pink)
    resume = functools.partial(resume_config, tmp_path, step=300, total_timesteps=None)
    new = resume(config=pink, overrides=["algo.exploration_noise_end_fraction=0.5"])
    assert new.algo.exploration_noise_end_fraction == 0.5 and load_run_config(tmp_path) == new
    with pytest.raises(ValueError, match="can change only"):
        resume(config=new, overrides=["algo.exploration_noise_exponent=2"])
    assert load_run_config(tmp_path) == new


def test_a_resumed_run_may_lower_its_late_entropy_target(tmp_path):
    """The late entropy target acts on the update phases still to come, so a fork continued from
    a checkpoint may set it; the target the model was built with stays refused."""
    write_json(tmp_path / CONFIG, ANNEALED)
    resume = functools.partial(resume_config, tmp_path, step=300, total_timesteps=None)
    new = resume(config=ANNEALED, overrides=["algo.target_entropy_late=-4"])
    assert new.algo.target_entropy_late == -4 and load_run_config(tmp_path) == new
    with pytest.raises(ValueError, match="can change only"):
        resume(config=new, overrides=['algo.target_entropy="-4"'])
    assert load_run_config(tmp_path) == new
