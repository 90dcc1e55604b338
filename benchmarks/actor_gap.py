"""How far the deterministic actor is from its own critic's best action, along real rollouts.

    python benchmarks/actor_gap.py RUN_OR_MODEL [...] [--goals 12] [--every 20] [--goal-seed 31]

For each CrossQ model (a run directory's final model, or a model zip), drives the deterministic
actor to ``--goals`` goals and, every ``--every`` steps, compares the critic (the smaller of the
two Q heads, in inference mode, as the actor's loss uses it) at the actor's action with its best
value over a 21 x 11 grid of (v, omega) actions. Prints per model the median gap
(max over the grid - Q at the actor's action), the median spread of Q over the grid, and the share
of states where the gap exceeds a quarter of the spread; the same for states within 0.4 m of the
goal. A gap near zero means the actor follows its critic; a large one, that it lags behind it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from dasmr.deploy.export import export_policy
from dasmr.envs.config import EnvConfig
from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.training.loading import load_model, load_run_model
from dasmr.training.rundir import load_run_config

NEAR_GOAL_M = 0.4
GRID = np.array([[v, w] for v in np.linspace(-1, 1, 21) for w in np.linspace(-1, 1, 11)], np.float32)


def critic(model: OffPolicyAlgorithm, obs: dict[str, np.ndarray], actions: np.ndarray) -> np.ndarray:
    """min over the two Q heads at ``obs`` for each action (inference-mode batch norm)."""
    flat = np.asarray(model.policy.prepare_obs(obs)[0]).reshape(1, -1)
    state = model.policy.qf_state
    q = state.apply_fn(
        {"params": state.params, "batch_stats": state.batch_stats},
        np.repeat(flat, len(actions), axis=0),
        actions,
        train=False,
    )
    return np.asarray(q).min(axis=0).ravel()


def gaps(
    model: OffPolicyAlgorithm, env: DASMRGoalEnv, goals: list[tuple[float, float]], every: int
) -> np.ndarray:
    """Rows (gap, spread, near goal) for every ``every``-th state of each rollout."""
    policy = export_policy(model, {})
    rows = []
    for goal in goals:
        obs, _ = env.reset(options={"goal": goal})
        step, done = 0, False
        while not done:
            action, _ = policy.predict(obs)
            if step % every == 0:
                q_grid = critic(model, obs, GRID)
                q_actor = critic(model, obs, np.asarray(action, np.float32).reshape(1, 2))[0]
                near = np.hypot(*(obs["desired_goal"] - obs["achieved_goal"])) < NEAR_GOAL_M
                rows.append((q_grid.max() - q_actor, q_grid.max() - q_grid.min(), near))
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
            step += 1
    return np.array(rows, dtype=np.float64)


def load(path: Path) -> tuple[OffPolicyAlgorithm, EnvConfig | None]:
    """A run directory's final model and task, or a bare model zip (the paper's task)."""
    if path.is_dir():
        return load_run_model(path), load_run_config(path).env
    return load_model(path, "crossq"), None


def summary(rows: np.ndarray) -> str:
    """Table cells: states, median gap, median spread, share of gaps above a quarter spread."""
    if not len(rows):
        return "0 | - | - | -"
    share = np.mean(rows[:, 0] > rows[:, 1] / 4)
    return f"{len(rows)} | {np.median(rows[:, 0]):.2f} | {np.median(rows[:, 1]):.2f} | {share:.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+", type=Path, help="run directories or CrossQ model zips")
    parser.add_argument("--goals", type=int, default=12)
    parser.add_argument("--every", type=int, default=20)
    parser.add_argument("--goal-seed", type=int, default=31)
    args = parser.parse_args()
    cells = "states | median gap | median Q spread | gap > spread/4"
    print(f"| model | all {cells} | within {NEAR_GOAL_M} m of the goal: {cells} |")
    print("|---" * 9 + "|")
    for path in args.models:
        model, env_config = load(path)
        env = DASMRGoalEnv(env_config)
        rows = gaps(model, env, unseen_goals(env.config, args.goals, args.goal_seed), args.every)
        env.close()
        print(f"| {path} | {summary(rows)} | {summary(rows[rows[:, 2] > 0])} |")


if __name__ == "__main__":
    main()
