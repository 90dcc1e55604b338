"""HER batch sampling with the buffer's structured reward flags against SB3's deep-copied info dicts.

Fills the `fast` preset's replay buffer (CrossQ + SafetyHerReplayBuffer) with random-action
episodes, then times, interleaved in rounds in one process, ``buffer.sample(n)`` for one update
block of the preset (batch x gradient_steps transitions) with the stored flags in the buffer's
``RewardFlagStore`` (one structured array) and as SB3 keeps infos (an object array of dicts,
here of the two flag entries only, deep-copied per batch), and prints the medians and their
ratio. Both give identical rewards (tests/training/test_her.py).

    python benchmarks/her_sampling.py [--steps 5000] [--rounds 15]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from dasmr.training.her_buffer import RewardFlagStore, SafetyHerReplayBuffer
from dasmr.training.presets import fast
from dasmr.training.train import build_model, make_env


def sample_ms(buffer: SafetyHerReplayBuffer, n: int) -> float:
    start = time.perf_counter()
    buffer.sample(n)
    return 1e3 * (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="random-action steps in the buffer")
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args()
    config = fast()
    n = config.algo.batch_size * config.algo.gradient_steps
    env = make_env(config)
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, env, Path(tmp))
        model.learning_starts = args.steps + 1  # collect only: no updates, random actions
        model.learn(total_timesteps=args.steps, progress_bar=False)
    buffer = model.replay_buffer
    assert isinstance(buffer, SafetyHerReplayBuffer)
    store = buffer.infos
    assert isinstance(store, RewardFlagStore)
    names = store.flags.dtype.names
    dicts = np.array([[dict(zip(names, map(bool, f), strict=True)) for f in row] for row in store.flags])
    structured, copied = [], []
    for _ in range(args.rounds):
        buffer.infos = store
        structured.append(sample_ms(buffer, n))
        buffer.infos = dicts
        copied.append(sample_ms(buffer, n))
    env.close()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"buffer: {buffer.size()} transitions; one sample = {n} transitions (an 8-update block)")
    print(f"structured flags (RewardFlagStore): median {statistics.median(structured):.2f} ms")
    print(f"deep-copied info dicts (SB3):       median {statistics.median(copied):.2f} ms")
    ratios = [c / s for c, s in zip(copied, structured, strict=True)]
    print(f"dicts / structured: median {statistics.median(ratios):.2f}x")


if __name__ == "__main__":
    main()
