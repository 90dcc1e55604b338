"""Atomic checkpoints of a run: model, replay buffer and the logger's state, found again on resume.

A checkpoint is a folder ``checkpoints/step_<N>/`` holding ``model.zip``, ``replay_buffer.pkl``
and ``meta.json`` (and any extra state a run keeps beside its model, such as the actor's moving
average). Every file is written under a temporary name and renamed into place, and
``meta.json`` is written last: a folder without it (a run killed mid-save) is not a checkpoint.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

CHECKPOINTS = "checkpoints"
META = "meta.json"
MODEL = "model.zip"
BUFFER = "replay_buffer.pkl"


@dataclass(frozen=True)
class Checkpoint:
    """A complete checkpoint on disk."""

    path: Path
    step: int
    meta: dict[str, Any]

    @property
    def model_path(self) -> Path:
        return self.path / MODEL

    @property
    def buffer_path(self) -> Path:
        return self.path / BUFFER


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a synced temporary file beside it, so a reader (or a
    crash) sees the old file or the new one, never half of one."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    with open(tmp, "rb") as handle:
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def save_checkpoint(
    run_dir: Path,
    model: OffPolicyAlgorithm,
    meta: dict[str, Any],
    keep: int,
    extras: Mapping[str, bytes] | None = None,
) -> Checkpoint:
    """Write a checkpoint of ``model`` at its current step, then prune older ones.

    ``extras`` maps file names to contents written into the checkpoint folder too (before
    ``meta.json``, so a complete checkpoint has them)."""
    step = int(model.num_timesteps)
    folder = run_dir / CHECKPOINTS / f"step_{step:09d}"
    folder.mkdir(parents=True, exist_ok=True)
    tmp_model = folder / "model.tmp.zip"  # SB3 appends .zip to names without it
    model.save(tmp_model)
    os.replace(tmp_model, folder / MODEL)
    tmp_buffer = folder / "replay_buffer.tmp.pkl"
    model.save_replay_buffer(tmp_buffer)
    os.replace(tmp_buffer, folder / BUFFER)
    for name, data in (extras or {}).items():
        tmp_extra = folder / f"{name}.tmp"
        tmp_extra.write_bytes(data)
        os.replace(tmp_extra, folder / name)
    full_meta = {**meta, "step": step}
    atomic_write_text(folder / META, json.dumps(full_meta, indent=2))
    for old in list_checkpoints(run_dir)[:-keep]:
        shutil.rmtree(old.path, ignore_errors=True)
    return Checkpoint(folder, step, full_meta)


def list_checkpoints(run_dir: Path) -> list[Checkpoint]:
    """Complete checkpoints of a run, oldest first (incomplete folders are skipped)."""
    root = run_dir / CHECKPOINTS
    if not root.is_dir():
        return []
    found = []
    for folder in sorted(root.glob("step_*")):
        meta_path = folder / META
        if not (meta_path.is_file() and (folder / MODEL).is_file() and (folder / BUFFER).is_file()):
            continue
        try:
            meta = json.loads(meta_path.read_text())
        except json.JSONDecodeError:
            continue
        found.append(Checkpoint(folder, int(meta["step"]), meta))
    return sorted(found, key=lambda c: c.step)


def latest_checkpoint(run_dir: Path) -> Checkpoint | None:
    """The newest complete checkpoint, or None."""
    found = list_checkpoints(run_dir)
    return found[-1] if found else None
