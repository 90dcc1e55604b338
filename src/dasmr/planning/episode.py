"""``dasmr plan``: plan to one goal, drive the plan in the env, report what happened."""

from __future__ import annotations

from pathlib import Path

from dasmr.envs.config import EnvConfig
from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.envs.goals import validate_goal
from dasmr.evaluation.metrics import summarize
from dasmr.evaluation.rollout import rollout
from dasmr.planning.tracker import PathTracker


def plan_and_drive(
    goal: tuple[float, float], figure: Path | None = None, config: EnvConfig | None = None
) -> dict[str, object]:
    """Plan, track, and summarise one episode (and draw it when ``figure`` is given)."""
    config = config or EnvConfig()
    goal = validate_goal(config, goal)
    tracker = PathTracker()
    env = DASMRGoalEnv(config)
    try:
        episode = rollout(env, tracker, goal)
    finally:
        env.close()
    first = tracker.initial_path
    assert first is not None
    metrics = summarize([episode])
    summary: dict[str, object] = {
        "planned": first.solved,
        "planner_message": first.message,
        "planned_length_m": round(first.length_m, 3),
        "planning_time_s": round(first.planning_time_s, 3),
        "replans": tracker.replans,
        "success": metrics["success_rate"] == 100.0,
        "final_distance_m": round(float(metrics["ae_mean"]), 3),
        "driven_length_m": round(float(metrics["mean_path_length_m"]), 3),
        "spl": round(float(metrics["spl"]), 3),
        "min_clearance_m": round(float(metrics["min_clearance_m"]), 3),
        "direction_reversals": metrics["direction_reversals"],
        "steps": episode.steps,
    }
    if figure is not None:
        from dasmr.plotting.trajectories import plot_episodes

        summary["figure"] = str(plot_episodes([episode], config, figure))
    return summary
