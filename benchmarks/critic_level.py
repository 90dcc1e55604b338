"""Where a CrossQ run's critics sit against the returns they could be estimating, per checkpoint.

    python benchmarks/critic_level.py CHECKPOINT_DIR [CHECKPOINT_DIR ...] [--batch 1024] [--seed 0]

Each CHECKPOINT_DIR is one of a run's ``checkpoints/step_*`` folders (``model.zip`` and
``replay_buffer.pkl``). From its replay buffer, ``--batch`` stored transitions (the real goals,
no relabelling) are drawn; the critics (the minimum of the two) are evaluated at them in inference
mode, as CrossQ's actor update reads them, and in training mode on the joint batch of (s, a) and
(s', a' ~ π), as its critic update does, with the TD target r + γ (1 − done) (Q(s', a') − α log π),
γ being the discount the run's updates used at that step (``algo.gamma_late`` once it applies) and
Q(s', a') the blend of the two critics its updates bootstrapped from (their minimum unless
``algo.critic_target_pessimism`` or its late value say otherwise). Prints, per checkpoint: γ, that
pessimism β, the entropy coefficient α, the batch's mean reward and α·E[log π], the mean and
median Q in both modes, half the critics' mean spread |Q1 − Q2| / 2 in training mode (how far
their minimum lies below their mean), the median |TD error|, and the level of never arriving: what a
state is worth if every step paid the batch's mean reward and entropy cost forever,
(mean reward − α·E[log π]) / (1 − γ). Critics far below that level are pessimistic beyond any
policy that keeps to the batch's rewards. Reads saved files only; runs no simulator.
"""

from __future__ import annotations

import argparse
import json
import pickle
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from dasmr.training.critic_target import next_value
from dasmr.training.loading import load_model
from dasmr.training.rundir import load_run_config
from dasmr.training.schedule import critic_target_pessimism_late_step, gamma_late_step, value_at


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("checkpoints", nargs="+", type=Path, help="checkpoints/step_* folders")
    parser.add_argument("--batch", type=int, default=1024, help="transitions drawn per checkpoint")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draw")
    args = parser.parse_args()
    print(
        "| checkpoint | γ | β | α | mean reward | α·E[log π] | Q inference (mean / median) | Q training "
        "(mean / median) | half spread | median abs TD error | never arriving |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for folder in args.checkpoints:
        if not (folder / "replay_buffer.pkl").is_file():
            parser.error(f"{folder} holds no replay_buffer.pkl: give a run's checkpoints/step_* folder")
        model = load_model(folder / "model.zip", "crossq")
        algo = load_run_config(folder.parent.parent).algo
        step = int(json.loads((folder / "meta.json").read_text())["step"])
        gamma = value_at(step, algo.gamma, algo.gamma_late, gamma_late_step(algo))
        pessimism = value_at(
            step,
            algo.critic_target_pessimism,
            algo.critic_target_pessimism_late,
            critic_target_pessimism_late_step(algo),
        )
        with open(folder / "replay_buffer.pkl", "rb") as handle:
            buffer = pickle.load(handle)
        stored = buffer.buffer_size if buffer.full else buffer.pos
        pick = np.random.default_rng(args.seed).integers(0, stored, args.batch)
        keys = list(model.policy.observation_space.keys())

        def flat(
            observations: dict[str, np.ndarray], pick: np.ndarray = pick, keys: list[str] = keys
        ) -> jax.Array:
            parts = [observations[k][pick, 0].reshape(len(pick), -1) for k in keys]
            return jnp.asarray(np.concatenate(parts, axis=1), dtype=jnp.float32)

        obs, next_obs = flat(buffer.observations), flat(buffer.next_observations)
        actions = jnp.asarray(buffer.actions[pick, 0], dtype=jnp.float32)
        rewards, dones = buffer.rewards[pick, 0], buffer.dones[pick, 0]
        actor, critics = model.policy.actor_state, model.policy.qf_state
        alpha = float(model.ent_coef_state.apply_fn({"params": model.ent_coef_state.params}))
        dist = actor.apply_fn(
            {"params": actor.params, "batch_stats": actor.batch_stats}, next_obs, train=False
        )
        next_actions = dist.sample(seed=jax.random.PRNGKey(args.seed))
        entropy_cost = alpha * np.asarray(dist.log_prob(next_actions))
        variables = {"params": critics.params, "batch_stats": critics.batch_stats}
        q_inference = np.asarray(critics.apply_fn(variables, obs, actions, train=False)).min(axis=0).ravel()
        q_joint, _ = critics.apply_fn(
            variables,
            jnp.concatenate([obs, next_obs]),
            jnp.concatenate([actions, next_actions]),
            train=True,
            mutable=["batch_stats"],
            rngs={"dropout": jax.random.PRNGKey(args.seed)},
        )
        each_critic = np.asarray(q_joint)[..., 0]  # (critics, 2 * batch)
        q_training = each_critic[:, : args.batch].min(axis=0)
        q_next = np.asarray(next_value(jnp.asarray(each_critic[:, args.batch :, None]), pessimism)).ravel()
        half_spread = 0.5 * np.abs(each_critic[0] - each_critic[1]).mean()
        target = rewards + (1 - dones) * gamma * (q_next - entropy_cost)
        never = (rewards.mean() - entropy_cost.mean()) / (1 - gamma)
        print(
            f"| {folder.name} | {gamma:g} | {pessimism:g} | {alpha:.3f} | {rewards.mean():.2f} | "
            f"{entropy_cost.mean():.2f} | {q_inference.mean():.0f} / {np.median(q_inference):.0f} | "
            f"{q_training.mean():.0f} / {np.median(q_training):.0f} | {half_spread:.1f} | "
            f"{np.median(np.abs(q_training - target)):.1f} | {never:.0f} |"
        )


if __name__ == "__main__":
    main()
