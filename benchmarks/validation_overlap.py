"""What a validation costs a training run: in the training process, or in the background worker.

    python benchmarks/validation_overlap.py [--preset fast] [--steps 4000] [--rounds 3]

Builds the preset's real model and learns past learning_starts (buffer fill, JIT compilation).
Then it alternates rounds of the two modes of :class:`dasmr.training.callbacks.Validator`:
"in-process" learns ``--steps`` environment steps and then rolls the shipped ``fast`` policy out
to the validation goals in this process; "background" hands that rollout to a spawned worker
process (as ``validation.in_background`` does), learns the same steps meanwhile and waits for the
result. The shipped policy stands in for a trained actor (a validation late in a run). Prints
each mode's median round time, the validation's share of it, and the ratio of the two.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from multiprocessing import get_context
from pathlib import Path

from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.evaluation.evaluate import goal_set_metrics
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.pretrained import pretrained_path
from dasmr.training.presets import preset
from dasmr.training.train import build_model, make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="fast")
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    config = preset(args.preset)
    policy = NumpyPolicy.load(pretrained_path())
    goals = unseen_goals(config.env, config.validation.episodes, config.validation.goal_seed)
    times: dict[str, list[float]] = {"in-process": [], "background": []}
    learn_only: list[float] = []
    with tempfile.TemporaryDirectory() as tmp, get_context("spawn").Pool(1) as pool:
        model = build_model(config, make_env(config), Path(tmp) / args.preset)
        model.learn(total_timesteps=config.algo.learning_starts + 2 * config.algo.train_freq)
        pool.apply(goal_set_metrics, (policy, config.env, goals[:1]))  # start the worker once
        for _ in range(args.rounds):
            start = time.perf_counter()
            model.learn(total_timesteps=args.steps, reset_num_timesteps=False)
            learn_only.append(time.perf_counter() - start)
            goal_set_metrics(policy, config.env, goals)
            times["in-process"].append(time.perf_counter() - start)

            start = time.perf_counter()
            result = pool.apply_async(goal_set_metrics, (policy, config.env, goals))
            model.learn(total_timesteps=args.steps, reset_num_timesteps=False)
            result.get()
            times["background"].append(time.perf_counter() - start)
    learn = statistics.median(learn_only)
    print(f"{args.preset}: {args.steps:,} training steps + one validation ({len(goals)} goals) per round")
    print("| validation | round (median) | rounds | over training alone |")
    print("|---|---|---|---|")
    print(f"| none (training alone) | {learn:.1f} s | {', '.join(f'{t:.1f}' for t in learn_only)} | - |")
    for mode, values in times.items():
        median = statistics.median(values)
        rounds = ", ".join(f"{t:.1f}" for t in values)
        print(f"| {mode} | {median:.1f} s | {rounds} | {median - learn:+.1f} s |")
    ratio = statistics.median(times["background"]) / statistics.median(times["in-process"])
    print(f"background / in-process round time: {ratio:.2f}")


if __name__ == "__main__":
    main()
