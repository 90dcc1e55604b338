"""Wall-clock of evaluating a policy on N goals (the bar: 100 episodes in under 2 minutes).

    python benchmarks/evaluate.py RUN_DIR [--episodes 100]

Times loading + exporting the run's policy and rolling it out on N unseen goals with the
paper's 800-step limit, and prints episodes, env steps and steps/s. Failing episodes run the full
800 steps, so a weak policy is the slow case.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

from dasmr.evaluation.campaign import candidate_from_run
from dasmr.evaluation.evaluate import evaluate_goal_set, load_episodes
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.evaluation.metrics import succeeded


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args()
    start = time.perf_counter()
    candidate = candidate_from_run(args.run)
    loaded = time.perf_counter()
    goals = unseen_goals(candidate.env_config, args.episodes)
    with tempfile.TemporaryDirectory() as tmp:
        result = evaluate_goal_set(
            candidate.policy, candidate.env_config, goals, Path(tmp), "bench", "unseen"
        )
        done = time.perf_counter()
        episodes = load_episodes(Path(tmp))
    steps = sum(e.steps for e in episodes)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(
        f"run: {args.run} ({sum(succeeded(e) for e in episodes)}/{len(episodes)} successes, "
        f"SR {result.metrics['success_rate']:.1f} %)"
    )
    print(f"load + export policy: {loaded - start:.1f} s")
    print(
        f"{len(episodes)} episodes, {steps} env steps: {done - loaded:.1f} s "
        f"({steps / (done - loaded):.0f} steps/s); total {done - start:.1f} s (bar: 120 s)"
    )


if __name__ == "__main__":
    main()
