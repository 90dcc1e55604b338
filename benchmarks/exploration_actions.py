"""Cost of the exploration action per environment step: SBX's JAX sampler against the numpy copy
of the actor (``algo.numpy_exploration``), with white and with pink noise
(``algo.exploration_noise_exponent`` 0 and 1), alone and inside ``model.learn``, side by side.

    python benchmarks/exploration_actions.py [--preset fast] [--calls 2000] [--steps 4000] [--rounds 3]

Builds the preset's model three times (SBX's sampler, which only draws white noise; numpy white;
numpy pink; same seed), learns each past learning_starts, then per round: times ``--calls``
stochastic ``predict`` calls of each on one observation, and ``--steps`` steps of ``model.learn``
of each, alternating so all see the same machine load. Prints medians and the ratios to SBX's.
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
    # label: (numpy_exploration, exploration_noise_exponent)
    samplers = {"SBX (JAX)": (False, 0.0), "numpy": (True, 0.0), "numpy, pink": (True, 1.0)}
    call_ms: dict[str, list[float]] = {label: [] for label in samplers}
    rates: dict[str, list[float]] = {label: [] for label in samplers}
    with tempfile.TemporaryDirectory() as tmp:
        models = {}
        for label, (numpy_sampling, beta) in samplers.items():
            algo = replace(base.algo, numpy_exploration=numpy_sampling, exploration_noise_exponent=beta)
            config = replace(base, algo=algo)
            model = build_model(config, make_env(config), Path(tmp) / label.replace(", ", "-"))
            model.learn(total_timesteps=config.algo.learning_starts + 4 * config.algo.train_freq)
            models[label] = model
        space = models["numpy"].observation_space
        obs = {k: np.asarray(space[k].sample()) for k in space.spaces}
        for _ in range(args.rounds):
            for label, model in models.items():
                start = time.perf_counter()
                for _ in range(args.calls):
                    model.predict(obs, deterministic=False)
                call_ms[label].append((time.perf_counter() - start) / args.calls * 1e3)
                start_steps, start = model.num_timesteps, time.perf_counter()
                model.learn(total_timesteps=args.steps, reset_num_timesteps=False)
                elapsed = time.perf_counter() - start
                rates[label].append((model.num_timesteps - start_steps) / elapsed)
    print(
        f"| exploration actions ({args.preset}) | predict (ms, median) | rounds "
        "| training steps/s (median) | rounds |"
    )
    print("|---|---|---|---|---|")
    for label in samplers:
        c, r = call_ms[label], rates[label]
        print(
            f"| {label} | {statistics.median(c):.3f} | {', '.join(f'{v:.3f}' for v in c)} | "
            f"{statistics.median(r):.1f} | {', '.join(f'{v:.1f}' for v in r)} |"
        )
    sbx = statistics.median(rates["SBX (JAX)"])
    for label in ("numpy", "numpy, pink"):
        print(f"training steps/s, {label} / SBX: {statistics.median(rates[label]) / sbx:.3f}x")


if __name__ == "__main__":
    main()
