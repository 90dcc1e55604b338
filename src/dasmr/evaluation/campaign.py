"""``dasmr evaluate``: run directories and goal sets in, episodes, metrics and Table II out."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from dasmr.configio import from_dict
from dasmr.deploy.export import export_policy
from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.envs.config import EnvConfig
from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.evaluation.evaluate import (
    GoalSetResult,
    RolloutJob,
    check_spaces,
    rollout_goal_sets,
    table_markdown,
    write_goal_set,
)
from dasmr.evaluation.goalsets import (
    UNSEEN_SEED,
    grid_goals,
    load_goal_file,
    seen_goals,
    unseen_goals,
)
from dasmr.evaluation.rollout import Policy
from dasmr.training.loading import load_run_model
from dasmr.training.rundir import load_run_config

TABLE = "table.md"
GOAL_SETS = ("seen", "unseen", "both", "none")


@dataclass(frozen=True)
class Candidate:
    """Something to evaluate: a label, a policy, the task it was trained for, its training seed,
    and whether its actions are the policy's mode (True) or samples of it (False)."""

    label: str
    policy: Policy
    env_config: EnvConfig
    training_seed: int
    deterministic: bool = True


def candidate_from_run(run_dir: Path, stochastic: bool = False, best: bool = False) -> Candidate:
    """A run directory's model (final, else newest checkpoint) with its env config and seed;
    ``best``: the run's best validated model instead, labelled ``<run>-best``.

    The model's deterministic actor is exported to a numpy MLP for the rollouts: its actions equal
    ``model.predict(obs, deterministic=True)`` to about 1e-6 (tests/deploy) at a fraction of the
    per-step cost of a JAX call. ``stochastic=True`` keeps the SBX model instead and samples its
    actions (the exploring actor the critics were trained on), labelled ``<run>-stochastic`` so
    its results sit beside the deterministic ones rather than replacing them.
    """
    run_dir = Path(run_dir)
    config = load_run_config(run_dir)
    model = load_run_model(run_dir, best)
    env = DASMRGoalEnv(config.env)
    try:
        check_spaces(model, env, run_dir.name)
    finally:
        env.close()
    label = f"{run_dir.name}-best" if best else run_dir.name
    if stochastic:
        return Candidate(f"{label}-stochastic", model, config.env, config.algo.seed, False)
    policy = export_policy(model, {"source": str(run_dir)})
    return Candidate(label, policy, config.env, config.algo.seed)


def candidate_from_export(path: Path, label: str | None = None) -> Candidate:
    """An exported policy (``dasmr export --format npz``, or a shipped pretrained one) with the env
    config and training seed its metadata records, so it is evaluated on the task it learned."""
    path = Path(path)
    policy = NumpyPolicy.load(path)
    env_data, seed = policy.metadata.get("env"), policy.metadata.get("seed")
    if not isinstance(env_data, dict) or not isinstance(seed, int):
        raise ValueError(f"{path} lacks the env config or training seed: re-export it with dasmr export")
    return Candidate(label or path.stem, policy, from_dict(EnvConfig, env_data), seed)


def planner_candidate(env_config: EnvConfig | None = None, training_seed: int = 9527) -> Candidate:
    """The classical baseline: Reeds-Shepp planner + path tracker, on the paper's task."""
    from dasmr.planning.tracker import PathTracker

    return Candidate("reeds-shepp-planner", PathTracker(), env_config or EnvConfig(), training_seed)


def goal_sets_for(
    candidate: Candidate,
    which: str,
    episodes: int,
    unseen_seed: int = UNSEEN_SEED,
    goal_file: Path | None = None,
    grid_spacing_m: float | None = None,
) -> dict[str, list[tuple[float, float]]]:
    """The goal sets to evaluate a candidate on, by name ("none" skips seen and unseen)."""
    if which not in GOAL_SETS:
        raise ValueError(f"--goals must be one of {', '.join(GOAL_SETS)}, got {which!r}")
    if episodes <= 0:
        raise ValueError(f"--episodes must be positive, got {episodes}")
    sets: dict[str, list[tuple[float, float]]] = {}
    if which in ("seen", "both"):
        sets["seen"] = seen_goals(candidate.env_config, candidate.training_seed, episodes)
    if which in ("unseen", "both"):
        sets["unseen"] = unseen_goals(candidate.env_config, episodes, unseen_seed)
    if goal_file is not None:
        sets[Path(goal_file).stem] = load_goal_file(goal_file, candidate.env_config)
    if grid_spacing_m is not None:
        sets["grid"] = grid_goals(candidate.env_config, grid_spacing_m)[0]
    if not sets:
        raise ValueError("no goal set chosen: use --goals seen|unseen|both, --goal-file or --grid")
    return sets


def evaluate_candidates(
    candidates: Sequence[Candidate],
    out: Path,
    which: str = "both",
    episodes: int = 100,
    unseen_seed: int = UNSEEN_SEED,
    goal_file: Path | None = None,
    grid_spacing_m: float | None = None,
    reference_lengths: Callable[[EnvConfig, list[tuple[float, float]]], list[float]] | None = None,
    workers: int | None = None,
) -> tuple[list[GoalSetResult], str]:
    """Evaluate every candidate on every goal set; write ``out/<label>/<set>/`` and the table.

    ``reference_lengths`` (e.g. the planner's shortest feasible paths) adds ``spl_feasible``.
    ``workers``: processes that roll the exported policies' goal sets out side by side (default:
    one per CPU core; :func:`~dasmr.evaluation.evaluate.rollout_goal_sets`). Nothing is written
    until every rollout has finished.
    """
    labels = [c.label for c in candidates]
    if len(set(labels)) != len(labels):
        raise ValueError(f"two candidates share a label ({labels}); rename a run directory")
    sets = [
        (candidate, name, goals)
        for candidate in candidates
        for name, goals in goal_sets_for(
            candidate, which, episodes, unseen_seed, goal_file, grid_spacing_m
        ).items()
    ]
    jobs = [RolloutJob(c.policy, c.env_config, goals, c.deterministic) for c, _, goals in sets]
    results = [
        write_goal_set(
            recorded,
            candidate.env_config,
            Path(out) / candidate.label / name,
            candidate.label,
            name,
            reference_lengths(candidate.env_config, goals) if reference_lengths else None,
            candidate.deterministic,
        )
        for (candidate, name, goals), recorded in zip(sets, rollout_goal_sets(jobs, workers), strict=True)
    ]
    table = table_markdown(results)
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / TABLE).write_text(table)
    return results, table
