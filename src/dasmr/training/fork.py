"""Forking a run: a new run directory that starts as another run stood at one of its checkpoints.

Two forks of one checkpoint, resumed with different :data:`~dasmr.training.rundir.RESUME_SETTINGS`,
share their whole past (buffer, networks, counters) and the random streams of their resume (which
are seeded from the seed and the step), so the settings are the only difference between them: an
ablation of a run's second half at the cost of that half alone. Forks given different
``algo.resume_draw`` instead differ in those streams alone: two draws of one second half.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from dasmr.training.callbacks import kept_policy_path
from dasmr.training.checkpoint import CHECKPOINTS, Checkpoint, list_checkpoints
from dasmr.training.monitor import CSV_FIELDS, CSV_NAME, drop_rows_after
from dasmr.training.rundir import CONFIG, VERSIONS, load_run_config, resume_config
from dasmr.training.validation_log import (
    BEST_META,
    BEST_MODEL,
    VALIDATION_CSV,
    ValidationLog,
    read_validation_rows,
)

FORK_META = "fork.json"
"""What a fork records of its origin: the source run directory and the checkpoint's step."""


@dataclass(frozen=True)
class ForkResult:
    """A fork just made: where it is, the step it continues from, and whether it has a best model."""

    run_dir: Path
    step: int
    has_best_model: bool


def choose_checkpoint(source: Path, step: int | None) -> Checkpoint:
    """The kept checkpoint of ``source`` at exactly ``step`` (the newest when None)."""
    load_run_config(source)  # a clear error when the folder is no run
    kept = list_checkpoints(source)
    if not kept:
        raise FileNotFoundError(f"{source} has no complete checkpoint to fork from")
    if step is None:
        return kept[-1]
    for checkpoint in kept:
        if checkpoint.step == step:
            return checkpoint
    steps = ", ".join(str(c.step) for c in kept)
    raise ValueError(
        f"{source} keeps checkpoints at steps {steps}, not at {step}: pass one of those to --step. "
        "A run keeps its log.keep_checkpoints newest checkpoints (2 by default); start a run with "
        "--set log.keep_checkpoints=N to fork it from earlier points later"
    )


def fork_run(source: Path, dest: Path, step: int | None = None, overrides: Sequence[str] = ()) -> ForkResult:
    """Make ``dest`` a new run directory holding ``source`` as it stood at its checkpoint at
    ``step`` (the newest when None); continue it with ``dasmr train --resume DEST [--set ...]``.
    ``overrides`` (:data:`~dasmr.training.rundir.RESUME_SETTINGS` only) are written into the
    fork's config.json before it is moved into place, so a fork never exists without them.

    The fork gets the source's config and versions, that one checkpoint, the progress and
    validation rows up to its step, the validated actors kept up to it and the best model if it was
    validated by then (a best from later steps is not the fork's past, so the fork then has none
    until its own first validation). TensorBoard logs and final models describe later steps and are
    not copied. ``fork.json`` records the source and the step. ``dest`` must not exist: the fork is
    built in a hidden folder beside it (``.DEST.partial``) and renamed into place, so a failed copy
    leaves no half-made run, and the source is only read.
    """
    checkpoint = choose_checkpoint(source, step)
    if dest.exists():
        raise FileExistsError(f"{dest} already exists: fork into a new directory")
    work = dest.with_name(f".{dest.name}.partial")
    shutil.rmtree(work, ignore_errors=True)  # left by a fork that was killed while copying
    (work / CHECKPOINTS).mkdir(parents=True)
    try:
        has_best = _copy_state(source, work, checkpoint)
        if overrides:
            resume_config(work, load_run_config(work), checkpoint.step, None, list(overrides))
        os.replace(work, dest)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return ForkResult(dest, checkpoint.step, has_best)


def _copy_state(source: Path, work: Path, checkpoint: Checkpoint) -> bool:
    """Copy what ``source`` held at ``checkpoint`` into ``work``; True when that includes a best model."""
    step = checkpoint.step
    for name in (CONFIG, VERSIONS):
        shutil.copy2(source / name, work / name)
    shutil.copytree(checkpoint.path, work / CHECKPOINTS / checkpoint.path.name)
    for name in (CSV_NAME, VALIDATION_CSV):
        if (source / name).is_file():
            shutil.copy2(source / name, work / name)
    drop_rows_after(work / CSV_NAME, CSV_FIELDS, step)
    ValidationLog(work).restore(step)  # as a resume does, with its handling of old CSV layouts
    for row in read_validation_rows(work / VALIDATION_CSV):
        kept = kept_policy_path(source, row.steps, row.actor)
        if kept.is_file():
            target = kept_policy_path(work, row.steps, row.actor)
            target.parent.mkdir(exist_ok=True)
            shutil.copy2(kept, target)
    best_meta = source / BEST_META
    has_best = (
        best_meta.is_file()
        and (source / BEST_MODEL).is_file()
        and json.loads(best_meta.read_text())["steps"] <= step
    )
    if has_best:
        shutil.copy2(best_meta, work / BEST_META)
        shutil.copy2(source / BEST_MODEL, work / BEST_MODEL)
    (work / FORK_META).write_text(json.dumps({"source": str(source.resolve()), "step": step}, indent=2))
    return has_best
