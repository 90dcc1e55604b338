"""What keeping the best of k seeds by validation would have given, from runs already trained.

    python benchmarks/population_selection.py RUN_DIR=EVAL_DIR [RUN_DIR=EVAL_DIR ...] [--k 1 2 3]
        [--cull-step N]

Each RUN_DIR is a finished run with validation (``validation.csv``, ``best.json``); EVAL_DIR the
``dasmr evaluate`` folder of its kept actor (``.../eval/run-best``, holding ``seen/`` and
``unseen/``). For every subset of k runs, the run a population of them would keep is the one
``dasmr reproduce --seeds`` keeps (:func:`dasmr.training.population.select_member`: its best
validation row beats the others'); the subset scores that run's test SR. Prints, per k, the mean
seen / unseen SR over all subsets, the share of subsets at 95 % or more on both sets, the worst
subset, and the same with the test goals choosing (the ceiling no validation rule can pass).

``--cull-step N``: choose by the best validation row at or before step N instead (a population
that stops all but one member there and trains that one on): the kept run's score is still its
own kept actor's. Reads saved files only; runs no simulator.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
from pathlib import Path

from dasmr.training.population import select_member
from dasmr.training.validation_log import ValidationRow, kept_index, read_validation_rows


def test_sr(eval_dir: Path) -> tuple[float, float]:
    """Seen and unseen success rate [%] of an evaluated actor."""
    return tuple(
        json.loads((eval_dir / s / "metrics.json").read_text())["success_rate"] for s in ("seen", "unseen")
    )


def best_row_until(run_dir: Path, step: int) -> ValidationRow:
    """The validation row a run would have kept had it stopped validating after ``step``."""
    rows = [row for row in read_validation_rows(run_dir / "validation.csv") if row.steps <= step]
    if not rows:
        raise SystemExit(f"{run_dir} has no validation at or before step {step}")
    return rows[kept_index(rows)]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("runs", nargs="+", help="RUN_DIR=EVAL_DIR pairs")
    parser.add_argument("--k", nargs="+", type=int, default=[1, 2, 3], help="population sizes")
    parser.add_argument("--cull-step", type=int, help="choose by the validations up to this step")
    args = parser.parse_args()
    pairs = []
    for item in args.runs:
        run, sep, evaluated = item.partition("=")
        if not sep:
            parser.error(f"give RUN_DIR=EVAL_DIR, got {item!r}")
        pairs.append((Path(run), Path(evaluated)))
    scores = {run: test_sr(evaluated) for run, evaluated in pairs}
    runs = [run for run, _ in pairs]
    print(
        f"{len(runs)} runs; kept actors' mean SR {statistics.mean(s[0] for s in scores.values()):.1f} / "
        f"{statistics.mean(s[1] for s in scores.values()):.1f} %"
    )
    culled = {run: best_row_until(run, args.cull_step) for run in runs} if args.cull_step else {}
    for run in runs:
        rule = culled.get(run)
        shown = f", best validation to {args.cull_step}: {rule.success_rate:.0f} %" if rule else ""
        print(f"  {run}: {scores[run][0]:.0f} / {scores[run][1]:.0f} %{shown}")
    print(
        "| k | subsets | kept by validation: mean seen / unseen SR | both >= 95 % | worst seen "
        "| test goals choosing |"
    )
    print("|---|---|---|---|---|---|")
    for k in args.k:
        if not 1 <= k <= len(runs):
            parser.error(f"--k must be between 1 and {len(runs)}, got {k}")
        kept, ceiling = [], []
        for subset in itertools.combinations(runs, k):
            if args.cull_step:
                chosen = subset[kept_index([culled[run] for run in subset])]
            else:
                chosen = select_member(subset)
            kept.append(scores[chosen])
            ceiling.append(max((scores[r] for r in subset), key=sum))
        both = 100 * sum(s[0] >= 95 and s[1] >= 95 for s in kept) / len(kept)
        print(
            f"| {k} | {len(kept)} | {statistics.mean(s[0] for s in kept):.1f} / "
            f"{statistics.mean(s[1] for s in kept):.1f} % | {both:.0f} % | {min(s[0] for s in kept):.0f} % | "
            f"{statistics.mean(s[0] for s in ceiling):.1f} / {statistics.mean(s[1] for s in ceiling):.1f} % |"
        )


if __name__ == "__main__":
    main()
