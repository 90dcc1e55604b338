"""Where the failures lie: success by the goal's distance to the obstacle, over saved episodes.

    python benchmarks/failure_bands.py GOAL_SET_DIR [GOAL_SET_DIR ...] [--edges 0.6 0.8 1.2]
        [--behind 0.45 0.4]

Each GOAL_SET_DIR is a folder ``dasmr evaluate`` wrote (``.../eval/LABEL/seen``, ``.../unseen``);
give several (seeds, goal sets) to pool them. Goals are sorted into bands of their distance to
the obstacle centre, from the goal exclusion radius (the nearest a reachable goal can be) through
``--edges`` [m] to infinity. Prints one row per band: goals, failures and failure rate, and how
the failures ended, by the metrics ``dasmr evaluate`` counts: collision, no progress (never came
0.1 m closer than the start), other (stopped short, stalled or timed out elsewhere); and two
medians that show how near the obstacle the policy dares to drive: the closest robot-obstacle
clearance of the band's episodes [m] and the closest the failed ones came to their goal [m].
A last row counts the goals behind the obstacle as seen from the start, where the shortest route
changes direction (``benchmarks/start_direction.py``): at most ``--behind`` HALF_WIDTH [m] to
either side of the obstacle centre's x and more than DEPTH [m] beyond its y (the start heads +x
with the obstacle on its +y side). Reads saved episodes only; runs no simulator.
"""

from __future__ import annotations

import argparse
import itertools
import math
from pathlib import Path

import numpy as np

from dasmr.evaluation.evaluate import load_goal_set
from dasmr.evaluation.metrics import no_progress, succeeded


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("folders", nargs="+", type=Path, help="goal-set folders written by dasmr evaluate")
    parser.add_argument("--edges", nargs="+", type=float, default=[0.6, 0.8, 1.2], help="band edges [m]")
    parser.add_argument(
        "--behind",
        nargs=2,
        type=float,
        default=[0.45, 0.4],
        metavar=("HALF_WIDTH", "DEPTH"),
        help="the region behind the obstacle [m]",
    )
    args = parser.parse_args()
    if sorted(args.edges) != args.edges:
        parser.error(f"--edges must increase, got {args.edges}")

    half_width_m, depth_m = args.behind
    if half_width_m <= 0 or depth_m <= 0:
        parser.error(f"--behind needs a positive half width and depth, got {args.behind}")

    rows: list[tuple[float, bool, str, float, float]] = []
    behind: list[bool] = []
    exclusion_m = 0.0
    for folder in args.folders:
        episodes, config = load_goal_set(folder)
        exclusion_m = config.goal_exclusion_radius_m
        ox, oy = config.scene.obstacle_xy_m
        for e in episodes:
            gap = math.hypot(float(e.goal[0]) - ox, float(e.goal[1]) - oy)
            ok = succeeded(e)
            if ok:
                kind = ""
            elif e.collision.any():
                kind = "collision"
            elif no_progress(e):
                kind = "no progress"
            else:
                kind = "other"
            rows.append((gap, ok, kind, float(e.clearance.min()), float(e.distance.min())))
            behind.append(abs(float(e.goal[0]) - ox) <= half_width_m and float(e.goal[1]) - oy > depth_m)

    if args.edges[0] <= exclusion_m:
        parser.error(
            f"--edges must lie beyond the goal exclusion radius {exclusion_m:.3f} m, got {args.edges}"
        )
    gaps = np.array([r[0] for r in rows])
    edges = [exclusion_m, *args.edges, math.inf]
    print(f"{len(rows)} episodes from {len(args.folders)} goal sets; exclusion radius {exclusion_m:.3f} m")
    print(
        "| goal to obstacle centre [m] | goals | failures | failure % | collision | no progress | other "
        "| closest clearance, median [m] | failures' closest to goal, median [m] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for low, high in itertools.pairwise(edges):
        label = f"{low:.2f}-{high:.2f}" if math.isfinite(high) else f">= {low:.2f}"
        print(_row(label, [r for r, g in zip(rows, gaps, strict=True) if low <= g < high]))
    total_failed = sum(not r[1] for r in rows)
    print(f"| all | {len(rows)} | {total_failed} | {100.0 * total_failed / len(rows):.1f} | | | | | |")
    label = f"behind: \\|x - x_o\\| <= {half_width_m:.2f}, y - y_o > {depth_m:.2f}"
    print(_row(label, [r for r, b in zip(rows, behind, strict=True) if b]))


def _row(label: str, inside: list[tuple[float, bool, str, float, float]]) -> str:
    """One table row: the goals ``inside`` a region, their failures by kind and the two medians."""
    failed = [r for r in inside if not r[1]]
    kinds = [sum(r[2] == k for r in failed) for k in ("collision", "no progress", "other")]
    rate = 100.0 * len(failed) / len(inside) if inside else float("nan")
    counts = " | ".join(str(k) for k in kinds)
    clearance = _median([r[3] for r in inside])
    reach = _median([r[4] for r in failed])
    return f"| {label} | {len(inside)} | {len(failed)} | {rate:.1f} | {counts} | {clearance} | {reach} |"


def _median(values: list[float]) -> str:
    """The median to the millimetre, or a dash for no values."""
    return f"{float(np.median(values)):.3f}" if values else "-"


if __name__ == "__main__":
    main()
