"""Goal sets of an evaluation: seen, unseen, from a file, or a grid."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from dasmr.envs.config import EnvConfig
from dasmr.envs.goals import goal_problem, goal_sequence

UNSEEN_SEED = 2024
"""Default seed of the unseen goal set (any seed other than the training seed will do)."""

Goals = list[tuple[float, float]]


def seen_goals(config: EnvConfig, training_seed: int, count: int) -> Goals:
    """The first ``count`` goals of the training run's goal sequence: the ones training began with."""
    return goal_sequence(config, training_seed, count)


def unseen_goals(config: EnvConfig, count: int, seed: int = UNSEEN_SEED) -> Goals:
    """``count`` goals drawn like the training goals, from another seed."""
    return goal_sequence(config, seed, count)


def grid_goals(
    config: EnvConfig, spacing_m: float, margin_m: float = 0.5
) -> tuple[Goals, np.ndarray, np.ndarray]:
    """Goals on a grid over the goal region plus ``margin_m`` around it (unusable ones left out).

    Returns the goals and the grid's x and y coordinates (for maps).
    """
    if spacing_m <= 0:
        raise ValueError(f"grid spacing must be positive, got {spacing_m}")
    half = config.scene.half_size_m - 1e-6
    x0, x1 = config.goal_x_range_m
    y0, y1 = config.goal_y_range_m
    xs = _axis(max(x0 - margin_m, -half), min(x1 + margin_m, half), spacing_m)
    ys = _axis(max(y0 - margin_m, -half), min(y1 + margin_m, half), spacing_m)
    goals = [(float(x), float(y)) for y in ys for x in xs if goal_problem(config, (x, y)) is None]
    return goals, xs, ys


def _axis(low: float, high: float, spacing_m: float) -> np.ndarray:
    """Evenly spaced points from low to high, both ends included, about ``spacing_m`` apart."""
    return np.linspace(low, high, max(2, round((high - low) / spacing_m) + 1))


def load_goal_file(path: Path, config: EnvConfig) -> Goals:
    """Goals from a CSV (columns x, y; a header is optional) or JSON ([[x, y], ...]) file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"goal file {path} does not exist")
    text = path.read_text().strip()
    if not text:
        raise ValueError(f"goal file {path} is empty: give one 'x, y' pair per line")
    rows: list[list[str]] | list
    if path.suffix == ".json":
        try:
            rows = json.loads(text)
        except json.JSONDecodeError as err:
            raise ValueError(f"goal file {path} is not valid JSON: {err}") from err
    else:
        rows = [r for r in csv.reader(text.splitlines()) if r and not r[0].strip().startswith("#")]
        if rows and not _is_number(rows[0][0]):
            rows = rows[1:]  # header
    goals = []
    for i, row in enumerate(rows, start=1):
        try:
            if len(row) != 2:
                raise ValueError
            goal = (float(row[0]), float(row[1]))
        except (TypeError, ValueError):
            raise ValueError(f"goal file {path}, entry {i}: expected two numbers x, y, got {row!r}") from None
        problem = goal_problem(config, goal)
        if problem is not None:
            raise ValueError(f"goal file {path}, entry {i}: {problem}")
        goals.append(goal)
    if not goals:
        raise ValueError(f"goal file {path} holds no goals")
    return goals


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
