"""``dasmr reproduce``: train a preset, evaluate it on seen and unseen goals, write a report.

The report directory holds the run (``run/``), the evaluation of its final model and of its best
validated one (``eval/``, with Table II as ``table.md``), the training curves (``curves.png``) and
a trajectory figure of the best model's first unseen episodes (``trajectories.png``). An
interrupted reproduction continues with the same command: the run resumes from its newest
checkpoint. With several seeds (``--seeds``) one run per seed trains side by side and the
report is the one that validated best (with ``--select-at``: validated best at that step, the
only one trained on from there; with ``--draws`` too: the draw of its second half that validated
best).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from dasmr.evaluation.campaign import candidate_from_run, evaluate_candidates
from dasmr.evaluation.evaluate import load_goal_set
from dasmr.plotting.curves import plot_curves
from dasmr.plotting.trajectories import plot_episodes
from dasmr.training.config import RunConfig
from dasmr.training.population import select_member, train_population, write_selection
from dasmr.training.rundir import CONFIG, load_run_config
from dasmr.training.train import train
from dasmr.training.validation_log import BEST_MODEL


@dataclass(frozen=True)
class Report:
    """Where a reproduction wrote its results, and Table II as text."""

    folder: Path
    table: str
    finished: bool
    kept_run: Path | None = None
    """The run reported (with ``seeds``: the member that validated best)."""


def reproduce(
    config: RunConfig,
    folder: Path,
    episodes: int = 100,
    progress: bool = True,
    seeds: Sequence[int] = (),
    select_at_step: int | None = None,
    draws: int = 1,
) -> Report:
    """Train (or resume) into ``folder/run``, then evaluate and draw into ``folder``.

    ``seeds`` (two or more): train one run per seed side by side instead, one group of CPU cores
    each (shared, single-threaded, with more seeds than cores), into ``folder/run-s<seed>``
    (:mod:`dasmr.training.population`), and report the run whose best actor validated best;
    ``population.json`` records every member's validation.
    ``select_at_step`` (with ``seeds``): compare the members there, and train only the one that
    validated best on to the end (:func:`~dasmr.training.population.train_population`).
    ``draws`` (with ``select_at_step``): train that one's second half in that many draws side
    by side and report the draw that validated best.
    """
    folder = Path(folder)
    if select_at_step is not None and not seeds:
        raise ValueError("a selection step chooses among seeds: give two or more seeds with it")
    if draws != 1 and select_at_step is None:
        raise ValueError("draws retrain the second half of the seed chosen at a selection step: give both")
    if seeds:
        population = train_population(
            config, folder, seeds, progress=progress, select_at_step=select_at_step, draws=draws
        )
        if not population.finished:
            return Report(folder, "", finished=False)
        run_dirs = [m.run_dir for m in population.members]
        run_dirs += [d.run_dir for d in population.draws if d.run_dir not in run_dirs]
        if population.kept is not None:
            run_dir = population.kept  # chosen at the selection step (or among its draws), and recorded
        else:
            run_dir = select_member(run_dirs)
            write_selection(folder, population.members, run_dir)
    else:
        run_dir = folder / "run"
        run_dirs = [run_dir]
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
    # A population's members are drawn apart: a band over them would end where the stopped ones did.
    labels = [f"{d.name} (kept)" if d == run_dir else d.name for d in run_dirs] if seeds else None
    plot_curves(run_dirs, folder / "curves.png", labels, group_seeds=not seeds)
    unseen, env_config = load_goal_set(folder / "eval" / candidates[-1].label / "unseen")
    plot_episodes(unseen[:3], env_config, folder / "trajectories.png")
    (folder / "table.md").write_text(table)
    return Report(folder, table, finished=True, kept_run=run_dir)
