"""Which way an actor sets off for the goals behind the obstacle: the sign of its first speed command.

    python benchmarks/start_direction.py POLICY.npz [POLICY.npz ...] [--rows 1.3 1.6 1.9]

The robot starts at rest at the origin, heading +x, with the obstacle 0.8 m to its left; a goal
straight behind the obstacle (x = 0) can be reached forwards round the obstacle's +x side or
backwards round its -x side, mirror images of one another, so the shortest route changes
direction at x = 0. For each exported actor (``dasmr export``, or a run's
``validated_policies/``) and each row of goals y = const, this resets the env with each goal on a
2 cm grid of x in [-0.6, 0.6] m, asks the deterministic actor for its first action, and prints the
goal x where the commanded speed v changes sign. A flip far from x = 0 means the actor backs away
from goals that lie ahead of it (or the reverse); the no-progress failures behind the obstacle
(``benchmarks/failure_bands.py``) are episodes whose speed command flips sign at nearly every step.
Runs the env's reset only, no episode.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.envs.dasmr_env import DASMRGoalEnv

GRID_X_M = np.round(np.arange(-0.6, 0.6 + 1e-9, 0.02), 2)
"""Goal x coordinates scanned along each row [m]."""
DIRECTION = {-1.0: "back", 0.0: "stop", 1.0: "fwd"}
"""Which way a speed command of each sign sets off."""


def first_speeds(policy: NumpyPolicy, env: DASMRGoalEnv, goal_y_m: float) -> np.ndarray:
    """The deterministic actor's first speed command (normalised, -1 to 1) for each goal of a row."""
    speeds = []
    for goal_x_m in GRID_X_M:
        observation, _ = env.reset(options={"goal": (float(goal_x_m), goal_y_m)})
        action, _ = policy.predict(observation, deterministic=True)
        speeds.append(float(np.ravel(action)[0]))
    return np.array(speeds)


def sign_changes(speeds: np.ndarray) -> list[str]:
    """Each sign change of the speed along the row: the goal x [m] at the left end of its grid
    step, and which way the actor sets off on either side ("back/fwd": backwards for the goals
    left of it, forwards for those right of it)."""
    signs = np.sign(speeds)
    return [
        f"{GRID_X_M[i]:+.2f} ({DIRECTION[signs[i]]}/{DIRECTION[signs[i + 1]]})"
        for i in np.flatnonzero(signs[:-1] != signs[1:])
    ]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("policies", nargs="+", type=Path, help="exported actors (.npz)")
    parser.add_argument(
        "--rows", nargs="+", type=float, default=[1.3, 1.6, 1.9], help="goal rows y [m] behind the obstacle"
    )
    args = parser.parse_args()
    env = DASMRGoalEnv()
    try:
        print("| actor | " + " | ".join(f"flips at y = {y} m" for y in args.rows) + " |")
        print("|---|" + "---|" * len(args.rows))
        for path in args.policies:
            policy = NumpyPolicy.load(path)
            cells = []
            for goal_y_m in args.rows:
                speeds = first_speeds(policy, env, goal_y_m)
                flips = sign_changes(speeds)
                cells.append(", ".join(flips) if flips else f"none ({DIRECTION[np.sign(speeds[0])]})")
            print(f"| {path} | " + " | ".join(cells) + " |")
    finally:
        env.close()


if __name__ == "__main__":
    main()
