"""Cost of the exploration action per environment step: SBX's JAX sampler against the numpy copy
of the actor (``algo.numpy_exploration``), alone and inside ``model.learn``, side by side.

    python benchmarks/exploration_actions.py [--preset fast] [--calls 2000] [--steps 4000] [--rounds 3]

Builds the preset's model twice (numpy sampling on and off, same seed), learns both past
learning_starts, then per round: times ``--calls`` stochastic ``predict`` calls of each on one
observation, and ``--steps`` steps of ``model.learn`` of each, alternating so both see the same
machine load. Prints medians and the ratios.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from dasmr.training.presets import preset
from dasmr.training.train import build_model, make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="fast")
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    base = preset(args.preset)
    labels = {True: "numpy", False: "SBX (JAX)"}
    call_ms: dict[bool, list[float]] = {True: [], False: []}
    rates: dict[bool, list[float]] = {True: [], False: []}
    with tempfile.TemporaryDirectory() as tmp:
        models = {}
        for numpy_sampling in (True, False):
            config = replace(base, algo=replace(base.algo, numpy_exploration=numpy_sampling))
            model = build_model(config, make_env(config.env), Path(tmp) / labels[numpy_sampling])
            model.learn(total_timesteps=config.algo.learning_starts + 4 * config.algo.train_freq)
            models[numpy_sampling] = model
        space = models[True].observation_space
        obs = {k: np.asarray(space[k].sample()) for k in space.spaces}
        for _ in range(args.rounds):
            for numpy_sampling, model in models.items():
                start = time.perf_counter()
                for _ in range(args.calls):
                    model.predict(obs, deterministic=False)
                call_ms[numpy_sampling].append((time.perf_counter() - start) / args.calls * 1e3)
                start_steps, start = model.num_timesteps, time.perf_counter()
                model.learn(total_timesteps=args.steps, reset_num_timesteps=False)
                elapsed = time.perf_counter() - start
                rates[numpy_sampling].append((model.num_timesteps - start_steps) / elapsed)
    print(
        f"| exploration actions ({args.preset}) | predict (ms, median) | rounds "
        "| training steps/s (median) | rounds |"
    )
    print("|---|---|---|---|---|")
    for numpy_sampling in (False, True):
        c, r = call_ms[numpy_sampling], rates[numpy_sampling]
        print(
            f"| {labels[numpy_sampling]} | {statistics.median(c):.3f} | {', '.join(f'{v:.3f}' for v in c)} | "
            f"{statistics.median(r):.1f} | {', '.join(f'{v:.1f}' for v in r)} |"
        )
    speedup = statistics.median(rates[True]) / statistics.median(rates[False])
    print(f"training steps/s, numpy / SBX: {speedup:.3f}x")


if __name__ == "__main__":
    main()
