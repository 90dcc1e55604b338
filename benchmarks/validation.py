"""What one validation pass costs: the actor driven to the validation goals, as during training.

    python benchmarks/validation.py [--policy FILE.npz] [--episodes 50] [--rounds 5]

Rolls the shipped ``fast`` policy (or an exported one) out to the default validation goal set
(``validation.goal_seed``, ``validation.episodes`` goals) through the evaluation's rollout loop,
exactly what :class:`dasmr.training.callbacks.Validator` does after exporting the actor, and prints
the median wall-clock of ``--rounds`` passes, the env steps of a pass and the cost per step.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.evaluation.evaluate import rollout_goal_set
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.evaluation.metrics import summarize
from dasmr.pretrained import pretrained_path
from dasmr.training.config import RunConfig


def main() -> None:
    config = RunConfig()
    defaults = config.validation
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", type=Path, default=pretrained_path())
    parser.add_argument("--episodes", type=int, default=defaults.episodes)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
    print(f"machine: {machine}; policy {args.policy.name}")
    policy = NumpyPolicy.load(args.policy)
    env_config = config.env
    goals = unseen_goals(env_config, args.episodes, defaults.goal_seed)
    times, steps, success = [], 0, 0.0
    for _ in range(args.rounds):
        start = time.perf_counter()
        episodes = rollout_goal_set(policy, env_config, goals)
        times.append(time.perf_counter() - start)
        steps = sum(e.steps for e in episodes)
        success = float(summarize(episodes)["success_rate"])
    median = statistics.median(times)
    print("| goals | env steps per pass | pass (median) | rounds | per env step | validation SR |")
    print("|---|---|---|---|---|---|")
    print(
        f"| {args.episodes} | {steps:,} | {median:.1f} s | {', '.join(f'{t:.1f}' for t in times)} | "
        f"{1000 * median / steps:.2f} ms | {success:.0f} % |"
    )


if __name__ == "__main__":
    main()
