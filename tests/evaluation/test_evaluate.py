"""Goal sets rolled out side by side in worker processes, or here."""

from dataclasses import fields, replace

import numpy as np
import pytest

from dasmr.evaluation.campaign import candidate_from_export, evaluate_candidates
from dasmr.evaluation.evaluate import RolloutJob, load_goal_set, rollout_goal_sets
from dasmr.evaluation.goalsets import seen_goals, unseen_goals
from dasmr.pretrained import pretrained_path


class Delegate:
    """A policy that is not an exported numpy MLP (as an SBX model or the planner is not): it
    must roll out in the calling process."""

    def __init__(self, policy):
        self.policy = policy

    def predict(self, obs, deterministic=True):
        return self.policy.predict(obs, deterministic)


def same_episodes(a, b) -> bool:
    """Whether two lists of episode records hold the same arrays and settings."""
    if len(a) != len(b):
        return False
    pairs = zip(a, b, strict=True)
    return all(np.array_equal(getattr(x, f.name), getattr(y, f.name)) for x, y in pairs for f in fields(x))


@pytest.fixture(scope="module")
def shipped():
    candidate = candidate_from_export(pretrained_path())
    # Short episodes keep the test quick; every job's episodes still differ from the others'.
    return replace(candidate, env_config=replace(candidate.env_config, max_episode_steps=120))


def test_goal_sets_rolled_out_in_workers_match_those_rolled_out_here(shipped):
    env = shipped.env_config
    jobs = [
        RolloutJob(shipped.policy, env, seen_goals(env, shipped.training_seed, 3)),
        RolloutJob(shipped.policy, env, unseen_goals(env, 3)),
        RolloutJob(Delegate(shipped.policy), env, unseen_goals(env, 2, seed=5)),
        RolloutJob(shipped.policy, env, unseen_goals(env, 2, seed=6)),
    ]
    here = rollout_goal_sets(jobs, workers=1)
    side_by_side = rollout_goal_sets(jobs, workers=2)
    assert [len(e) for e in here] == [3, 3, 2, 2]
    assert not same_episodes(here[0], here[1][:3])  # the jobs are told apart: the order is checked
    for a, b in zip(here, side_by_side, strict=True):
        assert same_episodes(a, b)


def test_evaluation_writes_the_same_results_with_one_worker_or_two(shipped, tmp_path):
    results = {
        n: evaluate_candidates([shipped], tmp_path / str(n), "both", episodes=3, workers=n)[0] for n in (1, 2)
    }
    assert [(r.label, r.goal_set) for r in results[2]] == [(shipped.label, "seen"), (shipped.label, "unseen")]
    for one, two in zip(results[1], results[2], strict=True):
        assert one.metrics == two.metrics
        assert same_episodes(load_goal_set(one.folder)[0], load_goal_set(two.folder)[0])


def test_no_workers_is_refused(shipped):
    with pytest.raises(ValueError, match="workers must be at least 1"):
        rollout_goal_sets([RolloutJob(shipped.policy, shipped.env_config, [(1.0, 1.5)])], workers=0)
