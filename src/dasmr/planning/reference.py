"""Shortest feasible path lengths of goals, the reference of the ``spl_feasible`` metric.

The paper's SPL divides by the straight start-goal distance, which no car-like robot can drive
past an obstacle: even a perfect policy scores below 1. ``spl_feasible`` divides by the
planner's best collision-free Reeds-Shepp path (at the robot's true minimum turning radius)
instead. Planning takes about a second per goal, so lengths are cached in a JSON file keyed by
the task, the start and the goal.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from pathlib import Path

from dasmr.configio import to_dict
from dasmr.envs.config import EnvConfig
from dasmr.planning.reeds_shepp import PlannerConfig, plan

REFERENCE_PLANNER = PlannerConfig(time_budget_s=2.0)
"""Shortest paths: the true minimum turning radius and a longer budget than for tracking."""


def default_cache() -> Path:
    """Where lengths are cached: ``~/.cache/dasmr/feasible_lengths.json``."""
    return Path.home() / ".cache" / "dasmr" / "feasible_lengths.json"


def _key(config: EnvConfig, planner: PlannerConfig, goal: Sequence[float]) -> str:
    task = json.dumps(
        [
            to_dict(config.robot),
            to_dict(config.scene),
            config.distance_threshold_m,
            config.collision_margin_m,
            to_dict(planner),
        ],
        sort_keys=True,
    )
    digest = hashlib.sha256(task.encode()).hexdigest()[:16]
    return f"{digest}:{goal[0]:.6f},{goal[1]:.6f}"


def feasible_lengths(
    config: EnvConfig,
    goals: Sequence[Sequence[float]],
    cache: Path | None = None,
    planner: PlannerConfig = REFERENCE_PLANNER,
) -> list[float]:
    """The planner's shortest path length [m] from the start pose to each goal.

    Where the planner finds no path within its budget the straight-line distance stands in (so
    the metric stays defined; such goals are rare and reported by ``plan``).
    """
    cache = Path(cache) if cache is not None else default_cache()
    known: dict[str, float] = json.loads(cache.read_text()) if cache.is_file() else {}
    start = (*config.scene.start_xy_m, config.scene.start_yaw_rad)
    lengths = []
    changed = False
    for goal in goals:
        key = _key(config, planner, goal)
        if key not in known:
            known[key] = plan(config, start, (float(goal[0]), float(goal[1])), planner).length_m
            changed = True
        length = float(known[key])
        straight = math.hypot(goal[0] - start[0], goal[1] - start[1])
        lengths.append(length if math.isfinite(length) else straight)
    if changed:
        cache.parent.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_name(cache.name + ".tmp")
        tmp.write_text(json.dumps(known))  # Python's json round-trips Infinity
        tmp.replace(cache)
    return lengths
