"""Training throughput of each preset, end to end (model.learn on the real env), side by side.

    python benchmarks/presets.py [--presets fast paper baseline] [--steps 2000] [--rounds 3]

An entry may carry overrides after a "+" each, as ``--set`` takes them, to time a preset against a
variant of itself: ``--presets fast fast+networks.goal_frame_features=false``. The timed steps
are a run's first ones, so a late setting is timed by setting it run-long:
``--presets fast fast+algo.critic_target_pessimism=0.5`` times the blended critic target that
`fast` uses from 250k.

For each preset it builds the run's real model, learns past learning_starts (buffer fill and JIT
compilation), then times ``--rounds`` stretches of ``--steps`` environment steps, cycling through
the presets so that every preset sees the same machine load. Prints the median steps/s per preset,
its ratio to the paper preset and the projected wall-clock of the preset's full run.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import jax

from dasmr.training.config import apply_overrides
from dasmr.training.presets import preset
from dasmr.training.train import build_model, make_env, set_step_settings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["fast", "paper", "baseline"])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"JAX {jax.__version__} on {jax.default_backend()}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        models = {}
        for name in args.presets:
            base, *overrides = name.split("+")
            config = apply_overrides(preset(base), overrides)
            model = build_model(config, make_env(config), Path(tmp) / name)
            set_step_settings(model, config)
            model.learn(total_timesteps=config.algo.learning_starts + 2 * config.algo.train_freq)
            models[name] = (config, model)
        rates: dict[str, list[float]] = {name: [] for name in args.presets}
        for _ in range(args.rounds):
            for name, (_, model) in models.items():
                start_steps, start = model.num_timesteps, time.perf_counter()
                model.learn(total_timesteps=args.steps, reset_num_timesteps=False)
                rates[name].append((model.num_timesteps - start_steps) / (time.perf_counter() - start))
    reference = statistics.median(rates["paper"]) if "paper" in rates else None
    print("| preset | training steps/s (median) | rounds | vs paper | full run | projected wall-clock |")
    print("|---|---|---|---|---|---|")
    for name, (config, _) in models.items():
        rate = statistics.median(rates[name])
        ratio = f"{rate / reference:.2f}x" if reference else "-"
        total = config.algo.total_timesteps
        print(
            f"| {name} | {rate:.1f} | {', '.join(f'{r:.1f}' for r in rates[name])} | {ratio} | "
            f"{total:,} steps | {total / rate / 60:.0f} min |"
        )


if __name__ == "__main__":
    main()
