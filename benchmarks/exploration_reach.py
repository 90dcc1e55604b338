"""How far random exploration takes the robot, with the noise redrawn every step or held longer.

Why: the wheel and steering set-points are rate-limited (2 pi rad/s^2, pi/6 rad/s), so white
noise at 40 Hz integrates away and the robot barely moves; holding each noise draw for N steps
(``algo.exploration_hold_steps``, or ``algo.warmup_hold_steps`` for the random warm-up) lets it
drive off. For each N, runs episodes of actions redrawn every N steps, on the paper's scene, and
prints the median over episodes of the farthest the centre got from its start [m]. The actions
are squashed Gaussian, tanh(z) with z ~ N(0, 1) (``--draw gaussian``: the actor's noise), or
uniform in the action box (``--draw uniform``: SB3's warm-up actions). ``--exponent BETA`` makes
the Gaussian z coloured, one (1/f)^BETA sequence per episode as ``algo.exploration_noise_exponent``
draws it (1: pink), each value then held ``--holds`` steps (1: as training uses it).

    python benchmarks/exploration_reach.py [--holds 1,8,32] [--episodes 5] [--seed 0] [--draw gaussian]
        [--exponent 0]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics

import numpy as np
from colorednoise import powerlaw_psd_gaussian

from dasmr.envs.dasmr_env import DASMRGoalEnv

FAR_GOAL = (-2.0, 2.0)
"""A goal in the far corner of the goal region, so that random driving hardly ever ends the
episode by reaching it."""


def farthest_reach_m(
    env: DASMRGoalEnv, hold_steps: int, rng: np.random.Generator, draw: str, exponent: float = 0.0
) -> float:
    """One episode of held random actions (``draw``: "gaussian" or "uniform"; a Gaussian draw
    coloured with ``exponent`` > 0); the farthest distance from the start [m]."""
    obs, _ = env.reset(options={"goal": FAR_GOAL})
    start = obs["achieved_goal"].astype(np.float64)
    steps = env.config.max_episode_steps
    coloured = powerlaw_psd_gaussian(exponent, (2, steps), random_state=rng) if exponent > 0 else None
    farthest = 0.0
    for t in range(steps):
        if t % hold_steps == 0:
            if coloured is not None:
                drawn = np.tanh(coloured[:, t])
            elif draw == "gaussian":
                drawn = np.tanh(rng.standard_normal(2))
            else:
                drawn = rng.uniform(-1.0, 1.0, 2)
            action = drawn.astype(np.float32)
        obs, _, terminated, truncated, _ = env.step(action)
        farthest = max(farthest, float(np.linalg.norm(obs["achieved_goal"] - start)))
        if terminated or truncated:
            break
    return farthest


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--holds", default="1,8,32", help="noise hold lengths N [steps], comma-separated")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--draw", choices=("gaussian", "uniform"), default="gaussian")
    parser.add_argument("--exponent", type=float, default=0.0, help="colour of the Gaussian draws (1: pink)")
    args = parser.parse_args()
    holds = [int(h) for h in args.holds.split(",")]
    if any(h < 1 for h in holds) or args.episodes < 1:
        parser.error("hold lengths and --episodes must be positive integers")
    if args.exponent < 0 or (args.exponent > 0 and args.draw != "gaussian"):
        parser.error("--exponent must be >= 0 and colours only --draw gaussian")
    env = DASMRGoalEnv()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(
        f"{args.episodes} episodes of at most {env.config.max_episode_steps} steps per hold length, "
        f"{args.draw} actions" + (f", noise exponent {args.exponent:g}" if args.exponent > 0 else "")
    )
    try:
        for hold in holds:
            rng = np.random.default_rng(args.seed)
            reach = [farthest_reach_m(env, hold, rng, args.draw, args.exponent) for _ in range(args.episodes)]
            print(
                f"noise held {hold:3d} steps: farthest from start median {statistics.median(reach):.2f} m "
                f"(min {min(reach):.2f}, max {max(reach):.2f})"
            )
    finally:
        env.close()


if __name__ == "__main__":
    main()
