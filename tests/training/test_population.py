"""Populations: cores shared out, members planned and checked, the best validated run chosen, a
real two-seed population stopped by Ctrl-C and resumed, and three seeds sharing two cores."""

import csv
import json
import os
import signal
import threading
from dataclasses import replace

import pytest

from dasmr.training.checkpoint import latest_checkpoint
from dasmr.training.population import (
    POPULATION_JSON,
    STOPPED,
    Member,
    MemberFailedError,
    assign_cores,
    check_exit_codes,
    draw_members,
    member_dir,
    plan_members,
    recorded_selection,
    select_member,
    train_population,
    write_draws,
    write_selection,
)
from dasmr.training.presets import smoke
from dasmr.training.rundir import create_run_dir, load_run_config
from dasmr.training.validation_log import BEST_META, ValidationRow
from tests.training.test_fork import fake_run

TWO_CORES = len(os.sched_getaffinity(0)) >= 2


def best(run_dir, sr: float, collisions: float = 0.0, ae: float = 0.2, steps: int = 100):
    run_dir.mkdir(parents=True, exist_ok=True)
    row = ValidationRow(steps, 1.0, sr, ae, 0.5, collisions, 0.0)
    (run_dir / BEST_META).write_text(json.dumps(vars(row)))
    return run_dir


def test_cores_are_split_into_even_consecutive_groups():
    assert assign_cores(2, [0, 1]) == [(0,), (1,)]
    assert assign_cores(2, [0, 1, 2, 3, 4]) == [(0, 1, 2), (3, 4)]
    assert assign_cores(3, [4, 5, 6, 7, 8, 9, 10]) == [(4, 5, 6), (7, 8), (9, 10)]
    with pytest.raises(ValueError, match="give at most 1 seeds"):
        assign_cores(2, [0])


def test_more_seeds_than_cores_share_them_single_threaded(tmp_path):
    three = plan_members(smoke(), tmp_path, [1, 2, 3], [0, 1])
    assert [(m.cores, m.shared, m.single_threaded) for m in three] == [((0, 1), True, True)] * 3
    two = plan_members(smoke(), tmp_path, [1, 2], [0, 1])
    assert [(m.cores, m.shared, m.single_threaded) for m in two] == [((0,), False, True), ((1,), False, True)]
    # A member with cores of its own lets XLA use them all.
    four_cores = plan_members(smoke(), tmp_path, [1, 2], [0, 1, 2, 3])
    assert [m.single_threaded for m in four_cores] == [False, False]


def test_members_get_their_seed_directory_and_cores(tmp_path):
    config = smoke()
    members = plan_members(config, tmp_path, [7, 3], [0, 1])
    assert [m.seed for m in members] == [7, 3]
    assert [m.run_dir for m in members] == [tmp_path / "run-s7", tmp_path / "run-s3"]
    assert [m.cores for m in members] == [(0,), (1,)]
    # Only the seed differs from the config asked for.
    assert members[0].config == replace(config, algo=replace(config.algo, seed=7))


@pytest.mark.parametrize(("seeds", "message"), [([5], "two or more seeds"), ([5, 5], "must differ")])
def test_bad_seed_lists_are_refused(tmp_path, seeds, message):
    with pytest.raises(ValueError, match=message):
        plan_members(smoke(), tmp_path, seeds, [0, 1])


def test_a_population_needs_validation(tmp_path):
    config = smoke()
    config = replace(config, validation=replace(config.validation, every_steps=0))
    with pytest.raises(ValueError, match="leave validation on"):
        plan_members(config, tmp_path, [1, 2], [0, 1])


def test_a_selection_step_must_follow_a_validation_and_come_before_the_end(tmp_path):
    config = smoke()  # 600 steps, validated every 300 from the start
    late = replace(
        config,
        algo=replace(config.algo, total_timesteps=1200),
        validation=replace(config.validation, start_fraction=0.6),  # from 720: the window at 900
    )
    assert len(plan_members(config, tmp_path, [1, 2], [0, 1], select_at_step=300)) == 2
    assert len(plan_members(late, tmp_path, [1, 2], [0, 1], select_at_step=900)) == 2
    for cfg, step, first in ((config, 299, 300), (config, 600, 300), (late, 600, 900)):
        with pytest.raises(ValueError, match=rf"selection step {step} must lie from .* \(step {first}\)"):
            plan_members(cfg, tmp_path, [1, 2], [0, 1], select_at_step=step)


@pytest.mark.parametrize(
    ("draws", "select_at_step", "message"),
    [
        (0, 300, "draws must be a positive integer"),
        (2, None, "give the selection step too"),
        (3, 300, "3 draws need at least 3 CPU cores"),
    ],
)
def test_bad_draws_are_refused_before_any_training(tmp_path, draws, select_at_step, message):
    with pytest.raises(ValueError, match=message):
        plan_members(smoke(), tmp_path, [1, 2], [0, 1], select_at_step, draws)
    assert not any(tmp_path.iterdir())


def test_draws_fork_the_pick_where_it_stopped_for_the_selection(tmp_path):
    pick = fake_run(tmp_path)  # checkpoints at 200 and 400
    with pytest.raises(ValueError, match=r"checkpoints at steps \[200, 400\] from there on"):
        draw_members(pick, 2, 200, [0, 1])  # it trained on past a selection at 200
    assert sorted(p.name for p in tmp_path.iterdir()) == ["source"]  # no fork made
    runs = draw_members(pick, 2, 400, [0, 1])
    fork = tmp_path / "source-d1"
    assert [(r.run_dir, r.cores, r.config.algo.resume_draw) for r in runs] == [
        (pick, (0,), 0),
        (fork, (1,), 1),
    ]
    assert json.loads((fork / "fork.json").read_text())["step"] == 400
    assert load_run_config(fork) == replace(smoke(), algo=replace(smoke().algo, resume_draw=1))
    assert [r.label for r in runs] == [f"seed {smoke().algo.seed}", f"seed {smoke().algo.seed} draw 1"]
    (fork / "marker").write_text("kept")
    assert draw_members(pick, 2, 400, [0, 1]) == runs and (fork / "marker").is_file()  # resumed, not remade


def test_the_draws_are_recorded_beside_the_selection(tmp_path):
    config = smoke()
    members = [Member(config, best(tmp_path / f"run-s{s}", sr), (s,)) for s, sr in ((0, 70.0), (1, 85.0))]
    selection = write_selection(tmp_path, members, members[1].run_dir, select_at_step=300)
    draw = Member(
        replace(config, algo=replace(config.algo, resume_draw=1)), best(tmp_path / "run-s1-d1", 90.0), (1,)
    )
    record = write_draws(tmp_path, [replace(members[1], cores=(0,)), draw], draw.run_dir)
    assert json.loads((tmp_path / POPULATION_JSON).read_text()) == record
    assert {k: v for k, v in record.items() if k != "draws"} == selection
    assert record["draws"]["kept"] == "run-s1-d1"
    assert [(r["run_dir"], r["resume_draw"]) for r in record["draws"]["runs"]] == [
        ("run-s1", 0),
        ("run-s1-d1", 1),
    ]
    assert recorded_selection(tmp_path, members, 300) == members[1].run_dir  # the pick's record stays


def test_a_recorded_selection_is_found_only_for_its_step_and_members(tmp_path):
    config = smoke()
    members = [Member(config, best(tmp_path / f"run-s{s}", sr), (s,)) for s, sr in ((0, 70.0), (1, 85.0))]
    assert recorded_selection(tmp_path, members, 300) is None  # nothing recorded yet
    write_selection(tmp_path, members, members[1].run_dir, select_at_step=300)
    assert recorded_selection(tmp_path, members, 300) == members[1].run_dir
    assert recorded_selection(tmp_path, members, 400) is None
    assert recorded_selection(tmp_path, members[:1], 300) is None
    write_selection(tmp_path, members, members[1].run_dir)  # a selection at the end
    assert recorded_selection(tmp_path, members, 300) is None


def test_a_member_directory_with_another_config_is_refused_and_kept(tmp_path):
    config = smoke()
    other = replace(config, algo=replace(config.algo, seed=1, learning_rate=1e-4))
    create_run_dir(member_dir(tmp_path, 1), other, force=False)
    saved = (member_dir(tmp_path, 1) / "config.json").read_text()
    with pytest.raises(ValueError, match="another config than seed 1's"):
        plan_members(config, tmp_path, [1, 2], [0, 1])
    assert (member_dir(tmp_path, 1) / "config.json").read_text() == saved


def test_the_run_that_validated_best_is_chosen(tmp_path):
    low, high = best(tmp_path / "a", 80.0), best(tmp_path / "b", 90.0)
    assert select_member([low, high]) == high
    assert select_member([high, low]) == high
    # Equal success: fewer collisions first, then the lower final error; a full tie keeps the first.
    safe, unsafe = best(tmp_path / "c", 90.0, collisions=0.0, ae=0.3), best(tmp_path / "d", 90.0, 4.0, 0.1)
    assert select_member([unsafe, safe]) == safe
    near, far = best(tmp_path / "e", 90.0, ae=0.1), best(tmp_path / "f", 90.0, ae=0.3)
    assert select_member([far, near]) == near
    assert select_member([high, best(tmp_path / "g", 90.0)]) == high
    (tmp_path / "h").mkdir()
    with pytest.raises(ValueError, match="has not validated"):
        select_member([high, tmp_path / "h"])


def test_the_selection_is_recorded(tmp_path):
    config = smoke()
    members = [Member(config, best(tmp_path / f"run-s{s}", sr), (s,)) for s, sr in ((0, 70.0), (1, 85.0))]
    record = write_selection(tmp_path, members, members[1].run_dir)
    assert json.loads((tmp_path / POPULATION_JSON).read_text()) == record
    assert record["kept"] == "run-s1" and record["select_at_step"] is None
    assert [m["best_validation"]["success_rate"] for m in record["members"]] == [70.0, 85.0]


def test_exit_codes_tell_finished_stopped_and_failed_members(tmp_path):
    config = smoke()
    members = [
        Member(replace(config, algo=replace(config.algo, seed=s)), member_dir(tmp_path, s), (i,))
        for i, s in enumerate((1, 2))
    ]
    assert check_exit_codes(members, [0, 0])
    assert not check_exit_codes(members, [0, STOPPED])
    with pytest.raises(MemberFailedError, match=r"seed 2's training failed \(exit code 1;.*run-s2 is kept"):
        check_exit_codes(members, [STOPPED, 1])
    with pytest.raises(MemberFailedError, match="seed 1's training failed"):
        check_exit_codes(members, [-9, 0])  # killed, e.g. by the kernel when out of memory


@pytest.mark.skipif(not TWO_CORES, reason="a two-seed population needs two CPU cores")
def test_a_population_stops_on_ctrl_c_and_resumes(tmp_path):
    total = 1600  # long enough that the signal lands well before either member finishes
    config = smoke()
    config = replace(config, algo=replace(config.algo, total_timesteps=total))
    dirs = [member_dir(tmp_path, s) for s in (1, 2)]

    def interrupt_once_both_have_a_checkpoint():
        while not all(d.is_dir() and latest_checkpoint(d) is not None for d in dirs):
            threading.Event().wait(0.2)
        os.kill(os.getpid(), signal.SIGINT)  # as Ctrl-C reaches the parent

    watcher = threading.Thread(target=interrupt_once_both_have_a_checkpoint, daemon=True)
    watcher.start()
    stopped = train_population(config, tmp_path, [1, 2], progress=False)
    watcher.join()
    assert not stopped.finished
    steps = [latest_checkpoint(d).step for d in dirs]
    assert all(0 < s < total for s in steps), steps
    assert not any((d / "model.zip").exists() for d in dirs)
    first_rows = [(d / "progress.csv").read_text().splitlines()[1] for d in dirs]

    resumed = train_population(config, tmp_path, [1, 2], progress=False)
    assert resumed.finished
    assert all((d / "model.zip").is_file() and (d / BEST_META).is_file() for d in dirs)
    # Each member went on from its own checkpoint: the rows logged before it are kept as they
    # were (a run started again would have written new ones, with new wall times).
    assert [(d / "progress.csv").read_text().splitlines()[1] for d in dirs] == first_rows


def _logged(run_dir, up_to_step: int) -> list[dict[str, str]]:
    """A run's progress rows to ``up_to_step``, without the wall-clock column."""
    with open(run_dir / "progress.csv") as handle:
        rows = [r for r in csv.DictReader(handle) if int(r["steps"]) <= up_to_step]
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


@pytest.mark.skipif(not TWO_CORES, reason="a population of seeds on their own cores needs two CPU cores")
def test_three_seeds_on_two_cores_train_as_they_would_on_a_core_each(tmp_path):
    config = smoke()
    three = train_population(
        config, tmp_path / "three", [1, 2, 3], progress=False, cores=[0, 1], select_at_step=300
    )
    assert three.finished and three.kept is not None and (three.kept / "model.zip").is_file()
    record = json.loads((tmp_path / "three" / POPULATION_JSON).read_text())
    assert [(m["cores"], m["shared_cores"]) for m in record["members"]] == [([0, 1], True)] * 3
    # Single-threaded on shared cores computes what one core each does: seeds 1 and 2 reach the
    # selection with the same logged steps, rewards and successes in a population of two.
    train_population(config, tmp_path / "two", [1, 2], progress=False, cores=[0, 1], select_at_step=300)
    for seed in (1, 2):
        shared, own = (_logged(member_dir(tmp_path / f, seed), 300) for f in ("three", "two"))
        assert shared and shared == own
