"""What a collision costs under the paper's sparse reward, against arriving later, over saved episodes.

    python benchmarks/collision_cost.py GOAL_SET_DIR [GOAL_SET_DIR ...] [--gamma 0.995]

Each GOAL_SET_DIR is a folder ``dasmr evaluate`` wrote (``.../eval/LABEL/seen``, ``.../unseen``);
give several to pool them. For every episode that touched the obstacle, the script scores the
recorded path twice with the env's own reward terms: as it was, and with its collision flags
cleared (the same path, had it kept 5 cm further off). The discounted difference up to the first
arrival within d_th is the price of the collision to a learner that maximises the discounted
return; the script turns it into the break-even delay: how many steps later a clean path could
arrive and still score as well. A small delay means a brief clip is what the reward asks for,
while the evaluation counts the episode as a failure. Prints one row per collided episode and
the medians. Reads saved episodes only; runs no simulator.

The break-even delay D solves, for a clean path arriving at step index a (reward +1 there, -1
before, the episode ending on arrival as training's does):

    gamma^a * (1 - gamma^D) * (2 - gamma) / (1 - gamma) = collision cost,

and is infinite where no delay costs as much (the clip is dearer than never arriving).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from dasmr.envs.config import EnvConfig
from dasmr.envs.reward import reward_terms
from dasmr.evaluation.episode import EpisodeRecord
from dasmr.evaluation.evaluate import load_goal_set
from dasmr.evaluation.metrics import first_arrival
from dasmr.training.presets import fast


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("folders", nargs="+", type=Path, help="goal-set folders written by dasmr evaluate")
    parser.add_argument(
        "--gamma", type=float, default=fast().algo.gamma, help="discount factor (default: the fast preset's)"
    )
    args = parser.parse_args()
    if not 0.0 < args.gamma < 1.0:
        parser.error(f"--gamma must lie in (0, 1), got {args.gamma}")

    print(
        "| goal set | goal (x, y) [m] | collision steps | first collision step | arrival step "
        "| collision cost | break-even delay [steps] | [s] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    delays: list[float] = []
    costs: list[float] = []
    never = 0
    for folder in args.folders:
        episodes, config = load_goal_set(folder)
        for e in episodes:
            if not e.collision.any():
                continue
            arrival = first_arrival(e)
            cost = _collision_cost(e, config, args.gamma, arrival)
            goal = f"({float(e.goal[0]):.2f}, {float(e.goal[1]):.2f})"
            first = int(np.flatnonzero(e.collision)[0])
            head = f"| {folder} | {goal} | {int(e.collision.sum())} | {first} |"
            if arrival is None:
                never += 1
                print(f"{head} never | {cost:.2f} | - | - |")
                continue
            delay = _break_even_delay(cost, arrival, args.gamma)
            delays.append(delay)
            costs.append(cost)
            print(f"{head} {arrival} | {cost:.2f} | {delay:.0f} | {delay * e.dt_s:.2f} |")
    if not delays and not never:
        print("no episode in these goal sets touched the obstacle")
        return
    if delays:
        print(
            f"{len(delays)} collided episodes arrived: median collision cost {np.median(costs):.2f}, "
            f"median break-even delay {np.median(delays):.0f} steps (gamma {args.gamma})"
        )
    print(f"{never} collided episodes never arrived")


def _collision_cost(e: EpisodeRecord, config: EnvConfig, gamma: float, arrival: int | None) -> float:
    """Discounted return lost to the collision flags, up to the first arrival (or the whole episode)."""
    end = e.steps if arrival is None else arrival + 1
    distance, oob = e.distance[1 : end + 1], e.out_of_bounds[:end]
    recorded = sum(reward_terms(config, distance, e.collision[:end], oob).values())
    if not np.allclose(recorded, e.reward[:end]):
        raise ValueError(
            "the recorded rewards do not match the env config saved with them: re-evaluate the run"
        )
    clean = sum(reward_terms(config, distance, np.zeros(end, dtype=bool), oob).values())
    return float(np.sum(gamma ** np.arange(end) * (clean - recorded)))


def _break_even_delay(cost: float, arrival: int, gamma: float) -> float:
    """Steps by which a clean arrival at step index ``arrival`` can slip and still score as well."""
    share = cost * (1.0 - gamma) / ((2.0 - gamma) * gamma**arrival)
    return math.inf if share >= 1.0 else math.log(1.0 - share) / math.log(gamma)


if __name__ == "__main__":
    main()
