"""The actor's moving average: its arithmetic, its use in validation, its checkpoint."""

import json
import shutil
from dataclasses import replace

import jax
import numpy as np
import pytest

from dasmr.cli import main
from dasmr.deploy.export import export_policy
from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.evaluation.campaign import candidate_from_export
from dasmr.evaluation.evaluate import goal_set_metrics
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.training.averaging import ActorAverage
from dasmr.training.callbacks import Validator, kept_policy_path
from dasmr.training.checkpoint import latest_checkpoint
from dasmr.training.config import apply_overrides
from dasmr.training.loading import load_model, load_run_model
from dasmr.training.presets import smoke
from dasmr.training.train import train
from dasmr.training.validation_log import (
    AVERAGE,
    BEST_META,
    BEST_MODEL,
    CURRENT,
    VALIDATION_CSV,
    read_validation_rows,
)

from .test_train import observations


def leaves(tree) -> list[np.ndarray]:
    return [np.asarray(x, np.float64) for x in jax.tree_util.tree_leaves(tree)]


def averaged(decay: float = 0.9, steps: int = 400, **overrides: str):
    sets = [
        f"algo.total_timesteps={steps}",
        "validation.every_steps=150",
        f"validation.average_decay={decay}",
    ]
    return apply_overrides(smoke(), sets + [f"{k}={v}" for k, v in overrides.items()])


def windows(rows) -> list[tuple[int, str]]:
    """Each validation row as (its 150-step window, its actor)."""
    return [(r.steps // 150, r.actor) for r in rows]


def both_actors(window: int, times: int = 1) -> list[tuple[int, str]]:
    """The rows of ``times`` validations in ``window`` that rolled out both actors."""
    return [(window, actor) for _ in range(times) for actor in (CURRENT, AVERAGE)]


@pytest.fixture(scope="module")
def averaged_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("avg") / "run"
    train(averaged(**{"validation.keep_policies": "true"}), run_dir, progress=False)
    return run_dir


class FakeState:
    """An actor TrainState's fields that the average reads and replaces."""

    def __init__(self, params, batch_stats):
        self.params, self.batch_stats = params, batch_stats

    def replace(self, **fields):
        return FakeState(fields.get("params", self.params), fields.get("batch_stats", self.batch_stats))


class FakeModel:
    def __init__(self, value: float, steps: int, n_updates: int):
        stats = {"BatchRenorm_0": {"mean": np.full(3, value), "steps": steps}}
        self.policy = type("P", (), {})()
        self.policy.actor_state = FakeState({"Dense_0": {"kernel": np.full((3, 2), value)}}, stats)
        self._n_updates = n_updates


def test_the_average_weighs_each_update_by_the_decay():
    average = ActorAverage(0.5)
    average.update(FakeModel(8.0, steps=1, n_updates=10))  # the first call copies the actor
    average.update(FakeModel(0.0, steps=2, n_updates=11))  # one update: half of each
    np.testing.assert_allclose(average.params["Dense_0"]["kernel"], 4.0)
    average.update(FakeModel(4.0, steps=3, n_updates=13))  # two updates: 0.25 kept
    np.testing.assert_allclose(average.params["Dense_0"]["kernel"], 0.25 * 4.0 + 0.75 * 4.0)
    assert average.batch_stats["BatchRenorm_0"]["steps"] == 3  # counters are the current actor's
    average.update(FakeModel(100.0, steps=3, n_updates=13))  # no update since: unchanged
    np.testing.assert_allclose(average.batch_stats["BatchRenorm_0"]["mean"], 4.0)
    assert average.n_updates == 13


def test_the_average_round_trips_through_bytes():
    average = ActorAverage(0.5)
    average.update(FakeModel(8.0, steps=1, n_updates=10))
    average.update(FakeModel(2.0, steps=2, n_updates=12))
    restored = ActorAverage(0.5)
    restored.restore(average.to_bytes())
    assert restored.n_updates == 12
    for a, b in zip(
        leaves(average.params) + leaves(average.batch_stats),
        leaves(restored.params) + leaves(restored.batch_stats),
        strict=True,
    ):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("decay", ["0", "1", "1.5", "true", '"x"'])
def test_config_refuses_a_decay_outside_zero_to_one(decay):
    with pytest.raises(ValueError, match="average_decay"):
        apply_overrides(smoke(), [f"validation.average_decay={decay}"])


def test_config_refuses_an_average_without_validation():
    with pytest.raises(ValueError, match="every_steps"):
        apply_overrides(smoke(), ["validation.average_decay=0.99", "validation.every_steps=0"])


@pytest.mark.parametrize("start", ["-0.1", "1", "2.5", "true", '"x"'])
def test_config_refuses_an_average_start_outside_the_run(start):
    with pytest.raises(ValueError, match="average_start_fraction"):
        averaged(**{"validation.average_start_fraction": start})


def test_the_average_is_validated_from_its_start_step_with_its_whole_history(averaged_run, tmp_path):
    """Rows before the start are the current actor's alone; from it on, both actors' rows are the
    ones of a run validating the average throughout: it was folded from the first update."""
    run_dir = tmp_path / "late"
    train(averaged(**{"validation.average_start_fraction": "0.75"}), run_dir, progress=False)
    rows = read_validation_rows(run_dir / VALIDATION_CSV)
    assert windows(rows) == [(1, CURRENT), *both_actors(2, times=2)]
    everywhere = read_validation_rows(averaged_run / VALIDATION_CSV)
    assert [replace(r, wall_time_s=0.0) for r in rows] == [
        replace(r, wall_time_s=0.0) for r in everywhere if r.steps >= 300 or r.actor == CURRENT
    ]


def test_each_validation_rolls_out_both_actors(averaged_run):
    rows = read_validation_rows(averaged_run / VALIDATION_CSV)
    assert [r.steps // 150 for r in rows] == [1, 1, 2, 2, 2, 2]
    assert [r.actor for r in rows] == [CURRENT, AVERAGE] * 3  # 150, 300 and the end (400)
    assert all(a.steps == b.steps for a, b in zip(rows[::2], rows[1::2], strict=True))
    # The averaged actor is another actor: its rollouts differ from the current one's somewhere.
    assert any(
        replace(a, actor="") != replace(b, actor="") for a, b in zip(rows[::2], rows[1::2], strict=True)
    )


def test_the_best_model_holds_the_actor_its_row_names(averaged_run):
    best = json.loads((averaged_run / BEST_META).read_text())
    rows = read_validation_rows(averaged_run / VALIDATION_CSV)
    winner = rows[0]
    for r in rows[1:]:
        winner = r if r.beats(winner) else winner
    assert best == vars(winner)
    model = load_model(averaged_run / BEST_MODEL, "crossq")
    assert model.num_timesteps == winner.steps


def test_the_average_installed_and_saved_is_what_loads_back(averaged_run, tmp_path):
    """Saving under installed() writes the average as the actor; afterwards the model's actor is
    the current one again, the same object."""
    model = load_run_model(averaged_run)
    current = model.policy.actor_state
    average = ActorAverage(0.9)
    average.update(model)
    average.params = jax.tree_util.tree_map(lambda x: x * 0.5, average.params)
    with average.installed(model):
        model.save(tmp_path / "avg.zip")
        installed = export_policy(model, {})
    assert model.policy.actor_state is current
    loaded = export_policy(load_model(tmp_path / "avg.zip", "crossq"), {})
    original = export_policy(model, {})
    obs = observations(20, seed=2)
    assert all(np.array_equal(installed.predict(o)[0], loaded.predict(o)[0]) for o in obs)
    assert any(not np.allclose(original.predict(o)[0], loaded.predict(o)[0]) for o in obs)


def test_averaging_does_not_change_what_is_learned(averaged_run, tmp_path):
    plain = train(
        apply_overrides(averaged(), ["validation.average_decay=null"]), tmp_path / "p", progress=False
    )
    a, b = load_run_model(averaged_run), load_run_model(plain.run_dir)
    for obs in observations(20, seed=5):
        assert np.array_equal(a.predict(obs, deterministic=True)[0], b.predict(obs, deterministic=True)[0])
    assert [r.actor for r in read_validation_rows(plain.run_dir / VALIDATION_CSV)] == [CURRENT] * 3


def test_a_resumed_run_continues_its_average_from_the_checkpoint(tmp_path):
    """The checkpoint holds the average; resumed from it, validation rolls out that average, not
    a fresh copy of the current actor (what the same checkpoint without the file gives)."""
    first = tmp_path / "first"
    train(averaged(decay=0.999, steps=400, **{"log.checkpoint_every_steps": 400}), first, progress=False)
    checkpoint = latest_checkpoint(first)
    assert checkpoint is not None and checkpoint.step == 400
    saved = ActorAverage(0.999)
    saved.restore((checkpoint.path / ActorAverage.FILE).read_bytes())
    assert saved.n_updates == load_model(checkpoint.model_path, "crossq")._n_updates
    copies = {name: tmp_path / name for name in ("kept", "dropped")}
    for target in copies.values():
        shutil.copytree(first, target)
    (latest_checkpoint(copies["dropped"]).path / ActorAverage.FILE).unlink()
    last = {}
    for name, run_dir in copies.items():
        train(None, run_dir, resume=True, progress=False, total_timesteps=500)
        last[name] = read_validation_rows(run_dir / VALIDATION_CSV)[-2:]
    assert [r.actor for r in last["kept"]] == [CURRENT, AVERAGE] and last["kept"][0].steps == 500
    assert last["kept"][0] == replace(last["dropped"][0], wall_time_s=last["kept"][0].wall_time_s)
    assert replace(last["kept"][1], wall_time_s=0.0) != replace(last["dropped"][1], wall_time_s=0.0)


def test_a_resume_with_a_new_total_moves_the_average_start_with_it(tmp_path):
    """The start is a share of the run's total as SB3 hands it to the callbacks: resumed at 400
    with a total of 1000, half the run is 500 steps, so the validation at 450 is the current
    actor's alone although the first 400 steps (start 200) validated the average at 300 and 400."""
    run_dir = tmp_path / "run"
    sets = {"validation.average_start_fraction": "0.5", "log.checkpoint_every_steps": 400}
    train(averaged(steps=400, **sets), run_dir, progress=False)
    train(None, run_dir, resume=True, progress=False, total_timesteps=1000)
    rows = read_validation_rows(run_dir / VALIDATION_CSV)
    expected = [(1, CURRENT), *both_actors(2, times=2), (3, CURRENT), *both_actors(4), *both_actors(5)]
    assert windows(rows) == [*expected, *both_actors(6, times=2)], [(r.steps, r.actor) for r in rows]


def test_kept_policies_are_the_validated_actors(averaged_run):
    """validation.keep_policies writes one export per validation row, and each one rolls out to
    its row's numbers again; the best row's export acts as best_model.zip does."""
    config = averaged()
    rows = read_validation_rows(averaged_run / VALIDATION_CSV)
    kept = sorted((averaged_run / Validator.KEPT_POLICIES).glob("*.npz"))
    assert [p.name for p in kept] == sorted(
        kept_policy_path(averaged_run, r.steps, r.actor).name for r in rows
    )
    goals = unseen_goals(config.env, config.validation.episodes, config.validation.goal_seed)
    for r in rows:
        policy = NumpyPolicy.load(kept_policy_path(averaged_run, r.steps, r.actor))
        metrics = goal_set_metrics(policy, config.env, goals)
        assert (metrics["success_rate"], round(float(metrics["ae_mean"]), 4)) == (r.success_rate, r.ae_mean)
    best = json.loads((averaged_run / BEST_META).read_text())
    from_best = export_policy(load_model(averaged_run / BEST_MODEL, "crossq"), {})
    from_kept = NumpyPolicy.load(kept_policy_path(averaged_run, best["steps"], best["actor"]))
    obs = observations(20, seed=3)
    assert all(np.array_equal(from_best.predict(o)[0], from_kept.predict(o)[0]) for o in obs)


def test_a_kept_policy_is_evaluated_on_its_runs_task(averaged_run, tmp_path):
    """Each kept export records its run's env config, seed and step, so ``dasmr evaluate
    --policy`` takes it as it takes a ``dasmr export`` file."""
    config = averaged()
    row = read_validation_rows(averaged_run / VALIDATION_CSV)[-1]
    path = kept_policy_path(averaged_run, row.steps, row.actor)
    candidate = candidate_from_export(path)
    assert candidate.env_config == config.env and candidate.training_seed == config.algo.seed
    metadata = NumpyPolicy.load(path).metadata
    recorded = (metadata["steps"], metadata["algorithm"], metadata["source"])
    assert recorded == (row.steps, "crossq", str(averaged_run))
    assert metadata.get("actor", CURRENT) == row.actor
    out = tmp_path / "eval"
    args = ["evaluate", "--policy", str(path), "--goals", "unseen", "--episodes", "2", "--out", str(out)]
    assert main(args) == 0
    assert (out / path.stem / "unseen" / "metrics.json").is_file()
