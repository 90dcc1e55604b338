"""Would more validation goals keep a better actor? A run's selection, studied afterwards.

    python benchmarks/selection.py RUN [--validation-goals 200] [--episodes 100]
        [--from-step 250000] [--workers 2] [--collision-weight 2]

RUN must have been trained with ``--set validation.keep_policies=true``, so that every validated
actor's export lies in ``RUN/validated_policies/``. Each actor validated from ``--from-step`` on
is rolled out to the first ``--validation-goals`` goals of the run's validation sequence (its first
``validation.episodes`` goals are the ones training validated on: their success rate is checked
against ``validation.csv``; the rules are also applied to the first 50, 100 and 200 of them,
below ``--validation-goals``) and to the seen and unseen test goals that ``dasmr evaluate`` draws
(``--episodes`` each). Prints one row per actor (its success and collision rates on the first k
validation goals, and how it tests), then the actor each rule keeps and how it tests:
the highest success on the first k validation goals (ties: fewer collisions, the lower final
error, then the earlier row, as training's Validator keeps), the same with each validation
collision weighed as ``--collision-weight`` failed episodes more (success rate minus that many
times the collision rate), the highest validation SPL, the final actor, and the best on the test
goals themselves (a ceiling no rule can reach without looking at them); last, how closely each
k-goal validation rate tracks the test rate (the mean of seen and unseen) over the actors.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.envs.config import EnvConfig
from dasmr.evaluation.evaluate import rollout_goal_set
from dasmr.evaluation.goalsets import seen_goals, unseen_goals
from dasmr.evaluation.metrics import summarize
from dasmr.training.callbacks import kept_policy_path
from dasmr.training.rundir import load_run_config
from dasmr.training.validation_log import (
    CURRENT,
    VALIDATION_CSV,
    Beats,
    ValidationRow,
    kept_index,
    read_validation_rows,
)


@dataclass(frozen=True)
class Scores:
    """One actor's success rates [%] and final errors [m] on the goal sets of the study."""

    step: int
    actor: str
    validation: dict[int, ValidationRow]
    """The row a validation on the first k goals would have written, by k."""
    seen_sr: float
    unseen_sr: float
    seen_spl: float
    unseen_spl: float
    collisions: float
    """Collision rate over the seen and unseen episodes [%]."""

    @property
    def test_sr(self) -> float:
        """Mean of the seen and unseen success rates [%]."""
        return (self.seen_sr + self.unseen_sr) / 2


def score(
    path: Path, step: int, actor: str, env: EnvConfig, goal_sets: dict[str, list], sizes: list[int]
) -> Scores:
    """Roll the exported actor at ``path`` out to every goal set (in a worker process)."""
    policy = NumpyPolicy.load(path)
    episodes = {name: rollout_goal_set(policy, env, goals) for name, goals in goal_sets.items()}
    seen, unseen = summarize(episodes["seen"]), summarize(episodes["unseen"])
    return Scores(
        step=step,
        actor=actor,
        validation={
            k: ValidationRow.from_metrics(summarize(episodes["validation"][:k]), step, 0.0, actor)
            for k in sizes
        },
        seen_sr=float(seen["success_rate"]),
        unseen_sr=float(unseen["success_rate"]),
        seen_spl=float(seen["spl"]),
        unseen_spl=float(unseen["spl"]),
        collisions=(float(seen["collision_rate"]) + float(unseen["collision_rate"])) / 2,
    )


def kept_by(scores: list[Scores], k: int, beats: Beats = ValidationRow.beats) -> Scores:
    """The actor a k-goal validation keeps: a later row must beat the best so far (by default by
    the Validator's rule, :meth:`ValidationRow.beats`), so ties keep the earlier actor."""
    return scores[kept_index([s.validation[k] for s in scores], beats)]


def collision_weighted(weight: float) -> Beats:
    """Higher success rate less ``weight`` times the collision rate; ties as the Validator."""

    def key(r: ValidationRow) -> tuple[float, float, float]:
        return (r.success_rate - weight * r.collision_rate, -r.collision_rate, -r.ae_mean)

    return lambda row, best: key(row) > key(best)


def spl_beats(row: ValidationRow, best: ValidationRow) -> bool:
    """Higher SPL (collided and failed episodes score 0 in it); ties as the Validator."""
    return row.spl > best.spl or (row.spl == best.spl and row.beats(best))


def tracking(scores: list[Scores], k: int) -> tuple[float, float, float]:
    """How the k-goal validation rate tracks the test rate (the mean of seen and unseen) over the
    actors: median and largest absolute difference [points], and Pearson's correlation."""
    validation = np.array([s.validation[k].success_rate for s in scores])
    test = np.array([s.test_sr for s in scores])
    gap = np.abs(validation - test)
    return float(np.median(gap)), float(gap.max()), float(np.corrcoef(validation, test)[0, 1])


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("run", type=Path)
    parser.add_argument("--validation-goals", type=int, default=200)
    parser.add_argument("--episodes", type=int, default=100, help="seen and unseen test goals each")
    parser.add_argument("--from-step", type=int, default=250_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--collision-weight",
        type=float,
        default=2.0,
        help="failed episodes a validation collision counts as, beyond its own failure, in the weighted rule",
    )
    args = parser.parse_args()

    config = load_run_config(args.run)
    trained_on = config.validation.episodes
    if args.validation_goals < trained_on:
        sys.exit(f"--validation-goals must be at least the run's validation.episodes ({trained_on})")
    # The preset's 50 goals too when the run validated on more: they are the first 50 of its.
    shorter = {k for k in (50, 100, 200) if k < args.validation_goals}
    sizes = sorted({trained_on, args.validation_goals} | shorter)
    rows = [r for r in read_validation_rows(args.run / VALIDATION_CSV) if r.steps >= args.from_step]
    missing = [r for r in rows if not kept_policy_path(args.run, r.steps, r.actor).is_file()]
    if not rows or missing:
        sys.exit(
            f"{args.run}: {len(rows)} validation rows from step {args.from_step}, "
            f"{len(missing)} without a kept policy: train with --set validation.keep_policies=true"
        )
    env = config.env
    goal_sets = {
        "validation": unseen_goals(env, args.validation_goals, config.validation.goal_seed),
        "seen": seen_goals(env, config.algo.seed, args.episodes),
        "unseen": unseen_goals(env, args.episodes),
    }
    print(
        f"{args.run}: {len(rows)} validated actors from step {args.from_step}; validation goals "
        f"{args.validation_goals} (training used the first {trained_on}), test goals {args.episodes} each",
        flush=True,
    )
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [
            pool.submit(
                score, kept_policy_path(args.run, r.steps, r.actor), r.steps, r.actor, env, goal_sets, sizes
            )
            for r in rows
        ]
        for done, future in enumerate(as_completed(futures), start=1):
            s = future.result()
            print(f"  {done}/{len(futures)}: {s.step} {s.actor}", flush=True)
        scores = [f.result() for f in futures]

    header = " | ".join(f"val {k} (collisions)" for k in sizes)
    print(f"\n| step | actor | {header} | seen | unseen | SPL seen / unseen | collisions |")
    print("|---|---|" + "---|" * len(sizes) + "---|---|---|---|")
    for row, s in zip(rows, scores, strict=True):
        if s.validation[trained_on].success_rate != row.success_rate:
            sys.exit(
                f"step {row.steps} {row.actor}: {s.validation[trained_on].success_rate} % on the training's "
                f"validation goals against {row.success_rate} % in validation.csv: not the same actor"
            )
        vals = " | ".join(
            f"{s.validation[k].success_rate:.1f} ({s.validation[k].collision_rate:.1f})" for k in sizes
        )
        print(
            f"| {s.step} | {s.actor} | {vals} | {s.seen_sr:.0f} | {s.unseen_sr:.0f} | "
            f"{s.seen_spl:.2f} / {s.unseen_spl:.2f} | {s.collisions:.1f} |"
        )

    print("\n| rule | kept actor | seen | unseen | mean | SPL seen / unseen | collisions |")
    print("|---|---|---|---|---|---|---|")
    rules = {f"best of {k} validation goals": kept_by(scores, k) for k in sizes}
    weighted = collision_weighted(args.collision_weight)
    for k in sizes:
        rules[f"SR - {args.collision_weight:g} x collisions on {k} goals"] = kept_by(scores, k, weighted)
        rules[f"best SPL on {k} goals"] = kept_by(scores, k, spl_beats)
    rules["final actor (the current one at the last row)"] = next(
        s for s in reversed(scores) if s.actor == CURRENT
    )
    rules["best on the test goals (ceiling)"] = max(scores, key=lambda s: s.test_sr)
    for rule, s in rules.items():
        print(
            f"| {rule} | {s.step} {s.actor} | {s.seen_sr:.0f} | {s.unseen_sr:.0f} | {s.test_sr:.1f} | "
            f"{s.seen_spl:.3f} / {s.unseen_spl:.3f} | {s.collisions:.1f} |"
        )

    print("\n| validation goals | median / largest difference from the test rate | correlation |")
    print("|---|---|---|")
    for k in sizes:
        median, largest, correlation = tracking(scores, k)
        print(f"| {k} | {median:.2f} / {largest:.1f} points | {correlation:.2f} |")


if __name__ == "__main__":
    main()
