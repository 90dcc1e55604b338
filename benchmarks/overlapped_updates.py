"""Would collecting a rollout while the update phase computes make a `fast` step cheaper?

    python benchmarks/overlapped_updates.py [--set algo.batch_size=256] [--blocks 40] [--rounds 5]

JAX dispatches a jitted call asynchronously: SBX's CrossQ update phase returns at once, and only
its ``.item()`` logging waits for it. This times one `fast` block (one update phase of
``gradient_steps`` updates, then ``train_freq`` environment steps) two ways, alternating rounds:

* in order, as SB3 and SBX run it: the update phase, wait for it, then the env steps with the
  numpy copy of the actor it produced;
* overlapped: dispatch the update phase, step the env meanwhile with the copy of the actor from
  before it (one update phase stale), then wait.

The model is the preset's real one past learning_starts; the env steps use a second env, so the
replay buffer is the same for both ways. Prints the median milliseconds per block of each way and
their ratio. A measurement of what overlap could buy, not a training mode: nothing here changes
how ``dasmr train`` runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import jax
import numpy as np
from sbx.common.type_aliases import ReplayBufferSamplesNp

from dasmr.training.config import apply_overrides
from dasmr.training.exploration import GaussianNumpyActor, gaussian_actor
from dasmr.training.presets import preset
from dasmr.training.train import build_model, make_env


def sampled_batch(model: Any, batch_size: int, gradient_steps: int) -> ReplayBufferSamplesNp:
    """One update phase's transitions, laid out as SBX's CrossQ.train passes them to its update."""
    data = model.replay_buffer.sample(batch_size * gradient_steps, env=None)
    keys = list(model.observation_space.keys())
    return ReplayBufferSamplesNp(
        np.concatenate([data.observations[k].numpy() for k in keys], axis=1),
        data.actions.numpy(),
        np.concatenate([data.next_observations[k].numpy() for k in keys], axis=1),
        data.dones.numpy().flatten(),
        data.rewards.numpy().flatten(),
        np.full((batch_size * gradient_steps,), model.gamma, dtype=np.float32),
    )


def dispatch_update(model: Any, batch_size: int, gradient_steps: int) -> tuple[jax.Array, ...]:
    """SBX CrossQ's update phase without its ``.item()`` logging: returns before XLA finishes."""
    data = sampled_batch(model, batch_size, gradient_steps)
    policy = model.policy
    (policy.qf_state, policy.actor_state, model.ent_coef_state, model.key, losses) = model._train(
        model.target_entropy,
        gradient_steps,
        data,
        model.policy_delay,
        (model._n_updates + 1) % model.policy_delay,
        policy.qf_state,
        policy.actor_state,
        model.ent_coef_state,
        model.key,
    )
    model._n_updates += gradient_steps
    return losses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.FIELD=VALUE")
    parser.add_argument("--blocks", type=int, default=40, help="blocks per round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    config = apply_overrides(preset("fast"), args.overrides)
    a = config.algo
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"JAX {jax.__version__} on {jax.default_backend()}; batch {a.batch_size}, "
        f"{a.gradient_steps} updates per {a.train_freq} env steps"
    )
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, make_env(config), Path(tmp) / "tb")
        model.learn(total_timesteps=a.learning_starts + 2000)  # buffer filled, update compiled
    env = make_env(config)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=1)

    def env_steps(actor: GaussianNumpyActor) -> None:
        nonlocal obs
        for _ in range(a.train_freq):
            noise = rng.standard_normal(env.action_space.shape).astype(np.float32)
            obs, _, terminated, truncated, _ = env.step(actor.sample(obs, noise))
            if terminated or truncated:
                obs, _ = env.reset()

    def in_order() -> None:
        jax.block_until_ready(dispatch_update(model, a.batch_size, a.gradient_steps))
        env_steps(gaussian_actor(model))

    def overlapped() -> None:
        actor = gaussian_actor(model)  # the previous phase's actor, already computed
        losses = dispatch_update(model, a.batch_size, a.gradient_steps)
        env_steps(actor)
        jax.block_until_ready(losses)

    ways = {"in order": in_order, "overlapped": overlapped}
    for way in ways.values():  # warm both paths
        for _ in range(5):
            way()
    times: dict[str, list[float]] = {name: [] for name in ways}
    for _ in range(args.rounds):
        for name, way in ways.items():
            start = time.perf_counter()
            for _ in range(args.blocks):
                way()
            times[name].append((time.perf_counter() - start) / args.blocks * 1000)
    medians = {name: statistics.median(t) for name, t in times.items()}
    for name, t in times.items():
        rounds = ", ".join(f"{x:.1f}" for x in t)
        print(f"{name:>10}: {medians[name]:6.2f} ms per block (median; rounds {rounds})")
    print(f"in order / overlapped: {medians['in order'] / medians['overlapped']:.2f}x")


if __name__ == "__main__":
    main()
