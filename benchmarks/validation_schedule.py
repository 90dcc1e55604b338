"""What a sparser validation schedule would have cost and kept, read off a run validated densely.

    python benchmarks/validation_schedule.py RUN [--schedules 25000:0 50000:0 50000:0.5]
        [--workers 2]

RUN must have been trained with ``--set validation.keep_policies=true``. Each validated actor in
``RUN/validated_policies/`` is rolled out again to the run's validation goals, as the validation
worker did (its success rate is checked against ``validation.csv``), and its env steps and seconds
are printed: the work the worker did beside training for that row. Then, for each schedule
``EVERY:START`` (``validation.every_steps`` and ``validation.start_fraction``), the rows such a run
would have written (the windows beginning at or after START of the run, the first row of each,
and the final one; the average's rows from the run's own ``average_start_fraction``), their worker
steps and seconds against the run's own, and the row it would have kept (the Validator's rule:
the highest success, then fewer collisions, the lower final error, the earlier row). Training is unchanged by
validation, so those rows are exactly the ones the sparser run writes.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.envs.config import EnvConfig
from dasmr.evaluation.evaluate import rollout_goal_set
from dasmr.evaluation.goalsets import unseen_goals
from dasmr.evaluation.metrics import summarize
from dasmr.training.callbacks import kept_policy_path
from dasmr.training.rundir import load_run_config
from dasmr.training.validation_log import (
    VALIDATION_CSV,
    ValidationRow,
    kept_index,
    read_validation_rows,
    validation_due,
)


def replay(path: Path, env: EnvConfig, goals: list[tuple[float, float]]) -> tuple[int, float, float]:
    """Env steps, seconds and success rate [%] of one validation pass (in a worker process)."""
    start = time.perf_counter()
    episodes = rollout_goal_set(NumpyPolicy.load(path), env, goals)
    seconds = time.perf_counter() - start
    return sum(len(e.action) for e in episodes), seconds, float(summarize(episodes)["success_rate"])


def schedule_rows(
    rows: list[ValidationRow], every: int, start_fraction: float, total: int
) -> list[ValidationRow]:
    """The rows a run validating every ``every`` steps from ``start_fraction`` of ``total`` on
    would have written, taken from a denser run's ``rows`` (the last step is always validated)."""
    steps = sorted({r.steps for r in rows})
    kept, last = set(), 0
    for step in steps:
        in_grid = validation_due(step, last, every) and step // every * every >= start_fraction * total
        if in_grid or step == steps[-1]:
            kept.add(step)
            last = step
    return [r for r in rows if r.steps in kept]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--schedules", nargs="+", default=["25000:0", "50000:0", "50000:0.5"])
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    config = load_run_config(args.run)
    rows = read_validation_rows(args.run / VALIDATION_CSV)
    paths = [kept_policy_path(args.run, r.steps, r.actor) for r in rows]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise SystemExit(
            f"{len(missing)} validated actors are missing (first: {missing[0]}): train the run with "
            "--set validation.keep_policies=true"
        )
    goals = unseen_goals(config.env, config.validation.episodes, config.validation.goal_seed)
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(replay, paths, [config.env] * len(paths), [goals] * len(paths)))
    cost: dict[tuple[int, str], tuple[int, float]] = {}
    print("| step | actor | env steps | seconds | SR % (replayed / validation.csv) |")
    print("|---|---|---|---|---|")
    for row, (steps, seconds, sr) in zip(rows, results, strict=True):
        if sr != row.success_rate:
            raise SystemExit(
                f"step {row.steps} {row.actor}: replayed {sr} %, validation.csv {row.success_rate} %"
            )
        cost[(row.steps, row.actor)] = (steps, seconds)
        print(f"| {row.steps} | {row.actor} | {steps} | {seconds:.1f} | {sr:.0f} / {row.success_rate:.0f} |")
    all_steps = sum(s for s, _ in cost.values())
    all_seconds = sum(t for _, t in cost.values())
    total = config.algo.total_timesteps
    print(
        f"\nrun: {len(rows)} rows, {all_steps} worker env steps, {all_seconds:.0f} s "
        f"({args.workers} workers side by side)"
    )
    print("| schedule (every : start) | rows | worker env steps | share | seconds | kept row |")
    print("|---|---|---|---|---|---|")
    for text in args.schedules:
        every, start = text.split(":")
        chosen = schedule_rows(rows, int(every), float(start), total)
        steps = sum(cost[(r.steps, r.actor)][0] for r in chosen)
        seconds = sum(cost[(r.steps, r.actor)][1] for r in chosen)
        best = chosen[kept_index(chosen)]
        print(
            f"| {every} : {start} | {len(chosen)} | {steps} | {steps / all_steps:.2f} | {seconds:.0f} | "
            f"{best.actor} at {best.steps} ({best.success_rate:.0f} %, AE {best.ae_mean:.3f} m) |"
        )


if __name__ == "__main__":
    main()
