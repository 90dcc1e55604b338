"""What the paper monitored: every 10 episodes, mean reward and success rate over 100 episodes.

:class:`EpisodeLog` is pure bookkeeping (no SB3), so it can be checkpointed, restored and tested.
"""

from __future__ import annotations

import csv
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

CSV_NAME = "progress.csv"
CSV_FIELDS = (
    "steps",
    "episodes",
    "wall_time_s",
    "mean_reward",
    "success_rate",
    "collision_rate",
    "out_of_bounds_rate",
    "mean_length",
)


@dataclass(frozen=True)
class Episode:
    """Summary of one finished training episode."""

    reward: float
    length: int
    success: bool
    collided: bool
    left_workspace: bool


class EpisodeLog:
    """Sliding window of recent episodes and the CSV rows written from it."""

    def __init__(self, csv_path: Path, window: int, every: int) -> None:
        self.csv_path = csv_path
        self.every = every
        self.window: deque[Episode] = deque(maxlen=window)
        self.episodes = 0
        self.wall_time_offset_s = 0.0

    def add(self, episode: Episode, steps: int, wall_time_s: float) -> dict[str, float] | None:
        """Record an episode; every ``every`` episodes, append a CSV row and return it."""
        self.window.append(episode)
        self.episodes += 1
        if self.episodes % self.every:
            return None
        row = {
            "steps": steps,
            "episodes": self.episodes,
            "wall_time_s": round(self.wall_time_offset_s + wall_time_s, 3),
            **self.stats(),
        }
        append_row(self.csv_path, CSV_FIELDS, row)
        return row

    def stats(self) -> dict[str, float]:
        """Means over the window (NaN-free: zeros before the first episode)."""
        n = max(len(self.window), 1)
        return {
            "mean_reward": sum(e.reward for e in self.window) / n,
            "success_rate": sum(e.success for e in self.window) / n,
            "collision_rate": sum(e.collided for e in self.window) / n,
            "out_of_bounds_rate": sum(e.left_workspace for e in self.window) / n,
            "mean_length": sum(e.length for e in self.window) / n,
        }

    def state(self, wall_time_s: float) -> dict[str, Any]:
        """What a checkpoint must hold to continue the log seamlessly."""
        return {
            "episodes": self.episodes,
            "wall_time_s": self.wall_time_offset_s + wall_time_s,
            "window": [vars(e) for e in self.window],
        }

    def restore(self, state: dict[str, Any], step: int) -> None:
        """Continue from a checkpoint taken at ``step``: drop the CSV rows logged after it."""
        self.episodes = int(state["episodes"])
        self.wall_time_offset_s = float(state["wall_time_s"])
        self.window.clear()
        self.window.extend(Episode(**e) for e in state["window"])
        drop_rows_after(self.csv_path, CSV_FIELDS, step)


def append_row(path: Path, fields: tuple[str, ...], row: dict[str, Any]) -> None:
    """Append one row to a run's CSV log, writing the header first if the file is new."""
    new_file = not path.exists()
    with open(path, "a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        if new_file:
            writer.writeheader()
        writer.writerow(row)


def last_row(path: Path) -> dict[str, str] | None:
    """The newest complete row of a run's CSV log, keyed by its header; ``None`` while the file is
    missing, holds no row yet, or ends in a row another process is still writing (too few fields)."""
    if not path.is_file():
        return None
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    if len(rows) < 2 or len(rows[-1]) != len(rows[0]):
        return None
    return dict(zip(rows[0], rows[-1], strict=True))


def drop_rows_after(path: Path, fields: tuple[str, ...], step: int, restval: str = "") -> None:
    """Keep only the rows of a run's CSV log with ``steps <= step`` (a resume from that step).

    The file is rewritten with ``fields`` as its header; a column the old file lacks is filled
    with ``restval``."""
    if not path.exists():
        return
    with open(path, newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if int(r["steps"]) <= step]
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, restval=restval)
        writer.writeheader()
        writer.writerows(rows)
