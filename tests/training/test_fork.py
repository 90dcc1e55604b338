"""Forking a run at one of its checkpoints: what the fork holds, what it refuses, how it resumes."""

import csv
import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dasmr.configio import write_json
from dasmr.training import fork as fork_module
from dasmr.training.callbacks import kept_policy_path
from dasmr.training.checkpoint import list_checkpoints
from dasmr.training.fork import FORK_META, fork_run
from dasmr.training.loading import load_run_model
from dasmr.training.monitor import CSV_FIELDS, append_row
from dasmr.training.presets import smoke
from dasmr.training.rundir import load_run_config
from dasmr.training.train import train
from dasmr.training.validation_log import FIELDS, read_validation_rows
from tests.training.test_train import _check_continuity, observations

VALIDATED = ((300, "current"), (300, "average"), (600, "current"))


def fake_run(root: Path, best_step: int = 600) -> Path:
    """A run directory with the files a run writes (contents stand-ins), checkpoints at 200 and
    400, progress rows every 100 steps to 600, validations at 300 and 600, its best at
    ``best_step``."""
    run = root / "source"
    run.mkdir()
    write_json(run / "config.json", smoke())
    (run / "versions.json").write_text('{"python": "3.11"}')
    for step in (200, 400):
        folder = run / "checkpoints" / f"step_{step:09d}"
        folder.mkdir(parents=True)
        (folder / "model.zip").write_bytes(b"model %d" % step)
        (folder / "replay_buffer.pkl").write_bytes(b"buffer %d" % step)
        (folder / "meta.json").write_text(json.dumps({"step": step, "log": {}}))
    for episodes, step in enumerate(range(100, 700, 100), start=1):
        row = dict.fromkeys(CSV_FIELDS, 0.0) | {"steps": step, "episodes": episodes}
        append_row(run / "progress.csv", CSV_FIELDS, row)
    for step, actor in VALIDATED:
        row = dict.fromkeys(FIELDS, 1.0) | {"steps": step, "actor": actor, "success_rate": step / 10}
        append_row(run / "validation.csv", FIELDS, row)
        path = kept_policy_path(run, step, actor)
        path.parent.mkdir(exist_ok=True)
        path.write_bytes(b"policy")
    (run / "best.json").write_text(json.dumps({"steps": best_step}))
    (run / "best_model.zip").write_bytes(b"best")
    (run / "model.zip").write_bytes(b"final")
    (run / "tb").mkdir()
    (run / "tb" / "events.out.tfevents.1").write_bytes(b"events")
    return run


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def progress_rows(run: Path, up_to: int) -> list[dict[str, str]]:
    with open(run / "progress.csv", newline="") as handle:
        return [r for r in csv.DictReader(handle) if int(r["steps"]) <= up_to]


def progress_steps(run: Path) -> list[int]:
    return [int(r["steps"]) for r in progress_rows(run, 10**9)]


def test_a_fork_holds_the_run_as_it_stood_at_the_checkpoint(tmp_path):
    source = fake_run(tmp_path)
    before = snapshot(source)
    result = fork_run(source, tmp_path / "fork", 400)
    fork = tmp_path / "fork"
    assert (result.run_dir, result.step, result.has_best_model) == (fork, 400, False)
    assert load_run_config(fork) == smoke()
    assert [c.step for c in list_checkpoints(fork)] == [400]
    assert (fork / "checkpoints" / "step_000000400" / "model.zip").read_bytes() == b"model 400"
    assert progress_steps(fork) == [100, 200, 300, 400]
    assert [(r.steps, r.actor) for r in read_validation_rows(fork / "validation.csv")] == list(VALIDATED[:2])
    assert sorted(p.name for p in (fork / "validated_policies").iterdir()) == [
        "0000300-average.npz",
        "0000300-current.npz",
    ]
    # The best (at 600), the final model and the TensorBoard events are later than the fork.
    for name in ("best.json", "best_model.zip", "model.zip", "tb"):
        assert not (fork / name).exists(), name
    assert json.loads((fork / FORK_META).read_text()) == {"source": str(source.resolve()), "step": 400}
    assert snapshot(source) == before  # the source is only read
    assert not list(tmp_path.glob(".*"))  # no partial folder left


def test_a_forks_settings_are_in_its_config_from_the_start_and_bad_ones_leave_no_fork(tmp_path):
    source = fake_run(tmp_path)
    fork_run(source, tmp_path / "drawn", 400, ["algo.resume_draw=2"])
    assert load_run_config(tmp_path / "drawn") == replace(smoke(), algo=replace(smoke().algo, resume_draw=2))
    assert load_run_config(source) == smoke()
    with pytest.raises(ValueError, match="a resumed run can change only"):
        fork_run(source, tmp_path / "refused", 400, ["algo.seed=3"])
    assert not (tmp_path / "refused").exists() and not list(tmp_path.glob(".*"))


def test_a_best_model_validated_before_the_fork_comes_with_it(tmp_path):
    source = fake_run(tmp_path, best_step=300)
    assert fork_run(source, tmp_path / "fork").has_best_model  # the newest checkpoint: 400
    assert (tmp_path / "fork" / "best_model.zip").read_bytes() == b"best"
    assert json.loads((tmp_path / "fork" / "best.json").read_text()) == {"steps": 300}


def test_a_step_without_a_kept_checkpoint_is_refused_with_the_kept_steps(tmp_path):
    source = fake_run(tmp_path)
    with pytest.raises(ValueError, match=r"steps 200, 400, not at 600.*log.keep_checkpoints"):
        fork_run(source, tmp_path / "fork", 600)
    assert not (tmp_path / "fork").exists()


def test_an_existing_destination_is_never_overwritten(tmp_path):
    source = fake_run(tmp_path)
    dest = tmp_path / "taken"
    dest.mkdir()
    (dest / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="new directory"):
        fork_run(source, dest, 200)
    assert snapshot(dest) == {"notes.txt": b"mine"}


def test_no_run_or_no_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a dasmr run directory"):
        fork_run(tmp_path, tmp_path / "fork")
    source = fake_run(tmp_path)
    shutil.rmtree(source / "checkpoints")
    with pytest.raises(FileNotFoundError, match="no complete checkpoint"):
        fork_run(source, tmp_path / "fork")


def test_a_failed_copy_leaves_no_fork_and_a_killed_one_is_cleared(tmp_path, monkeypatch):
    source = fake_run(tmp_path)
    stale = tmp_path / ".fork.partial"
    stale.mkdir()
    (stale / "half.bin").write_bytes(b"x")

    def broken_copytree(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(fork_module.shutil, "copytree", broken_copytree)
    with pytest.raises(OSError, match="disk full"):
        fork_run(source, tmp_path / "fork", 400)
    assert not (tmp_path / "fork").exists() and not stale.exists()


def test_forks_of_one_checkpoint_resume_alike_and_continue_the_run(smoke_run, tmp_path):
    step = list_checkpoints(smoke_run)[0].step
    assert step < 600
    forks = [tmp_path / "a", tmp_path / "b"]
    for fork in forks:
        fork_run(smoke_run, fork, step)
    for fork, keep in zip(forks, ("false", "true"), strict=True):
        result = train(
            None, fork, resume=True, progress=False, overrides=[f"validation.keep_policies={keep}"]
        )
        assert result.finished and result.steps == 600
        _check_continuity(fork, 600)
    # The past is the source's; the continuation the same in both forks (the setting changed
    # only whether validated actors are written).
    past = progress_rows(smoke_run, step)
    assert past and progress_rows(forks[0], step) == past == progress_rows(forks[1], step)
    later = [{k: v for k, v in r.items() if k != "wall_time_s"} for f in forks for r in progress_rows(f, 600)]
    assert later[: len(later) // 2] == later[len(later) // 2 :]
    assert load_run_config(forks[1]).validation.keep_policies
    assert kept_policy_path(forks[1], 600, "current").is_file()
    a, b = (load_run_model(f) for f in forks)
    for obs in observations(10, seed=5):
        assert np.array_equal(a.predict(obs, deterministic=True)[0], b.predict(obs, deterministic=True)[0])


def test_a_fork_given_another_draw_continues_with_other_random_streams(smoke_run, tmp_path):
    step = list_checkpoints(smoke_run)[0].step
    forks = [tmp_path / "draw0", tmp_path / "draw1"]
    for fork, draw in zip(forks, (0, 1), strict=True):
        fork_run(smoke_run, fork, step)
        assert train(None, fork, resume=True, progress=False, overrides=[f"algo.resume_draw={draw}"]).finished
        _check_continuity(fork, 600)
    assert progress_rows(forks[0], step) == progress_rows(forks[1], step) == progress_rows(smoke_run, step)
    assert load_run_config(forks[1]).algo.resume_draw == 1
    # Same settings, same past: where forks of one draw act alike (the test above), these differ.
    a, b = (load_run_model(f) for f in forks)
    actions = [
        (a.predict(o, deterministic=True)[0], b.predict(o, deterministic=True)[0])
        for o in observations(10, seed=5)
    ]
    assert not all(np.array_equal(x, y) for x, y in actions)
