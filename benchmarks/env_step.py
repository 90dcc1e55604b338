"""Env steps per second (random actions) versus the bare physics of the same scene.

Prints, from one process on one core, interleaved in rounds so machine noise hits both alike:
the DASMR-v0 step rate through ``gym.make``, the rate of 6 bare ``stepSimulation`` calls on the
same world (the physics floor of one control step), and their ratio (median over rounds).

    python benchmarks/env_step.py [--steps 2000] [--rounds 7]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import gymnasium as gym
import numpy as np

import dasmr.envs  # noqa: F401  (registers DASMR-v0)


def env_rate(env: gym.Env, actions: np.ndarray) -> float:
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def bare_rate(env: gym.Env, steps: int) -> float:
    world = env.unwrapped.world
    start = time.perf_counter()
    for _ in range(steps):
        world.step()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    env = gym.make("DASMR-v0")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    env_rates, bare_rates, ratios = [], [], []
    env_rate(env, rng.uniform(-1, 1, (500, 2)).astype(np.float32))  # warm-up
    for _ in range(args.rounds):
        # The bare stepping continues from wherever the env left the robot: same scene, same load.
        e = env_rate(env, rng.uniform(-1, 1, (args.steps, 2)).astype(np.float32))
        b = bare_rate(env, args.steps)
        env_rates.append(e)
        bare_rates.append(b)
        ratios.append(b / e)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, one core used")
    print(
        f"env steps/s (random actions, gym.make('DASMR-v0')): median {statistics.median(env_rates):.0f}"
        f"  [min {min(env_rates):.0f}, max {max(env_rates):.0f}]"
    )
    print(
        f"bare 6x stepSimulation /s (same scene):            median {statistics.median(bare_rates):.0f}"
        f"  [min {min(bare_rates):.0f}, max {max(bare_rates):.0f}]"
    )
    print(
        f"env step cost / bare physics cost: median {statistics.median(ratios):.3f}"
        f"  [min {min(ratios):.3f}, max {max(ratios):.3f}]  (target <= 1.25)"
    )


if __name__ == "__main__":
    main()
