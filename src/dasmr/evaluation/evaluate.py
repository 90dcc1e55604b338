"""Evaluate policies on goal sets: record episodes, compute metrics, write the paper's Table II."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

from gymnasium import spaces

from dasmr.configio import read_json, write_json
from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.envs.config import EnvConfig
from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.evaluation.episode import EpisodeRecord
from dasmr.evaluation.metrics import summarize
from dasmr.evaluation.rollout import Policy, run_episodes

METRICS = "metrics.json"
EPISODES = "episodes"
ENV_CONFIG = "env_config.json"

PAPER_ROWS = (
    ("Standard DRL (paper)", "seen", 29.0, 0.33, 0.19, 0.17),
    ("Standard DRL (paper)", "unseen", 24.0, 0.43, 0.40, 0.14),
    ("Ours (paper)", "seen", 97.0, 0.17, 0.21, 0.90),
    ("Ours (paper)", "unseen", 95.0, 0.15, 0.13, 0.87),
)
"""Table II of the paper: approach, goal set, SR [%], AE mean and sigma [m], SPL."""


@dataclass(frozen=True)
class GoalSetResult:
    """Metrics of one policy on one goal set, and where its episodes were written."""

    label: str
    goal_set: str
    metrics: dict[str, object]
    folder: Path


def check_spaces(policy: Policy, env: DASMRGoalEnv, name: str) -> None:
    """Refuse a model trained for other observation or action spaces than the env's."""
    for attr in ("observation_space", "action_space"):
        expected = getattr(env, attr)
        actual = getattr(policy, attr, None)
        if actual is None:
            continue
        if not _same_space(actual, expected):
            raise ValueError(
                f"{name}: the model's {attr} {actual} does not match the env's {expected}; was it "
                "trained on another task or env version?"
            )


def _same_space(a: spaces.Space, b: spaces.Space) -> bool:
    if isinstance(a, spaces.Dict) and isinstance(b, spaces.Dict):
        return set(a.spaces) == set(b.spaces) and all(_same_space(a[k], b[k]) for k in a.spaces)
    return getattr(a, "shape", None) == getattr(b, "shape", None) and type(a) is type(b)


def rollout_goal_set(
    policy: Policy, env_config: EnvConfig, goals: Sequence[tuple[float, float]], deterministic: bool = True
) -> list[EpisodeRecord]:
    """Roll out ``policy`` to every goal, one episode each, in a fresh env of ``env_config``."""
    env = DASMRGoalEnv(env_config)
    try:
        return run_episodes(env, policy, goals, deterministic)
    finally:
        env.close()


@dataclass(frozen=True)
class RolloutJob:
    """One policy's episodes to one goal set: what :func:`rollout_goal_sets` runs."""

    policy: Policy
    env_config: EnvConfig
    goals: Sequence[tuple[float, float]]
    deterministic: bool = True


def rollout_goal_sets(jobs: Sequence[RolloutJob], workers: int | None = None) -> list[list[EpisodeRecord]]:
    """The episodes of every job, in order. The jobs whose policy is an exported numpy MLP run in
    up to ``workers`` spawned processes side by side (default: one per CPU core this process may
    use); the others (an SBX model, the planner) run here meanwhile. Each job rolls out in a fresh
    env either way, so its episodes are the same wherever it ran (tests/evaluation)."""
    workers = len(os.sched_getaffinity(0)) if workers is None else workers
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    parallel = {i for i, job in enumerate(jobs) if isinstance(job.policy, NumpyPolicy)}
    if workers == 1 or len(parallel) < 2:
        return [_rollout(job) for job in jobs]
    # Spawned, not forked: the caller may hold JAX's threads (a loaded SBX model).
    with ProcessPoolExecutor(min(workers, len(parallel)), mp_context=get_context("spawn")) as pool:
        futures = {i: pool.submit(_rollout, jobs[i]) for i in sorted(parallel)}
        here = {i: _rollout(job) for i, job in enumerate(jobs) if i not in parallel}
        return [futures[i].result() if i in parallel else here[i] for i in range(len(jobs))]


def _rollout(job: RolloutJob) -> list[EpisodeRecord]:
    """The episodes of one job (here or in a worker process)."""
    return rollout_goal_set(job.policy, job.env_config, job.goals, job.deterministic)


def goal_set_metrics(
    policy: Policy, env_config: EnvConfig, goals: Sequence[tuple[float, float]]
) -> dict[str, object]:
    """The deterministic policy's metrics on ``goals``, nothing written (what validation needs,
    in the training process or in a worker process: this module imports no JAX)."""
    return summarize(rollout_goal_set(policy, env_config, goals))


def write_goal_set(
    episodes: Sequence[EpisodeRecord],
    env_config: EnvConfig,
    folder: Path,
    label: str,
    goal_set: str,
    reference_lengths: Sequence[float] | None = None,
    deterministic: bool = True,
) -> GoalSetResult:
    """Write recorded episodes and their ``metrics.json`` to ``folder``; their result."""
    save_episodes(episodes, folder / EPISODES)
    metrics = {
        "label": label,
        "goal_set": goal_set,
        "deterministic": deterministic,
        **summarize(episodes, reference_lengths),
    }
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / ENV_CONFIG, env_config)
    (folder / METRICS).write_text(json.dumps(metrics, indent=2))
    return GoalSetResult(label, goal_set, metrics, folder)


def save_episodes(episodes: Sequence[EpisodeRecord], folder: Path) -> None:
    """Write episodes as ``episode_000.npz``, ``episode_001.npz``, ... (replacing older ones)."""
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("episode_*.npz"):
        old.unlink()
    for i, episode in enumerate(episodes):
        episode.save(folder / f"episode_{i:03d}.npz")


def load_episodes(folder: Path) -> list[EpisodeRecord]:
    """Episodes of a goal-set folder (the folder itself or its ``episodes/``)."""
    folder = Path(folder)
    if (folder / EPISODES).is_dir():
        folder = folder / EPISODES
    files = sorted(folder.glob("episode_*.npz"))
    if not files:
        raise FileNotFoundError(f"no episode_*.npz files in {folder}: run dasmr evaluate first")
    return [EpisodeRecord.load(f) for f in files]


def load_goal_set(folder: Path) -> tuple[list[EpisodeRecord], EnvConfig]:
    """Episodes of an evaluated goal set and the env config they were recorded with."""
    folder = Path(folder)
    return load_episodes(folder), read_json(folder / ENV_CONFIG, EnvConfig)


def table_markdown(results: Sequence[GoalSetResult], with_paper: bool = True) -> str:
    """Table II: SR [%] with its 95 % interval, AE (sigma) [m], SPL, and collision rate."""
    feasible = any("spl_feasible" in r.metrics for r in results)
    header = "| Approach | Goals | SR % [95 % CI] | AE (σ) m | SPL |" + (
        " SPL feasible |" if feasible else ""
    )
    header += " Collisions % | Episodes |"
    lines = [header, "|" + "---|" * (header.count("|") - 1)]
    if with_paper:
        for name, goal_set, sr, ae, sigma, spl in PAPER_ROWS:
            row = f"| {name} | {goal_set} | {sr:.0f} | {ae:.2f} ({sigma:.2f}) | {spl:.2f} |"
            lines.append(row + (" – |" if feasible else "") + " – | – |")
    for r in results:
        m = r.metrics
        low, high = m["success_rate_ci95"]
        row = (
            f"| {r.label} | {r.goal_set} | {m['success_rate']:.1f} [{low:.1f}, {high:.1f}] | "
            f"{m['ae_mean']:.3f} ({m['ae_std']:.3f}) | {m['spl']:.3f} |"
        )
        if feasible:
            row += f" {m['spl_feasible']:.3f} |" if "spl_feasible" in m else " – |"
        lines.append(row + f" {m['collision_rate']:.1f} | {m['episodes']} |")
    return "\n".join(lines) + "\n"
