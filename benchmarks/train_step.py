"""Where a training step's time goes, per critic width: env, HER sampling, the update, and the
update against the floating-point work it must do at this machine's measured matmul rate.

    python benchmarks/train_step.py [--widths 1024 512 256] [--updates 30] [--steps 400]

For each width it builds the run's real model (CrossQ + the safety HER buffer, paper settings
otherwise), fills the buffer with random-action episodes, then times, side by side in one process:
replay sampling alone, one full update (sampling + jitted gradient step), env steps, and a short
stretch of real training (model.learn) as the end-to-end steps/s.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from dasmr.training.config import NetworkConfig
from dasmr.training.presets import paper
from dasmr.training.train import build_model, make_env


def matmul_gflops(n: int = 1024, repeats: int = 30) -> float:
    """Measured float32 matmul rate of JAX on this machine [GFLOP/s] (median of repeats)."""
    a = jnp.ones((n, n), jnp.float32)
    f = jax.jit(lambda x: x @ x)
    f(a).block_until_ready()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f(a).block_until_ready()
        times.append(time.perf_counter() - t)
    return 2 * n**3 / statistics.median(times) / 1e9


def update_gflop(
    obs_dim: int,
    act_dim: int,
    actor: tuple[int, ...],
    critic: tuple[int, ...],
    batch: int,
    policy_delay: int,
    n_critics: int = 2,
) -> float:
    """Floating-point work of one CrossQ update [GFLOP]: matrix products only, backward = 2x forward.

    Critic step: both critics on the joint batch (s, a) and (s', a') of 2 x batch rows, forward and
    backward. Every ``policy_delay`` steps the actor step adds the actor and a critic pass on the
    batch (forward and backward through both).
    """

    def mlp(inp: int, hidden: tuple[int, ...], out: int) -> int:
        sizes = (inp, *hidden, out)
        return sum(2 * a * b for a, b in itertools.pairwise(sizes))

    critic_fwd = n_critics * mlp(obs_dim + act_dim, critic, 1)
    actor_fwd = mlp(obs_dim, actor, 2 * act_dim)
    critic_step = 3 * critic_fwd * 2 * batch + actor_fwd * 2 * batch  # next actions need the actor
    actor_step = 3 * (actor_fwd + critic_fwd) * batch
    return (critic_step + actor_step / policy_delay) / 1e9


def measure(width: int, updates: int, steps: int, gflops: float) -> dict[str, float]:
    config = dataclasses.replace(paper(), networks=NetworkConfig(critic_units=(width, width)))
    env = make_env(config)
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, env, Path(tmp))
        model.learn(total_timesteps=config.algo.learning_starts + 50, progress_bar=False)  # fill + JIT
        buffer = model.replay_buffer
        batch = config.algo.batch_size
        t = time.perf_counter()
        for _ in range(updates):
            buffer.sample(batch)
        sample_s = (time.perf_counter() - t) / updates
        t = time.perf_counter()
        for _ in range(updates):
            model.train(gradient_steps=1, batch_size=batch)
        train_s = (time.perf_counter() - t) / updates
        venv = model.get_env()
        t = time.perf_counter()
        for _ in range(steps):
            venv.step(np.array([venv.action_space.sample()]))
        env_s = (time.perf_counter() - t) / steps
        start_steps = model.num_timesteps
        t = time.perf_counter()
        model.learn(total_timesteps=steps, reset_num_timesteps=False, progress_bar=False)
        learn_rate = (model.num_timesteps - start_steps) / (time.perf_counter() - t)
    env.close()
    obs_dim = sum(int(np.prod(s.shape)) for s in model.observation_space.spaces.values())
    flop = update_gflop(
        obs_dim, 2, config.networks.actor_units, (width, width), batch, config.algo.policy_delay
    )
    return {
        "width": width,
        "sample_ms": 1e3 * sample_s,
        "train_ms": 1e3 * train_s,
        "update_ms": 1e3 * (train_s - sample_s),
        "env_ms": 1e3 * env_s,
        "gflop": flop,
        "floor_ms": 1e3 * flop / gflops,
        "learn_steps_s": learn_rate,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--widths", type=int, nargs="+", default=[1024, 512, 256])
    parser.add_argument("--updates", type=int, default=30)
    parser.add_argument("--steps", type=int, default=400)
    args = parser.parse_args()
    gflops = matmul_gflops()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"JAX {jax.__version__} on {jax.default_backend()}; float32 matmul 1024^3: {gflops:.0f} GFLOP/s"
    )
    print(
        "| critic width | update (ms) | of which HER sampling (ms) | update GFLOP | matmul floor (ms) "
        "| update / floor | env step (ms) | training steps/s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for width in args.widths:
        r = measure(width, args.updates, args.steps, gflops)
        print(
            f"| {r['width']} | {r['train_ms']:.1f} | {r['sample_ms']:.1f} | {r['gflop']:.2f} | "
            f"{r['floor_ms']:.1f} | {r['update_ms'] / r['floor_ms']:.2f} | {r['env_ms']:.2f} | "
            f"{r['learn_steps_s']:.1f} |"
        )


if __name__ == "__main__":
    main()
