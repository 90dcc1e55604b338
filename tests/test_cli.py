"""Every command end-to-end on a smoke-trained run, through the console entry point."""

import json
import os

import numpy as np
import pytest
from PIL import Image

from dasmr.cli import main
from dasmr.evaluation.episode import EpisodeRecord
from dasmr.training.checkpoint import latest_checkpoint
from dasmr.training.rundir import load_run_config
from dasmr.training.validation_log import ValidationRow, read_validation_rows


def nonblank(path) -> bool:
    image = np.asarray(Image.open(path).convert("L"), dtype=float)
    return image.std() > 5 and image.shape[0] > 100


@pytest.fixture(scope="module")
def evaluated(smoke_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    assert main(["evaluate", str(smoke_run), "--episodes", "3", "--out", str(out), "--grid", "1.0"]) == 0
    return out


def test_evaluate_writes_episodes_metrics_and_table(evaluated, smoke_run, capsys):
    for goal_set in ("seen", "unseen", "grid"):
        folder = evaluated / smoke_run.name / goal_set
        metrics = json.loads((folder / "metrics.json").read_text())
        for key in (
            "success_rate",
            "success_rate_ci95",
            "ae_mean",
            "ae_std",
            "spl",
            "collision_rate",
            "episodes",
            "goals",
        ):
            assert key in metrics
        assert len(list((folder / "episodes").glob("episode_*.npz"))) == metrics["episodes"]
    table = (evaluated / "table.md").read_text()
    assert "Ours (paper)" in table and "| smoke | seen |" in table


def test_evaluation_is_reproducible(evaluated, smoke_run, tmp_path):
    assert (
        main(["evaluate", str(smoke_run), "--episodes", "3", "--goals", "seen", "--out", str(tmp_path)]) == 0
    )
    first = json.loads((evaluated / smoke_run.name / "seen" / "metrics.json").read_text())
    second = json.loads((tmp_path / smoke_run.name / "seen" / "metrics.json").read_text())
    assert first == second


def test_stochastic_evaluation_samples_actions_beside_the_deterministic_one(evaluated, smoke_run, tmp_path):
    args = ["evaluate", str(smoke_run), "--episodes", "2", "--goals", "seen", "--out", str(tmp_path)]
    assert main([*args, "--stochastic"]) == 0
    folder = tmp_path / f"{smoke_run.name}-stochastic" / "seen"
    assert json.loads((folder / "metrics.json").read_text())["deterministic"] is False
    assert json.loads((evaluated / smoke_run.name / "seen" / "metrics.json").read_text())["deterministic"]
    sampled = EpisodeRecord.load(folder / "episodes" / "episode_000.npz")
    mode = EpisodeRecord.load(evaluated / smoke_run.name / "seen" / "episodes" / "episode_000.npz")
    assert sampled.action[0].tolist() != pytest.approx(mode.action[0].tolist(), abs=1e-4)


def test_an_exported_policy_evaluates_like_its_run(evaluated, smoke_run, tmp_path):
    export = tmp_path / "smoke_policy.npz"
    assert main(["export", str(smoke_run), "--out", str(export)]) == 0
    out = tmp_path / "eval"
    assert (
        main(["evaluate", "--policy", str(export), "--episodes", "3", "--goals", "seen", "--out", str(out)])
        == 0
    )
    from_run = json.loads((evaluated / smoke_run.name / "seen" / "metrics.json").read_text())
    from_export = json.loads((out / "smoke_policy" / "seen" / "metrics.json").read_text())
    assert (from_run.pop("label"), from_export.pop("label")) == ("smoke", "smoke_policy")
    # Same task, same seen goals (the training seed), same actions; dumps so that NaN equals NaN.
    assert json.dumps(from_export, sort_keys=True) == json.dumps(from_run, sort_keys=True)
    gif = tmp_path / "episode.gif"
    assert main(["render", "--policy", str(export), "--goal", "1.0", "1.5", "--out", str(gif)]) == 0
    assert gif.stat().st_size > 0


@pytest.mark.parametrize(
    "args",
    [
        ["trajectories", "{seen}", "--episodes", "0,2"],
        ["trajectories", "{seen}", "--overlay"],
        ["goalmap", "{grid}"],
        ["icr", "--v", "0.4", "--omega", "-0.5"],
        ["curves", "{run}", "{run}"],
        ["curves", "{run}", "--x", "minutes"],
        ["curves", "{run}", "{run}", "--labels", "smoke preset"],
    ],
)
def test_plot_commands_write_nonblank_figures(evaluated, smoke_run, tmp_path, args):
    folders = {
        "seen": evaluated / smoke_run.name / "seen",
        "grid": evaluated / smoke_run.name / "grid",
        "run": smoke_run,
    }
    out = tmp_path / "figure.png"
    filled = [a.format(**{k: str(v) for k, v in folders.items()}) for a in args]
    assert main(["plot", *filled, "--out", str(out)]) == 0
    assert nonblank(out)


def test_plot_svg_on_request(tmp_path):
    assert main(["plot", "icr", "--out", str(tmp_path / "icr.svg")]) == 0
    assert (tmp_path / "icr.svg").read_text().startswith("<?xml")


def test_render_writes_a_gif(smoke_run, tmp_path):
    out = tmp_path / "episode.gif"
    assert main(["render", str(smoke_run), "--goal", "1.0", "1.5", "--out", str(out)]) == 0
    with Image.open(out) as gif:
        assert gif.n_frames > 10


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["evaluate", "{missing}"], "not a dasmr run directory"),
        (["evaluate", "{run}", "--goal-file", "{empty}"], "empty"),
        (["evaluate", "{run}", "--goals", "some"], "--goals"),
        (["render", "{run}", "--goal", "9", "0"], "outside the workspace"),
        (["render", "{run}", "--goal", "0", "1", "--out", "x.avi"], ".gif or .mp4"),
        (["plot", "trajectories", "{missing}"], "no episode_"),
        (["train", "--resume", "{missing}"], "not a dasmr run directory"),
        (["train", "--resume", "{run}", "--set", "algo.gamma=0.9"], "a resumed run can change only"),
        (["evaluate", "--policy", "{missing}"], "no exported policy"),
        (["train", "--preset", "smoke", "--total-steps", "900"], "--total-steps extends"),
        (["render", "--goal", "0", "1"], "exactly one of RUN_DIR"),
        (["evaluate", "{run}", "--pretrained", "--stochastic"], "deterministic only"),
        (["plot", "curves", "{run}", "--labels", "a,b"], "2 labels for 1 configuration(s)"),
        (["fork", "{run}", "{missing}", "--step", "7"], "not at 7: pass one of those to --step"),
        (["fork", "{run}", "{run}"], "fork into a new directory"),
    ],
)
def test_bad_input_gets_a_clear_error(smoke_run, tmp_path, capsys, args, message):
    (tmp_path / "empty.csv").write_text("")
    names = {"missing": str(tmp_path / "nope"), "run": str(smoke_run), "empty": str(tmp_path / "empty.csv")}
    assert main([a.format(**names) for a in args]) == 2
    assert message in capsys.readouterr().err


def test_a_failed_population_member_gets_a_clear_error(tmp_path, capsys, monkeypatch):
    import dasmr.evaluation.reproduce
    from dasmr.training.population import MemberFailedError

    def failing(*args, **kwargs):
        raise MemberFailedError("seed 2's training failed (exit code 1; its output is above)")

    monkeypatch.setattr(dasmr.evaluation.reproduce, "reproduce", failing)
    assert main(["reproduce", "--preset", "smoke", "--seeds", "1", "2", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "dasmr reproduce: error: seed 2's training failed" in err and "Traceback" not in err


def test_fork_tells_how_to_continue_the_fork(smoke_run, tmp_path, capsys):
    from dasmr.training.rundir import RESUME_SETTINGS

    dest = tmp_path / "fork"
    assert main(["fork", str(smoke_run), str(dest)]) == 0
    out = capsys.readouterr().out
    assert f"forked {smoke_run} at step 600 into {dest}" in out
    assert f"dasmr train --resume {dest}" in out and ", ".join(RESUME_SETTINGS) in out
    assert (dest / "checkpoints" / "step_000000600" / "meta.json").is_file()


def test_incomplete_run_directory(tmp_path, smoke_run, capsys):
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "config.json").write_text((smoke_run / "config.json").read_text())
    assert main(["evaluate", str(broken)]) == 2
    assert "neither a final model.zip nor a complete checkpoint" in capsys.readouterr().err


def test_model_not_matching_env_spaces(tmp_path, smoke_run, capsys):
    from dasmr.envs import DASMRGoalEnv
    from dasmr.evaluation.evaluate import check_spaces
    from dasmr.training.loading import load_run_model

    model = load_run_model(smoke_run)
    env = DASMRGoalEnv()
    from gymnasium import spaces

    model.observation_space = spaces.Dict({"observation": spaces.Box(-1, 1, (5,))})
    with pytest.raises(ValueError, match="does not match"):
        check_spaces(model, env, "smoke")
    env.close()


def test_best_validated_model_is_evaluated_and_exported(smoke_run, tmp_path):
    best_steps = json.loads((smoke_run / "best.json").read_text())["steps"]
    args = ["evaluate", str(smoke_run), "--best", "--episodes", "2", "--goals", "seen"]
    args += ["--out", str(tmp_path)]
    assert main(args) == 0
    assert (tmp_path / f"{smoke_run.name}-best" / "seen" / "metrics.json").is_file()
    out = tmp_path / "best.npz"
    assert main(["export", str(smoke_run), "--best", "--out", str(out)]) == 0
    from dasmr.deploy.numpy_policy import NumpyPolicy

    assert NumpyPolicy.load(out).metadata["steps"] == best_steps


def test_reproduce_writes_a_report_and_resumes(tmp_path):
    out = tmp_path / "report"
    args = ["reproduce", "--preset", "smoke", "--episodes", "2", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    for name in (
        "table.md",
        "curves.png",
        "trajectories.png",
        "run/model.zip",
        "eval/run/seen/metrics.json",
        "eval/run/unseen/metrics.json",
        "eval/run-best/unseen/metrics.json",  # the best validated model is reported beside it
    ):
        assert (out / name).is_file(), name
    assert nonblank(out / "trajectories.png") and nonblank(out / "curves.png")
    model_time = (out / "run" / "model.zip").stat().st_mtime_ns
    assert main(args) == 0  # a finished run is kept, only re-evaluated
    assert (out / "run" / "model.zip").stat().st_mtime_ns == model_time
    table = (out / "table.md").read_text()
    assert main([*args, "--set", "algo.seed=1"]) == 2  # another config: refused, report kept
    assert (out / "table.md").read_text() == table
    assert (out / "run" / "model.zip").stat().st_mtime_ns == model_time


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="a two-seed population needs two CPU cores")
def test_reproduce_with_seeds_reports_the_member_that_validated_best(tmp_path, capsys):
    out = tmp_path / "report"
    args = ["reproduce", "--preset", "smoke", "--episodes", "2", "--out", str(out), "--no-progress"]
    assert main([*args, "--seeds", "1", "2"]) == 0
    record = json.loads((out / "population.json").read_text())
    kept = record["kept"]
    assert kept in ("run-s1", "run-s2")
    assert [m["seed"] for m in record["members"]] == [1, 2]
    assert f"kept {out / kept}" in capsys.readouterr().out
    for name in ("table.md", "curves.png", "trajectories.png", f"eval/{kept}/seen/metrics.json"):
        assert (out / name).is_file(), name
    assert f"| {kept}-best | unseen |" in (out / "table.md").read_text()
    models = {s: (out / f"run-s{s}" / "model.zip").stat().st_mtime_ns for s in (1, 2)}
    assert main([*args, "--seeds", "1", "2"]) == 0  # finished members are kept, only re-evaluated
    assert {s: (out / f"run-s{s}" / "model.zip").stat().st_mtime_ns for s in (1, 2)} == models
    assert main([*args, "--seeds", "1"]) == 2
    assert main([*args, "--seeds", "1", "2", "--set", "algo.seed=3"]) == 2
    assert "leave out --set algo.seed" in capsys.readouterr().err
    assert main([*args, "--select-at", "300"]) == 2
    assert "--select-at chooses among seeds: give two or more with --seeds" in capsys.readouterr().err


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="a two-seed population needs two CPU cores")
def test_reproduce_selecting_at_a_step_trains_only_the_chosen_member_on(tmp_path, capsys):
    out = tmp_path / "report"
    args = ["reproduce", "--preset", "smoke", "--episodes", "2", "--out", str(out), "--no-progress"]
    args += ["--set", "algo.total_timesteps=900", "--seeds", "1", "2", "--select-at", "300"]
    assert main(args) == 0
    record = json.loads((out / "population.json").read_text())
    kept = record["kept"]
    assert record["select_at_step"] == 300 and f"kept {out / kept}" in capsys.readouterr().out
    (other,) = {"run-s1", "run-s2"} - {kept}
    # The other member stopped where the two were compared, validated there and resumable.
    stop = latest_checkpoint(out / other).step
    assert 300 <= stop < 900 and not (out / other / "model.zip").exists()
    assert [r.steps for r in read_validation_rows(out / other / "validation.csv")] == [stop]
    # The kept one validated better there, went on to the end, and is the one reported.
    at_selection = {m["run_dir"]: ValidationRow(**m["best_validation"]) for m in record["members"]}
    assert not at_selection[other].beats(at_selection[kept])
    assert (out / kept / "model.zip").is_file() and latest_checkpoint(out / kept).step >= 900
    assert read_validation_rows(out / kept / "validation.csv")[-1].steps >= 900
    assert f"| {kept}-best | unseen |" in (out / "table.md").read_text()
    assert main(args) == 0  # a finished selection is kept: nothing trains again
    assert json.loads((out / "population.json").read_text()) == record
    assert latest_checkpoint(out / other).step == stop
    assert main([*args[:-1], "100"]) == 2  # before the first validation (step 300)
    assert "must lie from the run's first validation (step 300)" in capsys.readouterr().err
    assert main([*args[:-2], "--draws", "2"]) == 2  # draws without a selection step
    assert "give both" in capsys.readouterr().err


def test_reproduce_with_draws_reports_the_draw_of_the_second_half_that_validated_best(tmp_path, capsys):
    out = tmp_path / "report"
    args = ["reproduce", "--preset", "smoke", "--episodes", "2", "--out", str(out), "--no-progress"]
    args += ["--set", "algo.total_timesteps=900", "--seeds", "1", "2", "--select-at", "300", "--draws", "2"]
    assert main(args) == 0
    record = json.loads((out / "population.json").read_text())
    pick, draws = record["kept"], record["draws"]
    assert [(r["run_dir"], r["resume_draw"]) for r in draws["runs"]] == [(pick, 0), (f"{pick}-d1", 1)]
    (other,) = {"run-s1", "run-s2"} - {pick}
    assert not (out / other / "model.zip").exists()  # the other member stopped at the selection
    fork = out / f"{pick}-d1"
    stop = json.loads((fork / "fork.json").read_text())["step"]
    assert 300 <= stop < 900 and load_run_config(fork).algo.resume_draw == 1
    # Both draws trained on from the pick's selection checkpoint, each its own way.
    rows = [read_validation_rows(out / r["run_dir"] / "validation.csv") for r in draws["runs"]]
    assert rows[0][0] == rows[1][0] and rows[0][0].steps == stop  # the validation they share
    assert all(
        (out / r["run_dir"] / "model.zip").is_file() and rs[-1].steps >= 900
        for r, rs in zip(draws["runs"], rows, strict=True)
    )
    kept = draws["kept"]
    at_end = {r["run_dir"]: ValidationRow(**r["best_validation"]) for r in draws["runs"]}
    assert all(not row.beats(at_end[kept]) for row in at_end.values())
    assert f"kept {out / kept}" in capsys.readouterr().out
    assert f"| {kept}-best | unseen |" in (out / "table.md").read_text()
    assert main(args) == 0  # finished draws are kept: nothing trains again
    assert json.loads((out / "population.json").read_text()) == record
