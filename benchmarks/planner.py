"""Planning time per goal and the planner + tracker's Table II metrics on seen and unseen goals.

    python benchmarks/planner.py [--episodes 100] [--out reports/planner]

Plans each goal once at the tracking setting (what the tracker uses), prints the planning-time
distribution and the number of goals solved, then evaluates the tracker through `dasmr evaluate`'s
loop (with spl_feasible) and prints the table.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
from pathlib import Path

from dasmr.envs.config import EnvConfig
from dasmr.evaluation.campaign import evaluate_candidates, planner_candidate
from dasmr.evaluation.goalsets import seen_goals, unseen_goals
from dasmr.planning.reeds_shepp import plan
from dasmr.planning.reference import feasible_lengths
from dasmr.planning.tracker import TRACKING_PLANNER


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--out", type=Path, default=Path("reports/planner"))
    args = parser.parse_args()
    config = EnvConfig()
    start = (*config.scene.start_xy_m, config.scene.start_yaw_rad)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    for name, goals in (
        ("seen", seen_goals(config, 9527, args.episodes)),
        ("unseen", unseen_goals(config, args.episodes)),
    ):
        paths = [plan(config, start, g, TRACKING_PLANNER) for g in goals]
        times = [p.planning_time_s for p in paths]
        print(
            f"{name}: {sum(p.solved for p in paths)}/{len(paths)} goals planned; planning time "
            f"median {statistics.median(times):.2f} s, max {max(times):.2f} s "
            f"(budget {TRACKING_PLANNER.time_budget_s} s)"
        )
    _, table = evaluate_candidates(
        [planner_candidate(config)], args.out, "both", args.episodes, reference_lengths=feasible_lengths
    )
    print(table)


if __name__ == "__main__":
    main()
