"""Evaluation metrics: pure functions of recorded episodes.

Success follows :func:`dasmr.envs.success.is_success`: the centre came within d_th of the goal
within the step limit, with no collision step and never outside the workspace before (a collision
or leaving P is a failure even if the goal is reached afterwards).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from dasmr.envs.success import goal_reached, is_success
from dasmr.evaluation.episode import EpisodeRecord

REVERSAL_DEADBAND_M_S = 0.02
"""Speeds within this of zero count as standing still when counting direction reversals."""

STALL_WINDOW_STEPS = 200
"""A failure is a stall when the speed action changed sign at every one of this many last steps
(5 s at 40 Hz): the actor dithers on the spot instead of driving on."""

STOP_TRAVEL_M = 0.05
"""A failure stopped short when its centre travelled less than this over its last
``STALL_WINDOW_STEPS`` steps: it ended standing, dithering or not."""

NEAR_MISS_M = 0.5
"""A failure without collision or leaving P is a near miss when it ends within this of its goal [m]."""

NO_PROGRESS_M = 0.1
"""A failure without collision or leaving P made no progress when it never came this much closer
to its goal than it started [m]: the robot never left the start (session 15: half of seed 8's
failures, every one a goal behind the obstacle)."""

GOAL_SIDES = ("ahead", "beside", "behind")
"""Where the goal lies in the robot's frame: bearing under 45 deg, 45-135 deg, over 135 deg."""


def first_arrival(e: EpisodeRecord) -> int | None:
    """Index of the first step whose resulting state lies within d_th (collided or not), or None."""
    hits = np.flatnonzero(goal_reached(e.distance[1:], e.distance_threshold_m))
    return int(hits[0]) if hits.size else None


def success_step(e: EpisodeRecord) -> int | None:
    """The first step at which the episode succeeded, or None if it never did."""
    # Only the first arrival counts: if a collision spoilt it, it spoils every later one too.
    t = first_arrival(e)
    if t is None:
        return None
    collided, left = bool(e.collision[: t + 1].any()), bool(e.out_of_bounds[: t + 1].any())
    return t + 1 if is_success(True, collided, left) else None


def succeeded(e: EpisodeRecord) -> bool:
    """Whether the episode is a success."""
    return success_step(e) is not None


def path_length(e: EpisodeRecord, last_steps: int | None = None) -> float:
    """Length of the path of the centre [m]: the whole episode's, or its last ``last_steps``'."""
    start = 0 if last_steps is None else max(len(e.x) - 1 - last_steps, 0)
    return float(np.hypot(np.diff(e.x[start:]), np.diff(e.y[start:])).sum())


def straight_line_length(e: EpisodeRecord) -> float:
    """Start-goal distance [m]: the paper's reference length for SPL."""
    return float(np.hypot(*(e.goal - e.start)))


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a success proportion, in [0, 1]."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))


def spl(episodes: Sequence[EpisodeRecord], reference_lengths: Sequence[float] | None = None) -> float:
    """Success weighted by path length (Anderson et al. 2018): mean of S_i l_i / max(p_i, l_i).

    l_i is the straight-line start-goal distance unless ``reference_lengths`` gives another
    (e.g. the shortest feasible path of a planner).
    """
    if not episodes:
        return math.nan
    if reference_lengths is None:
        reference_lengths = [straight_line_length(e) for e in episodes]
    if len(reference_lengths) != len(episodes):
        raise ValueError("need one reference length per episode")
    total = 0.0
    for e, l_ref in zip(episodes, reference_lengths, strict=True):
        if succeeded(e):
            total += l_ref / max(path_length(e), l_ref)
    return total / len(episodes)


def direction_reversals(e: EpisodeRecord) -> int:
    """Forward/backward switches of the centre's motion (a maneuvering robot's signature)."""
    moving = e.speed[np.abs(e.speed) > REVERSAL_DEADBAND_M_S]
    return int(np.count_nonzero(np.diff(np.sign(moving)) != 0))


def stalled(e: EpisodeRecord, window_steps: int = STALL_WINDOW_STEPS) -> bool:
    """Whether a failed episode ends dithering: its speed action (v) changed sign at each of its
    last ``window_steps`` steps. Successes and episodes shorter than the window never stall."""
    if window_steps < 2:
        raise ValueError(f"the stall window needs at least 2 steps, got {window_steps}")
    if succeeded(e) or e.steps < window_steps:
        return False
    v = e.action[-window_steps:, 0]
    return bool(np.all(v[1:] * v[:-1] < 0))


def stopped_short(
    e: EpisodeRecord, window_steps: int = STALL_WINDOW_STEPS, travel_m: float = STOP_TRAVEL_M
) -> bool:
    """Whether a failed episode ends standing: its centre's path over the last ``window_steps``
    steps is shorter than ``travel_m``: an actor holding v = 0, or dithering with small speed
    actions (most stalls; a stall with large alternating speeds can rock farther). Successes
    and episodes shorter than the window never stop short."""
    if window_steps < 1:
        raise ValueError(f"the stop window needs at least 1 step, got {window_steps}")
    if succeeded(e) or e.steps < window_steps:
        return False
    return path_length(e, last_steps=window_steps) < travel_m


def near_miss(e: EpisodeRecord, within_m: float = NEAR_MISS_M) -> bool:
    """Whether a failed episode, with no collision and never outside P, ends within ``within_m``
    of its goal: the robot arrived close and did not finish (the failures that cost SR most)."""
    if succeeded(e) or e.collision.any() or e.out_of_bounds.any():
        return False
    return bool(e.distance[-1] <= within_m)


def no_progress(e: EpisodeRecord, margin_m: float = NO_PROGRESS_M) -> bool:
    """Whether a failed episode, with no collision and never outside P, never came ``margin_m``
    closer to its goal than its start distance: the robot stayed where it started (typically
    rocking on the spot with a dithering speed action) or drove only away from the goal."""
    if succeeded(e) or e.collision.any() or e.out_of_bounds.any():
        return False
    return bool(e.distance.min() > e.distance[0] - margin_m)


def final_goal_side(e: EpisodeRecord) -> str:
    """Where the goal lies in the robot's frame at the episode's end (one of ``GOAL_SIDES``).

    A goal beside the robot needs a multi-point manoeuvre (a DASMR cannot turn on the spot), one
    behind it a reversing one: this sorts near misses by the manoeuvre they were missing.
    """
    bearing = math.atan2(e.goal[1] - e.y[-1], e.goal[0] - e.x[-1]) - e.yaw[-1]
    off_heading_deg = abs(math.degrees(math.atan2(math.sin(bearing), math.cos(bearing))))
    if off_heading_deg < 45.0:
        return GOAL_SIDES[0]
    return GOAL_SIDES[1] if off_heading_deg <= 135.0 else GOAL_SIDES[2]


def summarize(
    episodes: Sequence[EpisodeRecord], reference_lengths: Sequence[float] | None = None
) -> dict[str, object]:
    """Every metric of a goal set, as written to ``metrics.json``."""
    n = len(episodes)
    if n == 0:
        raise ValueError("no episodes to summarise")
    wins = [succeeded(e) for e in episodes]
    k = sum(wins)
    final = np.array([e.distance[-1] for e in episodes])
    low, high = wilson_interval(k, n)
    misses = [e for e in episodes if near_miss(e)]
    times = [success_step(e) * e.dt_s for e, w in zip(episodes, wins, strict=True) if w]
    out: dict[str, object] = {
        "episodes": n,
        "success_rate": 100.0 * k / n,
        "success_rate_ci95": [100.0 * low, 100.0 * high],
        "ae_mean": float(final.mean()),
        "ae_std": float(final.std()),
        "spl": spl(episodes),
        "collision_rate": 100.0 * float(np.mean([e.collision.any() for e in episodes])),
        "out_of_bounds_rate": 100.0 * float(np.mean([e.out_of_bounds.any() for e in episodes])),
        "min_clearance_m": float(min(e.clearance.min() for e in episodes)),
        "mean_min_clearance_m": float(np.mean([e.clearance.min() for e in episodes])),
        "time_to_goal_s": float(np.mean(times)) if times else math.nan,
        "mean_path_length_m": float(np.mean([path_length(e) for e in episodes])),
        "direction_reversals": float(np.mean([direction_reversals(e) for e in episodes])),
        "stall_rate": 100.0 * float(np.mean([stalled(e) for e in episodes])),
        "stop_rate": 100.0 * float(np.mean([stopped_short(e) for e in episodes])),
        "near_miss_rate": 100.0 * len(misses) / n,
        "no_progress_rate": 100.0 * float(np.mean([no_progress(e) for e in episodes])),
        "near_miss_goal_side": {side: sum(final_goal_side(e) == side for e in misses) for side in GOAL_SIDES},
        "goals": [[float(e.goal[0]), float(e.goal[1])] for e in episodes],
    }
    if reference_lengths is not None:
        out["spl_feasible"] = spl(episodes, reference_lengths)
    return out
