"""The policy shipped inside the package works straight after installing, without training."""

import subprocess
import sys

import numpy as np
import pytest

from dasmr.cli import main
from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.envs import DASMRGoalEnv, EnvConfig
from dasmr.evaluation.campaign import candidate_from_export
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.evaluation.metrics import succeeded
from dasmr.evaluation.rollout import run_episodes
from dasmr.pretrained import available, pretrained_path


def test_the_fast_policy_is_shipped_small_and_actor_only():
    assert "fast" in available()
    path = pretrained_path("fast")
    assert path.stat().st_size < 1_000_000
    policy = NumpyPolicy.load(path)
    assert [w.shape[1] for w in policy.weights] == [256, 256, 2]  # the actor's layers, nothing else
    assert policy.metadata["algorithm"] == "crossq" and policy.metadata["steps"] >= 100_000


def test_it_was_trained_on_the_papers_task():
    candidate = candidate_from_export(pretrained_path())
    assert candidate.env_config == EnvConfig()


def test_it_drives_to_unseen_goals():
    candidate = candidate_from_export(pretrained_path())
    goals = unseen_goals(candidate.env_config, 20)
    env = DASMRGoalEnv(candidate.env_config)
    try:
        episodes = run_episodes(env, candidate.policy, goals)
    finally:
        env.close()
    final = np.array([e.distance[-1] for e in episodes])
    start = np.array([e.distance[0] for e in episodes])
    # The shipped policy scores 98 % on the 100 unseen goals and 18 of these 20 (docs/results.md);
    # random actions never reach these goals and end about where they start.
    assert sum(succeeded(e) for e in episodes) >= 15
    assert np.median(final) < 0.25 * np.median(start)


def test_unknown_pretrained_name_lists_the_shipped_ones():
    with pytest.raises(FileNotFoundError, match=r"shipped: .*fast"):
        pretrained_path("nope")


def test_evaluate_and_render_pretrained_from_the_command_line(tmp_path):
    out = tmp_path / "eval"
    args = ["evaluate", "--pretrained", "--goals", "unseen", "--episodes", "2", "--out", str(out)]
    assert main(args) == 0
    assert (out / "pretrained-fast" / "unseen" / "metrics.json").is_file()
    gif = tmp_path / "episode.gif"
    assert main(["render", "--pretrained", "--goal", "-1.0", "1.2", "--out", str(gif)]) == 0
    assert gif.stat().st_size > 0


def test_the_shipped_policy_needs_no_jax():
    code = (
        "import sys\n"
        "from dasmr.deploy.numpy_policy import NumpyPolicy\n"
        "from dasmr.pretrained import pretrained_path\n"
        "NumpyPolicy.load(pretrained_path())\n"
        "assert not any(m.split('.')[0] in ('jax', 'sbx', 'torch') for m in sys.modules)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
