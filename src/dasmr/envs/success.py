"""The one definition of success, shared by the environment and the evaluation."""

from __future__ import annotations

import numpy as np


def goal_reached(distance_m: np.ndarray | float, threshold_m: float) -> np.ndarray | bool:
    """The centre is within d_th of the goal (orientation ignored); elementwise for arrays."""
    return distance_m <= threshold_m


def is_success(reached: bool, collided: bool, left_workspace: bool) -> bool:
    """An episode succeeds when the goal is reached with no collision and never leaving P so far.

    ``collided`` and ``left_workspace`` are whether that ever happened up to now in the episode:
    a collision is a failure even if the goal is reached afterwards.
    """
    return bool(reached and not collided and not left_workspace)
