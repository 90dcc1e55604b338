"""Cost of the actor's moving average (``validation.average_decay``): one fold of the actor into
the average, which a run makes after every update phase, and the export of the average that
each validation adds.

    python benchmarks/actor_average.py [--preset fast] [--calls 500]

Builds the preset's model, learns past learning_starts, then times ``--calls`` folds (each after
one update phase, as in a run) and ``--calls`` exports of the average; prints medians, and the
fold's cost per environment step of the preset (one fold per ``train_freq`` steps).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from dasmr.deploy.export import export_policy
from dasmr.training.averaging import ActorAverage
from dasmr.training.presets import preset
from dasmr.training.train import build_model, make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="fast")
    parser.add_argument("--calls", type=int, default=500)
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    config = preset(args.preset)
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, make_env(config), Path(tmp))
        model.learn(total_timesteps=config.algo.learning_starts + 4 * config.algo.train_freq)
        average = ActorAverage(0.9998)
        average.update(model)
        fold_ms, export_ms = [], []
        for _ in range(args.calls):
            model._n_updates += config.algo.gradient_steps  # a phase's updates, without their cost
            start = time.perf_counter()
            average.update(model)
            fold_ms.append((time.perf_counter() - start) * 1e3)
            start = time.perf_counter()
            with average.installed(model):
                export_policy(model, {})
            export_ms.append((time.perf_counter() - start) * 1e3)
    fold, every = statistics.median(fold_ms), config.algo.train_freq
    print(f"preset {args.preset}: actor {list(config.networks.actor_units)}, train_freq {every}")
    print(f"fold into the average: median {fold:.3f} ms ({fold / every:.4f} ms per env step)")
    print(f"export of the average (per validation): median {statistics.median(export_ms):.3f} ms")


if __name__ == "__main__":
    main()
