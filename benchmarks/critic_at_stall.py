"""What the critics think where the deterministic actor stops: Q over an action grid at the end.

    python benchmarks/critic_at_stall.py RUN_DIR --goal X Y [--goal X Y ...] [--best] [--grid 21]

Drives the run's deterministic actor (its final model, or with ``--best`` its best validated one)
to each goal in the env, then, at the state the episode ends in, evaluates the critics (the
minimum of the two, in inference mode, as CrossQ's actor update reads them) at the actor's own
action and over a ``--grid`` x ``--grid`` grid of normalised actions (v, omega) in [-1, 1]².
Prints Q of the actor's first action at the start, the episode's end (distance, steps, success),
Q of the actor's action there, the grid's best actions and their Q, and Q at the grid's corners
(full speed ahead or back, full left or right). A stalled actor whose critics rank another action
well above its own is failing to follow them; one whose critics rank its own action best has
critics that want it there. The values are soft Q-values (they include the entropy bonus).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.evaluation.metrics import succeeded
from dasmr.evaluation.rollout import rollout
from dasmr.training.loading import load_run_model
from dasmr.training.rundir import load_run_config


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("run", type=Path, help="a run directory")
    parser.add_argument("--goal", nargs=2, type=float, action="append", required=True, metavar=("X", "Y"))
    parser.add_argument("--best", action="store_true", help="the best validated model")
    parser.add_argument("--grid", type=int, default=21, help="grid points per action dimension")
    args = parser.parse_args()
    config = load_run_config(args.run)
    if config.algo.algorithm != "crossq":
        parser.error(f"this reads CrossQ's batch-normalised critics; {args.run} is {config.algo.algorithm}")
    model = load_run_model(args.run, best=args.best)
    env = DASMRGoalEnv(config.env)
    policy, critics = model.policy, model.policy.qf_state
    axis = np.linspace(-1.0, 1.0, args.grid, dtype=np.float32)
    grid = np.array([(v, w) for v in axis for w in axis], dtype=np.float32)

    def q_values(obs: dict[str, np.ndarray], actions: np.ndarray) -> np.ndarray:
        flat, _ = policy.prepare_obs(obs)
        both = critics.apply_fn(
            {"params": critics.params, "batch_stats": critics.batch_stats},
            jnp.asarray(np.repeat(flat, len(actions), axis=0)),
            jnp.asarray(actions),
            train=False,
        )
        return np.asarray(both).min(axis=0).reshape(-1)

    for goal in args.goal:
        episode = rollout(env, model, goal)
        # The env is deterministic: the same actions from the same reset reach the same last state.
        obs, _ = env.reset(options={"goal": tuple(goal)})
        first = np.asarray(episode.action[0], dtype=np.float32).reshape(1, 2)
        print(
            f"goal ({goal[0]:.2f}, {goal[1]:.2f}): Q of the actor's first action at the start "
            f"{q_values(obs, first)[0]:.1f}"
        )
        for action in episode.action[:-1]:
            obs, *_ = env.step(action)
        own = np.asarray(episode.action[-1], dtype=np.float32).reshape(1, 2)
        q_own, q_grid = q_values(obs, own)[0], q_values(obs, grid)
        top = np.argsort(-q_grid)[:5]
        corners = [0, args.grid - 1, len(grid) - args.grid, len(grid) - 1]
        print(
            f"  ends {episode.distance[-1]:.3f} m from the goal after "
            f"{episode.steps} steps, success {succeeded(episode)}"
        )
        print(
            f"  actor's action ({own[0, 0]:+.2f}, {own[0, 1]:+.2f}): Q {q_own:.1f}; "
            f"grid median {np.median(q_grid):.1f}"
        )
        print(
            "  best of the grid: "
            + ", ".join(f"({grid[i, 0]:+.1f}, {grid[i, 1]:+.1f}) {q_grid[i]:.1f}" for i in top)
        )
        print(
            "  corners: "
            + ", ".join(f"({grid[i, 0]:+.0f}, {grid[i, 1]:+.0f}) {q_grid[i]:.1f}" for i in corners)
        )
    env.close()


if __name__ == "__main__":
    main()
