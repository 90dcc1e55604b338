"""The run directory: its files, its protection against overwriting, its provenance records."""

from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
from dataclasses import replace
from importlib import metadata
from pathlib import Path

from dasmr.configio import read_json, to_dict, write_json
from dasmr.training.config import RunConfig, apply_overrides
from dasmr.training.schedule import step_size_at

CONFIG = "config.json"
VERSIONS = "versions.json"
FINAL_MODEL = "model.zip"
TENSORBOARD = "tb"
_PACKAGES = (
    "dasmr",
    "sbx-rl",
    "stable-baselines3",
    "jax",
    "jaxlib",
    "flax",
    "torch",
    "gymnasium",
    "pybullet",
    "numpy",
)


def create_run_dir(run_dir: Path, config: RunConfig, force: bool) -> None:
    """Make a fresh run directory holding the resolved config and the software versions.

    An existing directory is an error unless ``force`` (which deletes it): a run is never
    overwritten by accident. Use ``--resume`` to continue one.
    """
    if run_dir.exists() and any(run_dir.iterdir()):
        if not force:
            raise FileExistsError(
                f"run directory {run_dir} already exists: pass --resume to continue it, "
                "--force to delete it and start over, or choose another --run-dir"
            )
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_json(run_dir / CONFIG, config)
    (run_dir / VERSIONS).write_text(json.dumps(provenance(), indent=2))


def load_run_config(run_dir: Path) -> RunConfig:
    """The resolved config a run was started with (clear errors when the folder is no run)."""
    path = run_dir / CONFIG
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a dasmr run directory: it has no {CONFIG}")
    return read_json(path, RunConfig)


RESUME_SETTINGS = (
    "algo.learning_rate_final",
    "algo.learning_rate_anneal_start_fraction",
    "algo.greedy_episode_share",
    "algo.greedy_episode_start_fraction",
    "algo.exploration_noise_end_fraction",
    "algo.target_entropy_late",
    "algo.target_entropy_late_start_fraction",
    "algo.gamma_late",
    "algo.gamma_late_start_fraction",
    "algo.critic_target_pessimism_late",
    "algo.critic_target_pessimism_late_start_fraction",
    "algo.resume_draw",
    "her.n_sampled_goal_late",
    "her.n_sampled_goal_late_start_fraction",
    "validation.keep_policies",
    "training_goals.near_obstacle_share",
    "training_goals.near_obstacle_radius_m",
    "training_goals.near_obstacle_start_fraction",
)
"""The config fields a resumed run may change (``dasmr train --resume RUN --set ...``): the learning-
rate schedule, the share of greedy episodes and where they begin, where coloured exploration noise
ends, the late entropy target, discount factor, critic-target pessimism and number of relabelled
goals and where they begin, whether validated actors are kept, the share of training goals
beside the obstacle, its radius and where it begins, and the draw of the random streams the resume
continues with, which act on the steps still to come only.
Anything else would make the checkpoint's buffer, networks or counters those of another run."""


def export_metadata(config: RunConfig, run_dir: Path) -> dict[str, object]:
    """What every policy export of a run records about it (``dasmr export`` and the actors that
    ``validation.keep_policies`` keeps): the run, its algorithm and seed, its network sizes and the
    env config it trained on, so an export is evaluated on its own task. The export adds its
    ``steps``."""
    return {
        "source": str(run_dir),
        "algorithm": config.algo.algorithm,
        "seed": config.algo.seed,
        "networks": to_dict(config.networks),
        "env": to_dict(config.env),
    }


def resume_config(
    run_dir: Path, config: RunConfig, step: int, total_timesteps: int | None, overrides: list[str]
) -> RunConfig:
    """``config`` with a new ``algo.total_timesteps`` and learning-rate schedule, written to the
    run's config.json.

    A new total must lie beyond the checkpoint the run resumes from; ``overrides`` may only set
    :data:`RESUME_SETTINGS`, so the run stays one run (one config, one CSV, one buffer). Everything
    is checked before anything is written; a new total that would raise an annealing run's step
    size again needs its anneal start set too. A finished run given a new total keeps its final model
    as ``model_step_<old total>.zip``, so that the run's model is never a stale one."""
    names = {item.partition("=")[0]: item for item in overrides}
    for name, item in names.items():
        if name not in RESUME_SETTINGS:
            raise ValueError(
                f"--set {item!r}: a resumed run can change only {', '.join(RESUME_SETTINGS)}; "
                "start a new run to change anything else"
            )
    new = config
    if total_timesteps is not None:
        if total_timesteps <= step:
            raise ValueError(
                f"{run_dir} resumes from step {step}: a new total must be larger, got {total_timesteps}"
            )
        new = replace(config, algo=replace(config.algo, total_timesteps=total_timesteps))
    new = apply_overrides(new, overrides)  # validated against the new total
    if config.algo.learning_rate_final is not None and new.algo.learning_rate_final is None:
        raise ValueError(
            f"{run_dir} anneals its learning rate: it cannot be switched back to a constant one "
            f"(set algo.learning_rate_final={config.algo.learning_rate} to hold the rate)"
        )
    if "algo.learning_rate_anneal_start_fraction" not in names:  # else the user chose the schedule
        _check_step_size_kept(run_dir, config, new, step)
    if new == config:
        return config
    final = run_dir / FINAL_MODEL
    if new.algo.total_timesteps != config.algo.total_timesteps and final.is_file():
        os.replace(final, run_dir / f"model_step_{config.algo.total_timesteps}.zip")
    write_json(run_dir / CONFIG, new)
    return new


def _check_step_size_kept(run_dir: Path, config: RunConfig, new: RunConfig, step: int) -> None:
    """Refuse a new total that would silently raise an annealing run's step size again.

    The anneal starts at a share of the run, so a longer run moves it later: a run already into
    (or past) its anneal would jump back up. That is allowed only when the start is set explicitly."""
    if config.algo.learning_rate_final is None or new.algo.total_timesteps == config.algo.total_timesteps:
        return
    before, after = step_size_at(config.algo, step), step_size_at(new.algo, step)
    if after > before * (1 + 1e-9):
        here = step / new.algo.total_timesteps
        raise ValueError(
            f"{run_dir} anneals its step size over a share of its run: extending it to "
            f"{new.algo.total_timesteps} steps moves the anneal and would raise the step size at step "
            f"{step} from {before:.3g} to {after:.3g}. To accept a schedule over the new total, pass "
            "--set algo.learning_rate_anneal_start_fraction=F explicitly (the anneal then runs from "
            f"step F x {new.algo.total_timesteps}; F below {here:.4g} starts it before step {step})"
        )


def provenance() -> dict[str, object]:
    """Python and package versions, machine, and the git commit of the working tree."""
    versions = {}
    for name in _PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "packages": versions,
        "git_commit": _git(["rev-parse", "HEAD"]),
        "git_dirty": bool(_git(["status", "--porcelain", "--untracked-files=no"])),
    }


def _git(args: list[str]) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
            cwd=Path(__file__).resolve().parent,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()
