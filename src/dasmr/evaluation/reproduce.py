"""``dasmr reproduce``: train a preset, evaluate it on seen and unseen goals, write a report.

The report directory holds the run (``run/``), the evaluation of its final model and of its best
validated one (``eval/``, with Table II as ``table.md``), the training curves (``curves.png``) and
a trajectory figure of the best model's first unseen episodes (``trajectories.png``). An
interrupted reproduction continues with the same command: the run resumes from its newest
checkpoint.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from dasmr.evaluation.campaign import candidate_from_run, evaluate_candidates
from dasmr.evaluation.evaluate import load_goal_set
from dasmr.plotting.curves import plot_curves
from dasmr.plotting.trajectories import plot_episodes
from dasmr.training.config import RunConfig
from dasmr.training.rundir import CONFIG, load_run_config
from dasmr.training.train import train
from dasmr.training.validation_log import BEST_MODEL


@dataclass(frozen=True)
class Report:
    """Where a reproduction wrote its results, and Table II as text."""

    folder: Path
    table: str
    finished: bool


def reproduce(config: RunConfig, folder: Path, episodes: int = 100, progress: bool = True) -> Report:
    """Train (or resume) into ``folder/run``, then evaluate and draw into ``folder``."""
    folder = Path(folder)
    run_dir = folder / "run"
    resume = (run_dir / CONFIG).is_file()
    if resume and load_run_config(run_dir) != config:
        raise ValueError(
            f"{run_dir} holds a run with another config than the one asked for: "
            "give another --out, or the same preset and --set options as before to resume it"
        )
    result = train(None if resume else config, run_dir, resume=resume, progress=progress)
    if not result.finished:
        return Report(folder, "", finished=False)
    candidates = [candidate_from_run(run_dir)]
    if (run_dir / BEST_MODEL).is_file():
        candidates.append(candidate_from_run(run_dir, best=True))
    _, table = evaluate_candidates(candidates, folder / "eval", "both", episodes)
    plot_curves([run_dir], folder / "curves.png")
    unseen, env_config = load_goal_set(folder / "eval" / candidates[-1].label / "unseen")
    plot_episodes(unseen[:3], env_config, folder / "trajectories.png")
    (folder / "table.md").write_text(table)
    return Report(folder, table, finished=True)
