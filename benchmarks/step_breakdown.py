"""Where a training step's time goes inside ``model.learn``: updates, HER sampling, collection,
the exploration action and the env step, by timing those calls in place.

    python benchmarks/step_breakdown.py [--preset fast] [--steps 6000] [--set section.field=value ...]

Builds the preset's real model (with any ``--set`` overrides), learns past learning_starts (buffer
fill and JIT compilation, not timed), then wraps the SB3/SBX methods below with timers and learns
``--steps`` more steps. Prints, per method, its calls, total seconds, mean and median per call,
and its share of the timed stretch. The shares of nested calls overlap (``train`` contains the
HER sampling; ``collect_rollouts`` contains ``predict`` and the env step).
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.training.config import apply_overrides
from dasmr.training.presets import preset
from dasmr.training.train import build_model, make_env

TIMED: dict[str, tuple[str, str]] = {
    "train (updates incl. HER sampling)": ("model", "train"),
    "HER sample": ("buffer", "sample"),
    "collect_rollouts": ("model", "collect_rollouts"),
    "predict (exploration action)": ("model", "predict"),
    "env step": ("env", "step"),
}
"""Label -> (whose class, method): the model's, its replay buffer's or the env's."""


def instrument(model: Any, durations: dict[str, list[float]]) -> None:
    """Wrap the TIMED methods of the model's, its buffer's and the env's classes with timers (the
    outermost call only: a method reached through super() runs inside the timed one)."""
    classes = {"model": type(model), "buffer": type(model.replay_buffer), "env": DASMRGoalEnv}
    for label, (whose, name) in TIMED.items():
        cls = classes[whose]
        original: Callable[..., Any] = getattr(cls, name)

        def timed(*args: Any, _f: Callable[..., Any] = original, _label: str = label, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return _f(*args, **kwargs)
            finally:
                durations[_label].append(time.perf_counter() - start)

        setattr(cls, name, timed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="fast")
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE")
    args = parser.parse_args()
    config = apply_overrides(preset(args.preset), args.overrides)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    durations: dict[str, list[float]] = collections.defaultdict(list)
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, make_env(config), Path(tmp))
        model.learn(total_timesteps=config.algo.learning_starts + 4 * config.algo.train_freq)
        instrument(model, durations)
        start_steps, start = model.num_timesteps, time.perf_counter()
        model.learn(total_timesteps=args.steps, reset_num_timesteps=False)
        elapsed = time.perf_counter() - start
        steps = model.num_timesteps - start_steps
    print(f"{args.preset}: {steps} steps in {elapsed:.1f} s = {steps / elapsed:.1f} steps/s")
    print("| call | calls | total (s) | mean (ms) | median (ms) | share of the stretch |")
    print("|---|---|---|---|---|---|")
    for label in TIMED:
        times = durations[label]
        if not times:
            continue
        total = sum(times)
        print(
            f"| {label} | {len(times)} | {total:.2f} | {1e3 * total / len(times):.3f} | "
            f"{1e3 * statistics.median(times):.3f} | {100 * total / elapsed:.0f} % |"
        )


if __name__ == "__main__":
    main()
