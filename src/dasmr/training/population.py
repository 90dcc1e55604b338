"""Several seeds of one config trained side by side, one group of cores each, and the best kept.

Why: on a 2-core CPU one run gains little from its second core (docs/training.md, session 49:
``fast`` trained 192 steps/s over its first half on one core, 224 on two), while the spread
between seeds is the largest term in a run's result (σ 9.0 / 7.7 points over eleven runs of
``fast``, rows 167-184). Two seeds, one per core, took 1.2 times one run's wall-clock there (53:52 against
43:57 for the whole ``reproduce``, rows 183-184 and 173), and the run whose best actor did best
on the held-out validation goals is kept: the validation goals choose (the rule of
:meth:`~dasmr.training.validation_log.ValidationRow.beats`), never the test goals.

Each member trains in its own process (``spawn``: a fresh interpreter, so JAX starts with that
member's thread settings), pinned to its cores, in its own run directory; an interrupted
population continues member by member from their checkpoints. With more seeds than cores the
members share all the cores, each single-threaded, and the scheduler balances them: three seeds on
two cores trained at 148-165 steps/s each, about 0.55 of the 286-288 of a core each on a machine of
about the same speed (docs/training.md, rows 207 and 213-221). A single-threaded member computes the
same run whether it has a core to itself or shares one (docs/training.md, session 53: one core each
and single-threaded XLA replayed a run step for step), so adding a seed changes no other member's
run, only the wall-clock.

With a selection step (``select_at_step``, ``dasmr reproduce --select-at``) the members train
side by side only to that step, where each validates; the one that validated best is recorded
and trains on alone to the end, on all the cores, while the others stay stopped there
(resumable with ``dasmr train --resume``). Why: a run of ``fast`` is lost or won in its first
half (docs/training.md, session 52: seed 15 validated 8 / 34 % at 250k and kept 62 / 59 %), the
250k validation ranked session 52-53's five runs as the test goals did, and the loser's second
half is a quarter of the population's CPU time. On two cores the wall-clock gain is small (the
pick's second half 15.7 min alone against 16.5 beside the other member, row 205); with more
cores the pick gets them all.

With draws (``draws``, ``dasmr reproduce --draws``) the pick's second half is trained in that
many draws side by side instead, one group of cores each: the pick itself (draw 0) and forks of
its checkpoint at the selection, ``run-s<seed>-d<i>``, that differ in the random streams of
their resume alone (``algo.resume_draw``); the draw that validated best is reported. Why: two
draws of one second half lay up to 11 / 7 points apart on one seed (docs/training.md, session
44), and on two cores a second draw costs what the loser's second half did.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import FrameType
from typing import Any

from tqdm import tqdm

from dasmr.training.checkpoint import atomic_write_text, latest_checkpoint, list_checkpoints
from dasmr.training.config import RunConfig
from dasmr.training.monitor import CSV_NAME, last_row
from dasmr.training.rundir import CONFIG, load_run_config
from dasmr.training.validation_log import (
    BEST_META,
    ValidationRow,
    first_validation_step,
    kept_index,
    read_best_row,
)

POPULATION_JSON = "population.json"
"""The selection's record in the population's folder: every member's best validation and which
member was kept."""
SINGLE_THREAD_XLA = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
"""XLA flags of a member that has one core: its updates then run on that core alone, as the
side-by-side runs of docs/training.md did, instead of spawning threads that compete with the
other member's."""
POLL_S = 5.0
"""How often the parent reads the members' progress [s]."""
STOPPED = 130
"""Exit code of a member stopped by a signal after saving its checkpoint."""


class MemberFailedError(RuntimeError):
    """A member's training process ended with an error (not a finish, not a stop by a signal)."""


@dataclass(frozen=True)
class Member:
    """One seed of a population: its config, run directory and the CPU cores it may use."""

    config: RunConfig
    run_dir: Path
    cores: tuple[int, ...]
    shared: bool = False
    """True when the member shares ``cores`` with the other members (more seeds than cores): it
    then trains single-threaded, as a member with one core does."""

    @property
    def single_threaded(self) -> bool:
        """Whether the member's XLA runs on one thread: one core of its own, or shared cores."""
        return self.shared or len(self.cores) == 1

    @property
    def seed(self) -> int:
        """The member's algorithm seed."""
        return self.config.algo.seed

    @property
    def label(self) -> str:
        """The member's name in messages: seed S, with draw D for a draw of a second half
        other than the run's own."""
        draw = self.config.algo.resume_draw
        return f"seed {self.seed}" + (f" draw {draw}" if draw else "")


@dataclass(frozen=True)
class PopulationResult:
    """How :func:`train_population` ended."""

    members: tuple[Member, ...]
    finished: bool
    """True when every member reached its total_timesteps (with a selection step: the kept one);
    False when stopped by a signal."""
    kept: Path | None = None
    """With a selection step: the run directory of the member chosen there, or with draws of the
    draw of its second half that validated best."""
    draws: tuple[Member, ...] = ()
    """With draws: the draws of the chosen member's second half, its own run first."""


def member_dir(folder: Path, seed: int) -> Path:
    """The run directory of the member with ``seed``."""
    return Path(folder) / f"run-s{seed}"


def assign_cores(count: int, cores: Sequence[int], what: str = "seeds") -> list[tuple[int, ...]]:
    """``cores`` split into ``count`` groups of consecutive cores, as even as can be; ``what``
    the groups are for names them in the error when there are too few cores."""
    if count < 1:
        raise ValueError(f"a population needs at least one member, got {count}")
    if len(cores) < count:
        raise ValueError(
            f"{count} {what} need at least {count} CPU cores, and this process may use "
            f"{len(cores)}: give at most {len(cores)} {what}"
        )
    base, extra = divmod(len(cores), count)
    groups, start = [], 0
    for i in range(count):
        size = base + (1 if i < extra else 0)
        groups.append(tuple(cores[start : start + size]))
        start += size
    return groups


def plan_members(
    config: RunConfig,
    folder: Path,
    seeds: Sequence[int],
    cores: Sequence[int],
    select_at_step: int | None = None,
    draws: int = 1,
) -> list[Member]:
    """The members of a population of ``config`` over ``seeds``, checked against what ``folder``
    already holds (a member's existing run must have that member's config: it is resumed),
    ``select_at_step`` against the config's validations and ``draws`` against it and ``cores``."""
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
        raise ValueError(f"draws must be a positive integer (1: the chosen run's own), got {draws!r}")
    if draws > 1:
        if select_at_step is None:
            raise ValueError(
                "draws retrain the second half of the member chosen at a selection step: "
                "give the selection step too (--select-at)"
            )
        assign_cores(draws, cores, "draws")  # refused here, before the members' first halves
    if len(seeds) < 2:
        raise ValueError(f"a population needs two or more seeds, got {list(seeds)}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"the seeds of a population must differ, got {list(seeds)}")
    v, total = config.validation, config.algo.total_timesteps
    if v.every_steps <= 0:
        raise ValueError(
            "a population keeps the member that validated best: leave validation on "
            "(validation.every_steps > 0)"
        )
    if select_at_step is not None:
        first = first_validation_step(v.every_steps, v.start_fraction, total)
        if not first <= select_at_step < total:
            hint = f"e.g. --select-at {first}" if first < total else "validate earlier in the run"
            raise ValueError(
                f"the selection step {select_at_step} must lie from the run's first validation "
                f"(step {first}) to before its end (step {total}): the members are compared by "
                f"their validations up to it; {hint}"
            )
    shared = len(seeds) > len(cores)  # then every member gets all the cores, to share
    groups = [tuple(cores)] * len(seeds) if shared else assign_cores(len(seeds), cores)
    members = [
        Member(replace(config, algo=replace(config.algo, seed=seed)), member_dir(folder, seed), group, shared)
        for seed, group in zip(seeds, groups, strict=True)
    ]
    for m in members:
        if (m.run_dir / CONFIG).is_file() and load_run_config(m.run_dir) != m.config:
            raise ValueError(
                f"{m.run_dir} holds a run with another config than seed {m.seed}'s of the one "
                "asked for: give another --out, or the same preset, --set options and seeds as "
                "before to resume it"
            )
    return members


def train_population(
    config: RunConfig,
    folder: Path,
    seeds: Sequence[int],
    *,
    progress: bool = True,
    cores: Sequence[int] | None = None,
    select_at_step: int | None = None,
    draws: int = 1,
) -> PopulationResult:
    """Train ``config`` once per seed, side by side, into ``folder/run-s<seed>`` (each resumed
    from its newest checkpoint when it exists). ``cores``: the CPU cores to share out (default:
    those this process may use). Ctrl-C (or SIGTERM) is passed on to every member, which saves
    a checkpoint and stops; a second one aborts them.

    ``select_at_step``: the members train side by side to that step only; the one that validated
    best by then is recorded in ``population.json`` and trains on to the end in this process
    (with its cores and threads, not one member's), the others stay stopped there. A population
    resumed after its selection goes on with the recorded member.

    ``draws`` (with ``select_at_step``, two or more): the chosen member's second half trains in
    that many draws side by side (:func:`draw_members`), and the one that validated best is
    recorded in ``population.json`` and kept."""
    folder = Path(folder)
    available = sorted(os.sched_getaffinity(0)) if cores is None else list(cores)
    members = plan_members(config, folder, seeds, available, select_at_step, draws)
    if select_at_step is None:
        return PopulationResult(tuple(members), finished=_train_side_by_side(members, progress, None))
    kept = recorded_selection(folder, members, select_at_step)
    if kept is None:
        behind = [m for m in members if _checkpoint_step(m.run_dir) < select_at_step]
        if behind:
            _train_side_by_side(behind, progress, select_at_step)
        if any(_checkpoint_step(m.run_dir) < select_at_step for m in members):
            return PopulationResult(tuple(members), finished=False)  # stopped by a signal
        kept = select_member([m.run_dir for m in members])
        write_selection(folder, members, kept, select_at_step)
    if draws > 1:
        runs = draw_members(kept, draws, select_at_step, available)
        if not _train_side_by_side(runs, progress, None):
            return PopulationResult(tuple(members), finished=False, kept=kept, draws=tuple(runs))
        best = select_member([r.run_dir for r in runs])
        write_draws(folder, runs, best)
        return PopulationResult(tuple(members), finished=True, kept=best, draws=tuple(runs))
    from dasmr.training.train import train  # here: a member's process must set XLA flags first

    result = train(None, kept, resume=True, progress=progress)
    return PopulationResult(tuple(members), finished=result.finished, kept=kept)


def draw_members(kept: Path, draws: int, select_at_step: int, cores: Sequence[int]) -> list[Member]:
    """The ``draws`` draws of the second half of ``kept``, the run chosen at ``select_at_step``,
    one group of ``cores`` each: ``kept`` itself (draw 0) and forks of its checkpoint there,
    ``<kept>-d<i>`` with ``algo.resume_draw`` i, made here where missing (a fork already made is
    resumed). A fork needs the pick still standing at its selection checkpoint (as it does until
    its draws train): one that has trained on past it is refused."""
    from dasmr.training.fork import fork_run  # here: it imports JAX, which a member's process must not yet

    config = load_run_config(kept)
    groups = assign_cores(draws, cores, "draws")
    runs = [Member(config, kept, groups[0])]
    for i in range(1, draws):
        dest = kept.with_name(f"{kept.name}-d{i}")
        if not (dest / CONFIG).is_file():
            fork_run(kept, dest, _selection_checkpoint(kept, select_at_step), [f"algo.resume_draw={i}"])
        runs.append(Member(load_run_config(dest), dest, groups[i]))
    return runs


def _selection_checkpoint(kept: Path, select_at_step: int) -> int:
    """The step of the checkpoint where ``kept`` stopped for the selection: its only one at or
    after ``select_at_step``."""
    after = [c.step for c in list_checkpoints(kept) if c.step >= select_at_step]
    if len(after) != 1:
        raise ValueError(
            f"draws fork {kept} where it stopped for the selection at step {select_at_step}, but it "
            f"holds checkpoints at steps {after or 'none'} from there on: it has trained on past its "
            "selection (or never reached it). Run without --draws to report it, or give another --out"
        )
    return after[0]


def _train_side_by_side(members: Sequence[Member], progress: bool, stop_at_step: int | None) -> bool:
    """Train ``members`` in one process each, to ``stop_at_step`` or their end; whether all
    finished (:func:`check_exit_codes`)."""
    context = multiprocessing.get_context("spawn")
    processes = [
        context.Process(
            target=_train_member,
            args=(m.config, m.run_dir, m.cores, m.single_threaded, stop_at_step),
            name=m.label,
        )
        for m in members
    ]
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def forward(signum: int, frame: FrameType | None) -> None:
        for p in processes:
            if p.is_alive() and p.pid is not None:
                os.kill(p.pid, signum)

    bars = [_bar(m, i, progress) for i, m in enumerate(members)]
    try:
        for sig in previous:
            signal.signal(sig, forward)
        for p in processes:
            p.start()
        while any(p.is_alive() for p in processes):
            for m, bar in zip(members, bars, strict=True):
                _show(bar, m)
            time.sleep(POLL_S)
        for m, bar in zip(members, bars, strict=True):
            _show(bar, m)
    finally:
        for p in processes:
            p.join()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for bar in bars:
            bar.close()
    return check_exit_codes(members, [p.exitcode for p in processes])


def _checkpoint_step(run_dir: Path) -> int:
    """The step of a run's newest checkpoint; -1 before its first (or before the run exists)."""
    checkpoint = latest_checkpoint(run_dir)  # None for a run directory not yet made, too
    return checkpoint.step if checkpoint is not None else -1


def recorded_selection(folder: Path, members: Sequence[Member], select_at_step: int) -> Path | None:
    """The member a selection at ``select_at_step`` already chose, as ``population.json`` records
    it; None when it records no such selection among these members."""
    path = Path(folder) / POPULATION_JSON
    if not path.is_file():
        return None
    record = json.loads(path.read_text())
    names = {m.run_dir.name: m.run_dir for m in members}
    if record.get("select_at_step") != select_at_step or record.get("kept") not in names:
        return None
    return names[record["kept"]]


def check_exit_codes(members: Sequence[Member], exit_codes: Sequence[int | None]) -> bool:
    """Whether every member finished (exit code 0). A member stopped by a signal after its
    checkpoint (:data:`STOPPED`) is unfinished, not failed; any other exit code raises
    :class:`MemberFailedError` naming the first such member."""
    for member, code in zip(members, exit_codes, strict=True):
        if code not in (0, STOPPED):
            raise MemberFailedError(
                f"{member.label}'s training failed (exit code {code}; its output is above); "
                f"{member.run_dir} is kept: run the same command again to resume it"
            )
    return all(code == 0 for code in exit_codes)


def _train_member(
    config: RunConfig, run_dir: Path, cores: tuple[int, ...], single_thread: bool, stop_at_step: int | None
) -> None:
    """A member's process: pin it, set its XLA threads, then train (or resume) its run, to
    ``stop_at_step`` or its end."""
    os.setpgrp()  # Ctrl-C reaches the parent alone, which passes it on once to each member.
    os.sched_setaffinity(0, cores)
    if single_thread:
        os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {SINGLE_THREAD_XLA}".strip()
    from dasmr.training.train import train  # after the flags: importing it starts JAX

    resume = (run_dir / CONFIG).is_file()
    config_or_none = None if resume else config
    result = train(config_or_none, run_dir, resume=resume, progress=False, stop_at_step=stop_at_step)
    sys.exit(0 if result.finished else STOPPED)


def _bar(member: Member, position: int, progress: bool) -> tqdm:
    return tqdm(
        total=member.config.algo.total_timesteps,
        desc=f"{member.label} (cores {','.join(map(str, member.cores))})",
        unit="step",
        position=position,
        dynamic_ncols=True,
        disable=not progress,
        file=sys.stderr,
        smoothing=0.05,
    )


def _show(bar: tqdm, member: Member) -> None:
    """Move a member's bar to its newest logged step, with its training and best validation SR."""
    row = last_row(member.run_dir / CSV_NAME)
    if row is None:
        return
    bar.update(max(0, int(row["steps"]) - bar.n))
    postfix = {"SR": f"{100 * float(row['success_rate']):.0f}%"}
    best = read_best_row(member.run_dir)
    if best is not None:
        postfix["best_val_SR"] = f"{best.success_rate:.0f}%@{best.steps}"
    bar.set_postfix(postfix)


def select_member(run_dirs: Sequence[Path]) -> Path:
    """The run whose best validated actor beats the others' (higher success rate, then fewer
    collisions, then lower final error; the first given wins a full tie)."""
    if not run_dirs:
        raise ValueError("no runs to choose from")
    rows = []
    for run_dir in run_dirs:
        row = read_best_row(run_dir)
        if row is None:
            raise ValueError(f"{run_dir} has no {BEST_META}: it has not validated, so it cannot be compared")
        rows.append(row)
    return Path(run_dirs[kept_index(rows)])


def write_selection(
    folder: Path, members: Sequence[Member], kept: Path, select_at_step: int | None = None
) -> dict[str, Any]:
    """Record every member's best validation and the kept member in ``folder/population.json``
    (with ``select_at_step``: the step where the members were compared, before the kept one
    trained on)."""
    record: dict[str, Any] = {
        "kept": Path(kept).name,
        "rule": "best validation success rate, then fewest collisions, then lowest final error",
        "select_at_step": select_at_step,
        "members": [
            {
                "seed": m.seed,
                "run_dir": m.run_dir.name,
                "cores": list(m.cores),
                "shared_cores": m.shared,
                "best_validation": _as_dict(read_best_row(m.run_dir)),
            }
            for m in members
        ],
    }
    atomic_write_text(Path(folder) / POPULATION_JSON, json.dumps(record, indent=2))
    return record


def write_draws(folder: Path, runs: Sequence[Member], kept: Path) -> dict[str, Any]:
    """Add the draws of the chosen member's second half, each one's best validation and the draw
    kept, to ``folder/population.json`` (under ``draws``; the selection's record stays)."""
    path = Path(folder) / POPULATION_JSON
    record = json.loads(path.read_text())
    record["draws"] = {
        "kept": Path(kept).name,
        "runs": [
            {
                "resume_draw": r.config.algo.resume_draw,
                "run_dir": r.run_dir.name,
                "cores": list(r.cores),
                "best_validation": _as_dict(read_best_row(r.run_dir)),
            }
            for r in runs
        ],
    }
    atomic_write_text(path, json.dumps(record, indent=2))
    return record


def _as_dict(row: ValidationRow | None) -> dict[str, Any] | None:
    return vars(row) if row is not None else None
