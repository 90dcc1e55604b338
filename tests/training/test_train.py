"""End-to-end training: smoke preset, save/load, determinism, kill-and-resume, a learning test."""

import csv
import functools
import itertools
import os
import pickle
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from dasmr.envs import DASMRGoalEnv, EnvConfig
from dasmr.training.checkpoint import latest_checkpoint, list_checkpoints
from dasmr.training.config import AlgoConfig, LogConfig, NetworkConfig, RunConfig, apply_overrides
from dasmr.training.loading import load_model, load_run_model
from dasmr.training.presets import smoke
from dasmr.training.rundir import load_run_config
from dasmr.training.train import TRUNCATION_WARNING, train
from dasmr.training.validation_log import VALIDATION_CSV, read_validation_rows


def observations(n: int, seed: int = 0) -> list[dict[str, np.ndarray]]:
    env = DASMRGoalEnv()
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        out.append(obs)
        obs, *_ = env.step(rng.uniform(-1, 1, 2))
    env.close()
    return out


def test_smoke_run_writes_everything(smoke_run):
    for name in ("config.json", "versions.json", "model.zip", "progress.csv"):
        assert (smoke_run / name).is_file(), name
    assert any((smoke_run / "tb").rglob("events.out.tfevents*"))
    assert load_run_config(smoke_run) == smoke()
    with open(smoke_run / "progress.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [int(r["episodes"]) for r in rows] == list(range(1, len(rows) + 1))
    assert int(rows[-1]["steps"]) == 600


def test_train_leaves_no_tensorboard_writer_running(tmp_path):
    from tensorboard.summary.writer.event_file_writer import _AsyncWriterThread

    def writers() -> set[threading.Thread]:
        return {t for t in threading.enumerate() if isinstance(t, _AsyncWriterThread) and t.is_alive()}

    before = writers()
    train(smoke(), tmp_path / "run", progress=False)
    assert writers() <= before


def test_saved_model_reloads_without_buffer_and_predicts_identically(smoke_run):
    model = load_run_model(smoke_run)  # no env, no replay buffer
    assert model.replay_buffer.buffer_size == 1
    checkpoint = latest_checkpoint(smoke_run)
    again = load_model(checkpoint.model_path, "crossq")
    for obs in observations(20):
        a, _ = model.predict(obs, deterministic=True)
        b, _ = again.predict(obs, deterministic=True)
        assert a.shape == (2,) and np.array_equal(a, b)


def test_existing_run_is_never_overwritten(smoke_run):
    before = (smoke_run / "model.zip").stat().st_mtime_ns
    with pytest.raises(FileExistsError, match="--resume"):
        train(smoke(), smoke_run, progress=False)
    assert (smoke_run / "model.zip").stat().st_mtime_ns == before


def test_two_seeded_runs_give_identical_actions(tmp_path):
    config = apply_overrides(smoke(), ["algo.total_timesteps=400"])
    a = train(config, tmp_path / "a", progress=False)
    b = train(config, tmp_path / "b", progress=False)
    ma, mb = load_run_model(a.run_dir), load_run_model(b.run_dir)
    for obs in observations(20, seed=3):
        assert np.array_equal(ma.predict(obs, deterministic=True)[0], mb.predict(obs, deterministic=True)[0])


def _start(run_dir: Path, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "dasmr.cli", "train", "--no-progress", *extra]
    if "--resume" not in extra:
        cmd += [
            "--preset",
            "smoke",
            "--run-dir",
            str(run_dir),
            "--set",
            "algo.total_timesteps=1500",
            "--set",
            "log.checkpoint_every_steps=300",
        ]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def _wait_for_checkpoint(run_dir: Path, process: subprocess.Popen, timeout_s: float = 240) -> None:
    deadline = time.monotonic() + timeout_s
    while latest_checkpoint(run_dir) is None:
        assert process.poll() is None, process.stdout.read().decode()
        assert time.monotonic() < deadline, "no checkpoint appeared"
        time.sleep(0.2)


def _check_continuity(run_dir: Path, total: int) -> None:
    with open(run_dir / "progress.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    steps = [int(r["steps"]) for r in rows]
    assert steps == sorted(set(steps)), "CSV steps repeat or go backwards"
    assert [int(r["episodes"]) for r in rows] == list(range(1, len(rows) + 1)), "CSV has gaps"
    last = latest_checkpoint(run_dir)
    assert last.step == total
    assert load_model(last.model_path, "crossq").num_timesteps == total
    with open(last.buffer_path, "rb") as handle:
        buffer = pickle.load(handle)
    assert buffer.size() == total  # every step stored once
    validated = [r.steps for r in read_validation_rows(run_dir / VALIDATION_CSV)]
    assert validated == sorted(set(validated)) and validated[-1] == total, validated


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_run_resumes_without_gaps_or_duplicates(tmp_path, sig):
    run_dir = tmp_path / "run"
    first = _start(run_dir)
    _wait_for_checkpoint(run_dir, first)
    os.kill(first.pid, sig)
    code = first.wait(timeout=120)
    output = first.stdout.read().decode()
    if sig == signal.SIGINT:
        assert code == 130, output
        assert "resume with" in output
    stopped_at = latest_checkpoint(run_dir).step
    assert 0 < stopped_at < 1500
    second = _start(run_dir, "--resume", str(run_dir))
    code = second.wait(timeout=400)
    output = second.stdout.read().decode()
    assert code == 0, output
    assert TRUNCATION_WARNING not in output  # the resumed episode is closed silently
    assert (run_dir / "model.zip").is_file()
    _check_continuity(run_dir, 1500)


def success_count(model, env_config: EnvConfig, episodes: int, seed: int) -> int:
    env = DASMRGoalEnv(env_config)
    successes = 0
    obs, _ = env.reset(seed=seed)
    for _ in range(episodes):
        for _ in range(env_config.max_episode_steps):
            obs, _, terminated, truncated, info = env.step(model.predict(obs, deterministic=True)[0])
            if terminated or truncated:
                break
        successes += info["is_success"]
        obs, _ = env.reset()
    env.close()
    return successes


class RandomPolicy:
    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)

    def predict(self, obs, deterministic=True):
        return self.rng.uniform(-1, 1, 2), None


def test_pipeline_learns_near_goals(tmp_path):
    """CrossQ + HER on goals 0.3-0.7 m ahead must clearly beat chance within minutes.

    Random actions move the robot about 0.1 m in 100 steps (the wheel ramps integrate white noise
    away), so chance is nil here; a working pipeline (reward, HER relabelling, kinematics) learns to
    drive there in a few thousand steps. How many it reaches after so few steps depends on the
    seed and on the CPU (XLA's arithmetic differs between machines: seed 1 reached 10/30 or more
    at 10,000 steps on the Intel machines, 5/30 on session 18's AMD one), so two seeds train
    15,000 steps and their pooled successes must reach the third of the goals asked of one before.
    """
    env_config = EnvConfig(goal_x_range_m=(0.3, 0.7), goal_y_range_m=(-0.15, 0.15), max_episode_steps=100)
    chance = success_count(RandomPolicy(), env_config, 30, seed=12345)
    learned = {}
    for seed in (1, 2):
        config = RunConfig(
            env=env_config,
            algo=AlgoConfig(total_timesteps=15_000, learning_starts=300, buffer_size=20_000, seed=seed),
            networks=NetworkConfig(actor_units=(64, 64), critic_units=(256, 256)),
            log=LogConfig(checkpoint_every_steps=100_000),
        )
        # About 3.5 minutes per seed on a 2-core machine; not asserted: timed tests lie on a
        # shared machine.
        result = train(config, tmp_path / f"learn-s{seed}", progress=False)
        learned[seed] = success_count(load_run_model(result.run_dir), env_config, 30, seed=12345)
    assert chance <= 2
    reached = sum(learned.values())
    assert reached >= 20, f"near goals reached, of 30 per seed: {learned} (random actions: {chance}/30)"


def test_resume_before_any_checkpoint_starts_over_cleanly(tmp_path):
    run_dir = tmp_path / "run"
    config = apply_overrides(smoke(), ["algo.total_timesteps=300", "log.checkpoint_every_steps=10000"])
    from dasmr.training.rundir import create_run_dir

    create_run_dir(run_dir, config, force=False)
    (run_dir / "progress.csv").write_text("steps,episodes\n100,1\n")  # rows of a killed run
    result = train(None, run_dir, resume=True, progress=False)
    assert result.finished and result.steps == 300
    with open(run_dir / "progress.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [int(r["episodes"]) for r in rows] == list(range(1, len(rows) + 1))


def test_a_finished_run_trains_on_to_a_new_total(tmp_path):
    config = apply_overrides(smoke(), ["algo.total_timesteps=400"])
    run_dir = tmp_path / "run"
    assert train(config, run_dir, progress=False).steps == 400
    with pytest.raises(ValueError, match="must be larger"):
        train(None, run_dir, resume=True, progress=False, total_timesteps=400)
    result = train(None, run_dir, resume=True, progress=False, total_timesteps=600)
    assert result.finished and result.steps == 600
    assert load_run_config(run_dir).algo.total_timesteps == 600
    assert load_run_model(run_dir).num_timesteps == 600
    assert (run_dir / "model_step_400.zip").is_file()  # the earlier final model is kept
    with open(run_dir / "progress.csv", newline="") as handle:
        episodes = [int(r["episodes"]) for r in csv.DictReader(handle)]
    assert episodes == list(range(1, len(episodes) + 1)) and len(episodes) >= 5


@pytest.mark.parametrize("hold", [1, 4])
def test_exploration_noise_is_held_for_the_configured_steps(tmp_path, hold):
    """With hold > 1 the stochastic actor reuses one noise draw until SB3 asks for a new one."""
    from dasmr.training.train import build_model, make_env

    config = apply_overrides(
        smoke(), ["algo.train_freq=8", "algo.gradient_steps=8", f"algo.exploration_hold_steps={hold}"]
    )
    model = build_model(config, make_env(config), tmp_path)
    assert model.sde_sample_freq == (hold if hold > 1 else -1)
    assert model.use_sde_at_warmup == (hold > 1)
    obs = observations(1)[0]
    first, _ = model.predict(obs, deterministic=False)
    again, _ = model.predict(obs, deterministic=False)
    model.actor.reset_noise()
    redrawn, _ = model.predict(obs, deterministic=False)
    # Held: the same observation gives the same noisy action until the noise is redrawn.
    assert np.array_equal(first, again) == (hold > 1)
    assert not np.array_equal(first, redrawn)


@pytest.mark.parametrize("hold", [1, 4])
def test_warmup_actions_are_held_for_the_configured_steps(tmp_path, hold):
    """Before learning_starts each uniform random action is repeated for ``hold`` steps; from
    learning_starts on the actor samples afresh every step."""
    from dasmr.training.train import build_model, make_env

    config = apply_overrides(smoke(), [f"algo.warmup_hold_steps={hold}"])
    model = build_model(config, make_env(config), tmp_path)
    starts = config.algo.learning_starts
    actions = []
    for step in range(12):
        model.num_timesteps = step
        action, buffer_action = model._sample_action(starts)
        assert np.array_equal(action, buffer_action)  # the action box is [-1, 1] already
        actions.append(action)
    blocks = [actions[i : i + hold] for i in range(0, 12, hold)]
    assert all(np.array_equal(a, block[0]) for block in blocks for a in block)
    assert all(not np.array_equal(x[0], y[0]) for x, y in itertools.pairwise(blocks))
    model._last_obs = {key: value[None] for key, value in observations(1)[0].items()}
    model.num_timesteps = starts
    first, _ = model._sample_action(starts)
    model.num_timesteps = starts + 1
    second, _ = model._sample_action(starts)
    assert not np.array_equal(first, second)


def test_warmup_hold_and_held_exploration_noise_exclude_each_other():
    with pytest.raises(ValueError, match="set one of them"):
        apply_overrides(
            smoke(), ["algo.train_freq=4", "algo.warmup_hold_steps=4", "algo.exploration_hold_steps=4"]
        )


@pytest.mark.parametrize(("setting", "expected"), [("auto", -2.0), ("-6", -6.0)])
def test_target_entropy_reaches_the_model(tmp_path, setting, expected):
    from dasmr.training.train import build_model, make_env

    config = apply_overrides(smoke(), [f'algo.target_entropy="{setting}"'])
    model = build_model(config, make_env(config), tmp_path)
    assert model.target_entropy == pytest.approx(expected)  # "auto": minus the 2 action dimensions


def test_a_late_entropy_target_steers_the_coefficient_from_its_step(tmp_path, monkeypatch):
    """Update phases before the late step keep SBX's target (-2), those from it on use the late
    one, and the coefficient learned then falls below that of the same run without it (the two
    are identical up to the step). The saved model keeps its own target."""
    from sbx import CrossQ

    targets: list[tuple[int, float]] = []
    sbx_train = CrossQ.train

    def recording(self, gradient_steps, batch_size):
        targets.append((self.num_timesteps, float(self.target_entropy)))
        sbx_train(self, gradient_steps, batch_size)

    monkeypatch.setattr(CrossQ, "train", recording)
    coefficients = {}
    for name, late in (("plain", []), ("late", ["algo.target_entropy_late=-8"])):
        targets.clear()
        train(apply_overrides(smoke(), late), tmp_path / name, progress=False)
        model = load_run_model(tmp_path / name)
        assert model.target_entropy == pytest.approx(-2.0)
        coefficients[name] = float(model.ent_coef_state.apply_fn({"params": model.ent_coef_state.params}))
        if late:
            assert targets and all(t == (-8.0 if step >= 300 else -2.0) for step, t in targets)
            assert {t for _, t in targets} == {-2.0, -8.0}
        else:
            assert {t for _, t in targets} == {-2.0}
    assert coefficients["late"] < coefficients["plain"]


def test_a_run_stopped_at_a_step_validates_there_and_resumes_as_one_run(tmp_path):
    """The stop of a population's selection step: a checkpoint and a validation at the first
    rollout start from that step, no final model; the resume validates on the same grid."""
    from dasmr.training.callbacks import StopOnSignal

    run_dir = tmp_path / "run"
    stopped = train(smoke(), run_dir, progress=False, stop_at_step=300)  # validated every 300
    assert not stopped.finished and stopped.stop_reason == StopOnSignal.STEP_REACHED
    assert stopped.steps == latest_checkpoint(run_dir).step == 300
    assert [r.steps for r in read_validation_rows(run_dir / VALIDATION_CSV)] == [300]
    assert not (run_dir / "model.zip").exists()
    resumed = train(None, run_dir, resume=True, progress=False)
    assert resumed.finished and resumed.steps == smoke().algo.total_timesteps
    assert [r.steps for r in read_validation_rows(run_dir / VALIDATION_CSV)] == [300, 600]


def _train_then_resume(run_dir: Path, overrides: list[str], records: list) -> list:
    """The smoke preset trained to 400 steps into ``run_dir``, then resumed to 800 with
    ``overrides``: returns what ``records`` held after the first 400 steps, and leaves it holding
    what the resumed steps added."""
    train(apply_overrides(smoke(), ["algo.total_timesteps=400"]), run_dir, progress=False)
    first = list(records)
    records.clear()
    train(None, run_dir, resume=True, progress=False, total_timesteps=800, overrides=overrides)
    return first


def test_a_late_discount_reaches_the_critic_update_from_its_step(tmp_path, monkeypatch):
    """Update phases before the late step hand SBX's jitted update the model's gamma (0.99) as
    their discounts, those from it on ``gamma_late``; a resume may switch it on; the saved model
    keeps its own gamma, and the config records both."""
    from sbx import CrossQ

    discounts: list[tuple[int, float, float]] = []
    sbx_jitted = CrossQ._train

    def recording(self, *args, **kwargs):
        data = args[2]
        values = np.unique(np.asarray(data.discounts))
        assert values.size == 1  # one discount for the whole phase
        discounts.append((self.num_timesteps, float(self.gamma), float(values[0])))
        return sbx_jitted(*args, **kwargs)

    # SBX calls its static jitted update as self._train(...): a plain function here sees self.
    monkeypatch.setattr(CrossQ, "_train", recording)
    run_dir = tmp_path / "run"
    late = ["algo.gamma_late=0.997", "algo.gamma_late_start_fraction=0.625"]
    first = _train_then_resume(run_dir, late, discounts)
    assert first and {round(d, 6) for _, _, d in first} == {0.99}
    assert discounts
    for step, gamma, discount in discounts:
        assert step >= 400
        assert gamma == pytest.approx(0.997 if step >= 500 else 0.99)
        assert discount == pytest.approx(gamma)
    assert {round(d, 6) for _, _, d in discounts} == {0.99, 0.997}
    assert load_run_model(run_dir).gamma == pytest.approx(0.99)
    config = load_run_config(run_dir)
    assert (config.algo.gamma, config.algo.gamma_late) == (0.99, 0.997)


def _record_pessimism_phases(monkeypatch) -> list[tuple[int, float, type | None, type]]:
    """Each CrossQ update phase from now on, as (step, the model's pessimism, the subclass whose
    jitted loop it runs or None for SBX's own, the model's class)."""
    from sbx import CrossQ

    phases: list[tuple[int, float, type | None, type]] = []
    sbx_train = CrossQ.train

    def recording(self, gradient_steps, batch_size):
        loop = self.__dict__.get("_train")
        variant = loop.__self__ if loop else None
        phases.append((self.num_timesteps, self.critic_target_pessimism, variant, type(self)))
        sbx_train(self, gradient_steps, batch_size)

    monkeypatch.setattr(CrossQ, "train", recording)
    return phases


def test_a_run_long_critic_target_pessimism_reaches_every_update(tmp_path, monkeypatch):
    """A pessimism set for the whole run: from the first update on, every phase runs the jitted
    loop of the subclass bootstrapping from the blend, never SBX's own minimum."""
    from dasmr.training.critic_target import with_pessimism

    phases = _record_pessimism_phases(monkeypatch)
    run_dir = tmp_path / "run"
    train(apply_overrides(smoke(), ["algo.critic_target_pessimism=0.5"]), run_dir, progress=False)
    assert phases and phases[0][0] <= smoke().algo.learning_starts + smoke().algo.train_freq
    assert all(p == 0.5 and variant is with_pessimism(trained, 0.5) for _, p, variant, trained in phases)
    config = load_run_config(run_dir)
    assert (config.algo.critic_target_pessimism, config.algo.critic_target_pessimism_late) == (0.5, None)


def test_a_late_critic_target_pessimism_reaches_the_update_from_its_step(tmp_path, monkeypatch):
    """Update phases before the late step run SBX's own update (the critics' minimum), those from
    it on the jitted loop of the subclass bootstrapping from their mean; a resume may switch it
    on; the saved model does not keep it, and the config records it."""
    from dasmr.training.critic_target import with_pessimism

    phases = _record_pessimism_phases(monkeypatch)
    run_dir = tmp_path / "run"
    late = ["algo.critic_target_pessimism_late=0", "algo.critic_target_pessimism_late_start_fraction=0.625"]
    first = _train_then_resume(run_dir, late, phases)
    assert first and all(p == 1.0 and variant is None for _, p, variant, _ in first)
    assert phases and phases[0][0] < 500 <= phases[-1][0]
    for step, pessimism, variant, trained in phases:
        if step >= 500:
            assert pessimism == 0.0 and variant is with_pessimism(trained, 0.0)
        else:
            assert pessimism == 1.0 and variant is None
    model = load_run_model(run_dir)
    assert "critic_target_pessimism" not in vars(model) and "critic_target_pessimism_late" not in vars(model)
    config = load_run_config(run_dir)
    assert (config.algo.critic_target_pessimism, config.algo.critic_target_pessimism_late) == (1.0, 0.0)


def test_a_late_number_of_relabelled_goals_sets_each_batch_from_its_step(tmp_path, monkeypatch):
    """Batches sampled before the late step relabel SB3's share for the run's 16 goals (60 of the
    smoke preset's 64), those from it on the share for ``her.n_sampled_goal_late`` (1 goal: 32 of
    64); a resume may switch it on; the buffer the checkpoint saves keeps its own share."""
    from sbx import CrossQ

    from dasmr.training.her_buffer import SafetyHerReplayBuffer

    step = [0]
    relabelled: list[tuple[int, int]] = []
    sbx_train = CrossQ.train
    virtual_samples = SafetyHerReplayBuffer._get_virtual_samples

    def noting_the_step(self, gradient_steps, batch_size):
        step[0] = self.num_timesteps
        sbx_train(self, gradient_steps, batch_size)

    def recording(self, batch_indices, env_indices, env=None):
        relabelled.append((step[0], len(batch_indices)))
        return virtual_samples(self, batch_indices, env_indices, env)

    monkeypatch.setattr(CrossQ, "train", noting_the_step)
    monkeypatch.setattr(SafetyHerReplayBuffer, "_get_virtual_samples", recording)
    run_dir = tmp_path / "run"
    late = ["her.n_sampled_goal_late=1", "her.n_sampled_goal_late_start_fraction=0.625"]
    first = _train_then_resume(run_dir, late, relabelled)
    assert first and {n for _, n in first} == {60}
    assert relabelled and all(n == (32 if at >= 500 else 60) for at, n in relabelled)
    assert {n for _, n in relabelled} == {32, 60}
    with latest_checkpoint(run_dir).buffer_path.open("rb") as saved:
        assert pickle.load(saved).her_ratio == pytest.approx(16 / 17)
    config = load_run_config(run_dir)
    assert (config.her.n_sampled_goal, config.her.n_sampled_goal_late) == (16, 1)


def _step_sizes(model) -> tuple[float, float]:
    return tuple(
        float(state.opt_state.hyperparams["learning_rate"])
        for state in (model.policy.actor_state, model.policy.qf_state)
    )


def test_learning_rate_anneals_in_crossq_and_across_a_resume(tmp_path):
    from dasmr.training.algorithms import ScheduledCrossQ
    from dasmr.training.train import build_model, make_env

    config = apply_overrides(smoke(), ["algo.total_timesteps=400", "algo.learning_rate_final=3e-5"])
    fresh = build_model(config, make_env(config), tmp_path / "tb")
    assert isinstance(fresh, ScheduledCrossQ) and _step_sizes(fresh) == pytest.approx((3e-4, 3e-4))
    constant = build_model(smoke(), make_env(smoke()), tmp_path / "tb")
    assert not isinstance(constant, ScheduledCrossQ)  # the presets' runs stay plain SBX CrossQ

    run_dir = tmp_path / "run"
    train(config, run_dir, progress=False)
    extend = functools.partial(train, None, run_dir, resume=True, progress=False, total_timesteps=800)
    with pytest.raises(ValueError, match="would raise the step size at step 400"):
        extend()  # the anneal re-read over 800 steps: refused unless its start is set
    extend(overrides=["algo.learning_rate_anneal_start_fraction=0"])  # anneals over 800 now
    checkpoints = list_checkpoints(run_dir)
    assert [c.step for c in checkpoints] == [600, 800]

    def rate(step: int, total: int) -> float:  # after the update phase at ``step``
        return 3e-4 + (3e-5 - 3e-4) * step / total

    mid = load_model(checkpoints[0].model_path, "crossq")
    assert _step_sizes(mid) == pytest.approx((rate(600, 800),) * 2, rel=1e-5)
    end = load_run_model(run_dir)
    assert _step_sizes(end) == pytest.approx((3e-5, 3e-5), rel=1e-5)
    assert np.isfinite(end.predict(observations(1)[0], deterministic=True)[0]).all()


def test_a_constant_rate_run_anneals_when_resumed_with_a_schedule(tmp_path):
    """A finished plain-CrossQ run trained on with an anneal: its Adam moments carry over."""
    import jax

    from dasmr.training.algorithms import ScheduledCrossQ
    from dasmr.training.loading import NO_BUFFER

    run_dir = tmp_path / "run"
    train(apply_overrides(smoke(), ["algo.total_timesteps=400"]), run_dir, progress=False)
    resume = functools.partial(train, None, run_dir, resume=True, progress=False)
    before = load_run_model(run_dir)
    config_before = (run_dir / "config.json").read_text()
    with pytest.raises(ValueError, match="can change only algo"):
        resume(total_timesteps=800, overrides=["algo.gamma=0.9"])
    with pytest.raises(ValueError, match="learning_rate_anneal_start_fraction must lie in"):
        resume(overrides=["algo.learning_rate_final=3e-5", "algo.learning_rate_anneal_start_fraction=1"])
    assert (run_dir / "config.json").read_text() == config_before  # refused before writing
    assert (run_dir / "model.zip").is_file()

    schedule = ["algo.learning_rate_final=3e-5", "algo.learning_rate_anneal_start_fraction=0.5"]
    checkpoint = latest_checkpoint(run_dir)
    loaded = ScheduledCrossQ.load(checkpoint.model_path, custom_objects=NO_BUFFER)
    plain = load_model(checkpoint.model_path, "crossq").policy.actor_state.opt_state
    wrapped = loaded.policy.actor_state.opt_state
    assert not hasattr(plain, "hyperparams") and hasattr(wrapped, "hyperparams")
    for a, b in zip(jax.tree.leaves(plain), jax.tree.leaves(wrapped.inner_state), strict=True):
        assert np.array_equal(a, b)  # moments and step count, unchanged

    result = resume(total_timesteps=800, overrides=schedule)
    assert result.finished and result.steps == 800
    resumed = load_run_config(run_dir).algo
    assert (resumed.learning_rate_final, resumed.learning_rate_anneal_start_fraction) == (3e-5, 0.5)
    mid = load_model(list_checkpoints(run_dir)[-2].model_path, "crossq")  # at 600: halfway down
    assert _step_sizes(mid) == pytest.approx((1.65e-4, 1.65e-4), rel=1e-5)
    assert _step_sizes(load_run_model(run_dir)) == pytest.approx((3e-5, 3e-5), rel=1e-5)
    assert before.num_timesteps == 400 and (run_dir / "model_step_400.zip").is_file()
    with pytest.raises(ValueError, match="cannot be switched back to a constant"):
        resume(
            total_timesteps=900,
            overrides=["algo.learning_rate_final=null", "algo.learning_rate_anneal_start_fraction=0"],
        )


def test_sac_runs_anneal_with_sbx_own_schedule(tmp_path):
    overrides = ["algo.algorithm=sac", "algo.total_timesteps=400", "algo.learning_rate_final=3e-5"]
    run_dir = tmp_path / "run"
    train(apply_overrides(smoke(), overrides), run_dir, progress=False)
    model = load_run_model(run_dir)
    assert _step_sizes(model) == pytest.approx((3e-5, 3e-5), rel=1e-5)  # started at 3e-4
