"""Validation during training: the record, the best-model choice, its config, and a real run."""

import json
import os
import signal
import threading
from dataclasses import replace

import numpy as np
import pytest

from dasmr.deploy.export import export_policy
from dasmr.envs import DASMRGoalEnv
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.evaluation.metrics import summarize
from dasmr.evaluation.rollout import run_episodes
from dasmr.training.callbacks import Validator
from dasmr.training.config import apply_overrides
from dasmr.training.loading import load_model, load_run_model
from dasmr.training.presets import smoke
from dasmr.training.train import train
from dasmr.training.validation_log import (
    BEST_META,
    BEST_MODEL,
    VALIDATION_CSV,
    ValidationLog,
    ValidationRow,
    kept_index,
    read_validation_rows,
    validation_due,
)

from .test_train import observations


def row(steps: int, sr: float, ae: float = 0.2, collisions: float = 0.0) -> ValidationRow:
    return ValidationRow(steps, float(steps), sr, ae, 0.5, collisions, 0.0)


def test_a_row_beats_another_by_success_then_collisions_then_final_error():
    assert row(1, 50.0).beats(None)
    assert row(2, 60.0, ae=0.5).beats(row(1, 50.0, ae=0.1))
    assert not row(2, 40.0, ae=0.01).beats(row(1, 50.0, ae=0.5))
    assert row(2, 50.0, ae=0.1).beats(row(1, 50.0, ae=0.2))
    assert not row(2, 50.0, ae=0.2).beats(row(1, 50.0, ae=0.2))  # a tie keeps the earlier model
    # At the same success rate the safer actor wins, whatever its final error ...
    assert row(2, 88.0, ae=0.20, collisions=0.0).beats(row(1, 88.0, ae=0.15, collisions=10.0))
    assert not row(2, 88.0, ae=0.10, collisions=4.0).beats(row(1, 88.0, ae=0.30, collisions=2.0))
    # ... but collisions never outweigh success: a higher rate wins even with more of them.
    assert row(2, 90.0, collisions=8.0).beats(row(1, 88.0, collisions=0.0))


def test_the_kept_row_is_the_first_no_later_row_beats():
    rows = [row(1, 50.0), row(2, 80.0, ae=0.3), row(3, 70.0), row(4, 80.0, ae=0.3), row(5, 80.0, ae=0.4)]
    assert kept_index(rows) == 1  # row 4 ties with it and keeps it; rows 3 and 5 are worse
    assert kept_index([*rows, row(6, 80.0, ae=0.1)]) == 5
    assert kept_index(rows[:1]) == 0
    # Another rule ranks the same rows its own way: here the lowest final error.
    assert kept_index(rows, lambda later, best: later.ae_mean < best.ae_mean) == 0
    with pytest.raises(ValueError, match="no validation rows"):
        kept_index([])


def test_log_records_rows_and_restores_to_a_checkpoint(tmp_path):
    log = ValidationLog(tmp_path)
    for r in (row(100, 10.0), row(200, 30.0), row(300, 20.0)):
        if log.add(r):
            log.mark_best(r)
    assert [r.steps for r in log.rows()] == [100, 200, 300]
    assert log.best == row(200, 30.0)
    assert json.loads((tmp_path / BEST_META).read_text())["steps"] == 200

    resumed = ValidationLog(tmp_path)
    resumed.restore(step=150)  # the run resumes from its checkpoint at step 150
    assert [r.steps for r in resumed.rows()] == [100]
    assert resumed.best == row(200, 30.0)  # the saved best model is kept, not forgotten
    assert not resumed.add(row(250, 25.0))
    assert [r.steps for r in read_validation_rows(tmp_path / VALIDATION_CSV)] == [100, 250]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("validation.goal_seed=9527", "algo.seed"),
        ("validation.goal_seed=2024", "unseen"),
        ("validation.every_steps=-1", "validation.every_steps"),
        ("validation.episodes=0", "validation.episodes"),
    ],
)
def test_config_refuses_unusable_validation(override, message):
    with pytest.raises(ValueError, match=message):
        apply_overrides(smoke(), ["algo.seed=9527", override])


def test_run_keeps_its_best_validated_model(smoke_run):
    rows = read_validation_rows(smoke_run / VALIDATION_CSV)
    assert [r.steps for r in rows] == [300, 600]  # every 300 steps; the last one at the end
    best = json.loads((smoke_run / BEST_META).read_text())
    winner = rows[0] if not rows[1].beats(rows[0]) else rows[1]
    assert best == vars(winner)
    assert load_model(smoke_run / BEST_MODEL, "crossq").num_timesteps == winner.steps
    assert load_run_model(smoke_run, best=True).num_timesteps == winner.steps


def test_final_validation_row_is_what_evaluation_measures(smoke_run):
    """The validation rollouts are the evaluation's: same policy export, loop and metrics."""
    config = smoke()
    model = load_run_model(smoke_run)
    env = DASMRGoalEnv(config.env)
    episodes = run_episodes(
        env, export_policy(model, {}), unseen_goals(config.env, 3, config.validation.goal_seed)
    )
    env.close()
    metrics = summarize(episodes)
    last = read_validation_rows(smoke_run / VALIDATION_CSV)[-1]
    assert last.success_rate == metrics["success_rate"]
    assert last.ae_mean == pytest.approx(metrics["ae_mean"], abs=1e-4)


def test_validation_does_not_change_what_is_learned(tmp_path):
    """Validating rolls out a separate env: the training run's actions stay bit-identical."""
    on = apply_overrides(smoke(), ["algo.total_timesteps=400", "validation.every_steps=150"])
    off = apply_overrides(on, ["validation.every_steps=0"])
    a = train(on, tmp_path / "on", progress=False)
    b = train(off, tmp_path / "off", progress=False)
    assert len(read_validation_rows(a.run_dir / VALIDATION_CSV)) == 3  # 150, 300 and the end
    assert not (b.run_dir / VALIDATION_CSV).exists() and not (b.run_dir / BEST_MODEL).exists()
    ma, mb = load_run_model(a.run_dir), load_run_model(b.run_dir)
    for obs in observations(20, seed=5):
        assert np.array_equal(ma.predict(obs, deterministic=True)[0], mb.predict(obs, deterministic=True)[0])
    with pytest.raises(FileNotFoundError, match="validation off"):
        load_run_model(b.run_dir, best=True)


@pytest.mark.parametrize("average", [[], ["validation.average_decay=0.99"]], ids=["current", "and-average"])
def test_background_validation_records_what_in_process_validation_does(tmp_path, average):
    """The worker processes roll out the same actors: same rows (but for their clock), same best
    model; with the average, the final validation rolls the two actors out in two workers."""
    base = apply_overrides(smoke(), ["algo.total_timesteps=400", "validation.every_steps=150", *average])
    configs = {m: apply_overrides(base, [f"validation.in_background={m}"]) for m in ("true", "false")}
    runs = {mode: train(config, tmp_path / mode, progress=False) for mode, config in configs.items()}
    rows = {mode: read_validation_rows(r.run_dir / VALIDATION_CSV) for mode, r in runs.items()}
    assert len(rows["true"]) == 3 * (1 + len(average))
    unclocked = {mode: [replace(r, wall_time_s=0.0) for r in mode_rows] for mode, mode_rows in rows.items()}
    assert unclocked["true"] == unclocked["false"]
    best = {mode: json.loads((r.run_dir / BEST_META).read_text()) for mode, r in runs.items()}
    assert best["true"]["steps"] == best["false"]["steps"]
    models = {mode: load_run_model(r.run_dir, best=True) for mode, r in runs.items()}
    assert models["true"].num_timesteps == best["true"]["steps"]
    for obs in observations(10, seed=3):
        actions = [m.predict(obs, deterministic=True)[0] for m in models.values()]
        assert np.array_equal(*actions)
    assert not (runs["true"].run_dir / Validator.CANDIDATE).exists()  # every snapshot kept or removed


def test_validation_is_due_once_per_window_of_steps():
    assert not validation_due(24_992, 0, 25_000)
    assert validation_due(25_008, 0, 25_000)
    assert not validation_due(49_000, 25_008, 25_000)
    assert validation_due(75_000, 50_132, 25_000)  # resumed at 68,985: still at 75k, not 93,985
    assert validation_due(25_132, 0, 25_000)  # resumed past 25k without a validation: catch up
    assert not validation_due(10**6, 0, 0)  # 0 turns validation off


def test_a_late_start_skips_the_early_windows_and_changes_nothing_else(tmp_path):
    """From ``start_fraction`` of the run on, the rows are those of a run validating throughout:
    the same windows and actors, the same metrics; the final model is the same."""
    throughout = apply_overrides(smoke(), ["algo.total_timesteps=900"])
    late = apply_overrides(throughout, ["validation.start_fraction=0.5"])
    runs = {
        "all": train(throughout, tmp_path / "all", progress=False),
        "late": train(late, tmp_path / "late", progress=False),
    }
    rows = {
        k: [replace(r, wall_time_s=0.0) for r in read_validation_rows(run.run_dir / VALIDATION_CSV)]
        for k, run in runs.items()
    }
    assert [r.steps // 300 for r in rows["all"]] == [1, 2, 3]
    # the window from 300 begins before 450, so is skipped; the one from 600 is not
    assert rows["late"] == rows["all"][1:]
    ma, mb = (load_run_model(run.run_dir) for run in runs.values())
    for obs in observations(10, seed=7):
        assert np.array_equal(ma.predict(obs, deterministic=True)[0], mb.predict(obs, deterministic=True)[0])


def test_resumed_run_validates_on_the_same_grid(tmp_path):
    run_dir = tmp_path / "run"
    train(apply_overrides(smoke(), ["algo.total_timesteps=450"]), run_dir, progress=False)
    train(None, run_dir, resume=True, progress=False, total_timesteps=700)
    steps = [r.steps for r in read_validation_rows(run_dir / VALIDATION_CSV)]
    # every 300 steps and at each end (450, 700): the resumed part's first validation is at
    # 600, where an uninterrupted run has it, not 300 steps after the resume (750 > 700)
    assert [s // 300 for s in steps] == [1, 1, 2, 2], steps
    assert steps[1] == 450 and steps[-1] == 700 and 600 <= steps[2] < 650, steps


def _validator_with_one_in_flight(tmp_path):
    """A background Validator of a smoke model, one validation started and not yet recorded."""
    config = apply_overrides(smoke(), ["validation.episodes=20"])
    run = train(apply_overrides(config, ["algo.total_timesteps=300"]), tmp_path / "run", progress=False)
    validator = Validator(run.run_dir, config.env, config.validation, lambda: 0.0)
    validator.init_callback(load_run_model(run.run_dir))
    validator.validate()
    return validator, len(read_validation_rows(run.run_dir / VALIDATION_CSV))


def _returns_within(fn, seconds: float) -> bool:
    thread = threading.Thread(target=fn, daemon=True)
    thread.start()
    thread.join(seconds)
    return not thread.is_alive()


def test_closing_the_validator_stops_its_worker(tmp_path):
    validator, _ = _validator_with_one_in_flight(tmp_path)
    workers = list(validator._workers)
    assert len(workers) == 1 and workers[0].is_alive()
    assert _returns_within(validator.close, 60), "close() must not wait on the worker forever"
    assert not workers[0].is_alive()
    assert not (validator.run_dir / Validator.CANDIDATE).exists()  # the unfinished one is dropped


def test_a_killed_worker_drops_its_validation_instead_of_hanging(tmp_path):
    validator, rows_before = _validator_with_one_in_flight(tmp_path)
    os.kill(validator._workers[0].pid, signal.SIGKILL)
    with pytest.warns(RuntimeWarning, match="validation worker died"):
        assert _returns_within(validator.wait, 60), "wait() must notice the dead worker"
    assert len(read_validation_rows(validator.run_dir / VALIDATION_CSV)) == rows_before
    assert not (validator.run_dir / Validator.CANDIDATE).exists()
    validator.close()
