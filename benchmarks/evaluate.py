"""Wall-clock of evaluating a run the way ``dasmr reproduce`` does, on one worker and on several.

    python benchmarks/evaluate.py RUN_DIR [--episodes 100] [--workers 2] [--rounds 3]

Times loading and exporting the run's final and best models (``candidate_from_run``), then
``evaluate_candidates`` on their seen and unseen goals (the report's four goal sets) with one
worker and with ``--workers`` side by side, alternating the two in each round so that both see the
same load on a shared machine. Prints each round, the medians, their ratio, and the env steps the
rollouts took. Failing episodes run the full 800 steps, so a weak policy is the slow case.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from dasmr.evaluation.campaign import candidate_from_run, evaluate_candidates
from dasmr.evaluation.evaluate import load_episodes


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("run", type=Path)
    parser.add_argument("--episodes", type=int, default=100, help="goals per goal set")
    parser.add_argument("--workers", type=int, default=2, help="the side-by-side case")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    if args.workers < 2 or args.rounds < 1:
        parser.error("--workers must be at least 2 (one is the baseline) and --rounds at least 1")

    start = time.perf_counter()
    candidates = [candidate_from_run(args.run)]
    if (args.run / "best_model.zip").is_file():
        candidates.append(candidate_from_run(args.run, best=True))
    loaded = time.perf_counter() - start
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"run: {args.run}; load + export {len(candidates)} models: {loaded:.1f} s")

    times: dict[int, list[float]] = {1: [], args.workers: []}
    steps = 0
    for r in range(args.rounds):
        for workers in times:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                results, _ = evaluate_candidates(
                    candidates, Path(tmp), "both", args.episodes, workers=workers
                )
                times[workers].append(time.perf_counter() - t0)
                steps = sum(e.steps for res in results for e in load_episodes(res.folder))
        row = ", ".join(f"{w} worker(s) {t[-1]:.1f} s" for w, t in times.items())
        print(f"round {r + 1}: {row}")
    one, many = (statistics.median(t) for t in times.values())
    sets = 2 * len(candidates)
    print(
        f"{sets} goal sets of {args.episodes} episodes, {steps} env steps: median {one:.1f} s on one "
        f"worker, {many:.1f} s on {args.workers} ({one / many:.2f}x)"
    )


if __name__ == "__main__":
    main()
