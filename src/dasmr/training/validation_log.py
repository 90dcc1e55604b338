"""The record of validation during training: ``validation.csv``, and which row was best.

:class:`dasmr.training.callbacks.Validator` validates the deterministic actor on held-out goals
and writes its rows here; a row whose success rate beats every earlier one (ties: fewer
collisions, then lower final error) has its model saved as ``best_model.zip`` and itself as
``best.json``. This module is the bookkeeping alone (no SB3, no simulator), so it can be restored
on resume, tested and plotted.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from dasmr.training.monitor import append_row, drop_rows_after

VALIDATION_CSV = "validation.csv"
BEST_MODEL = "best_model.zip"
BEST_META = "best.json"
FIELDS = ("steps", "wall_time_s", "success_rate", "ae_mean", "spl", "collision_rate", "stall_rate", "actor")
CURRENT, AVERAGE = "current", "average"
"""The ``actor`` of a row: the actor training updates, or its moving average
(``validation.average_decay``, :mod:`dasmr.training.averaging`)."""
NUMERIC = FIELDS[1:-1]


@dataclass(frozen=True)
class ValidationRow:
    """One validation: when, and the metrics of its episodes (rates in %, distances in m)."""

    steps: int
    wall_time_s: float
    success_rate: float
    ae_mean: float
    spl: float
    collision_rate: float
    stall_rate: float
    actor: str = CURRENT
    """Which actor was validated: :data:`CURRENT` or :data:`AVERAGE`."""

    @classmethod
    def from_metrics(
        cls, metrics: dict[str, object], step: int, wall_time_s: float, actor: str = CURRENT
    ) -> ValidationRow:
        """The row of one goal set's metrics (``summarize``'s dict), rounded as the CSV keeps it."""
        return cls(
            steps=step,
            wall_time_s=wall_time_s,
            success_rate=float(metrics["success_rate"]),
            ae_mean=round(float(metrics["ae_mean"]), 4),
            spl=round(float(metrics["spl"]), 4),
            collision_rate=float(metrics["collision_rate"]),
            stall_rate=float(metrics["stall_rate"]),
            actor=actor,
        )

    def beats(self, other: ValidationRow | None) -> bool:
        """Higher success rate; at the same rate, fewer collisions, then a smaller mean final
        distance. Collisions come before the final error because the bar is safety first: in
        session 40 (row 129 of docs/training.md) two actors validated at 88 %, the one kept on its
        lower final error colliding in 10 % of its validation episodes and the other in none;
        tested, they scored 90 / 97 % with 5 / 3 % collisions and 90 / 96 % with none."""
        if other is None:
            return True
        return (self.success_rate, -self.collision_rate, -self.ae_mean) > (
            other.success_rate,
            -other.collision_rate,
            -other.ae_mean,
        )


Beats = Callable[[ValidationRow, ValidationRow], bool]
"""Whether a later validation row should replace the best one so far."""


def kept_index(rows: Sequence[ValidationRow], beats: Beats = ValidationRow.beats) -> int:
    """Index of the row a run keeps: the first that no later row beats (by default by the
    Validator's rule, :meth:`ValidationRow.beats`), so a tie keeps the earlier row."""
    if not rows:
        raise ValueError("no validation rows to choose from")
    kept = 0
    for i in range(1, len(rows)):
        if beats(rows[i], rows[kept]):
            kept = i
    return kept


class ValidationLog:
    """``validation.csv`` and the best row so far (``best.json``) of one run directory."""

    def __init__(self, run_dir: Path) -> None:
        self.csv_path = run_dir / VALIDATION_CSV
        self.best_path = run_dir / BEST_META
        self.best: ValidationRow | None = None

    def add(self, row: ValidationRow) -> bool:
        """Append ``row``; True when it is the new best (the caller then saves the model)."""
        append_row(self.csv_path, FIELDS, vars(row))
        return row.beats(self.best)

    def mark_best(self, row: ValidationRow) -> None:
        """Record ``row`` as the best, once its model is safely on disk."""
        self.best = row
        tmp = self.best_path.with_name(self.best_path.name + ".tmp")
        tmp.write_text(json.dumps(vars(row), indent=2))
        os.replace(tmp, self.best_path)

    def restore(self, step: int) -> None:
        """Continue a run resumed from its checkpoint at ``step``.

        Rows validated after the checkpoint are dropped, as the progress CSV's are (a CSV written
        before the ``actor`` column existed gets it, as :data:`CURRENT`). The best model
        is kept even if it came from those dropped steps: it is a real actor of this run, and
        deleting a saved model on resume would lose work. Later rows must beat it to replace it.
        """
        drop_rows_after(self.csv_path, FIELDS, step, restval=CURRENT)
        self.best = read_best_row(self.best_path.parent)

    def rows(self) -> list[ValidationRow]:
        """Every row of ``validation.csv``, oldest first."""
        return read_validation_rows(self.csv_path)


def validation_due(step: int, last_validated_step: int, every_steps: int) -> bool:
    """Whether a run at ``step`` has entered a new ``every_steps`` window since its last
    validation (0 when it has none): validations land once per window, at 25k, 50k, 75k, ...,
    wherever a run was stopped and resumed. ``every_steps`` 0 never validates."""
    return every_steps > 0 and step // every_steps > last_validated_step // every_steps


def first_validation_step(every_steps: int, start_fraction: float, total_steps: int) -> int:
    """The step from which a run of ``total_steps`` validates: the start of the first
    ``every_steps`` window at or after ``start_fraction`` of the run, never step 0 (the first
    window's first validation lands at ``every_steps``). ``every_steps`` must be positive."""
    windows = math.ceil(start_fraction * total_steps / every_steps)
    return max(1, windows) * every_steps


def read_best_row(run_dir: Path) -> ValidationRow | None:
    """A run's best validation row (``best.json``), or None before its first validation."""
    path = Path(run_dir) / BEST_META
    return ValidationRow(**json.loads(path.read_text())) if path.is_file() else None


def read_validation_rows(path: Path) -> list[ValidationRow]:
    """The rows of a ``validation.csv`` (empty when the file does not exist); rows written
    before the ``actor`` column existed are the current actor's."""
    if not Path(path).is_file():
        return []
    with open(path, newline="") as handle:
        return [
            ValidationRow(
                steps=int(r["steps"]),
                **{k: float(r[k]) for k in NUMERIC},
                actor=r.get("actor") or CURRENT,
            )
            for r in csv.DictReader(handle)
        ]
