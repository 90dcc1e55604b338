"""Goal-frame input features: the goal and the obstacle seen from the robot, appended to the state.

The paper's state holds positions in the world frame (X_c, X_d, X_o) and the heading theta_c as
an angle. What the robot has to act on is where the goal lies relative to its own axes, a product
of cos/sin(theta_c) with differences of positions, which a ReLU MLP can only approximate piece by
piece, coarsest exactly where precision decides success (the last 0.3 m). With
``networks.goal_frame_features`` each network (actor and critics) computes these numbers from its
input itself, a fixed layer with no weights, and sees them beside the unchanged 16-number state:

=====  ========================================================  ====
index  feature                                                   unit
=====  ========================================================  ====
0-1    cos(theta_c), sin(theta_c)                                 -
2-3    goal (desired_goal - X_c) in the robot frame: ahead, left  m
4      distance to the goal                                       m
5-6    obstacle (X_o - X_c) in the robot frame: ahead, left       m
=====  ========================================================  ====

With ``networks.obstacle_distance_features`` as well (the set :data:`GOAL_FRAME_OBSTACLE`), two
more follow them:

=====  ========================================================  ====
index  feature                                                   unit
=====  ========================================================  ====
7      distance from the robot centre to the obstacle centre      m
8      distance from the goal to the obstacle centre              m
=====  ========================================================  ====

Both are norms of differences of state entries, round functions that a ReLU MLP approximates in
facets. The second says, for the whole episode, how close to the obstacle the robot must end:
the goals within 0.6 m of the obstacle centre are where the kept actors fail most (session 37,
docs/training.md), and nothing else in the input names them.

The goal is the ``desired_goal`` entry (what HER relabels), the position the ``achieved_goal``
entry (X_c). One function serves numpy (exports, rollouts) and JAX (training), so the two cannot
drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

GOAL_FRAME = "goal_frame"
"""The name the exports record for the seven goal-frame features."""
GOAL_FRAME_OBSTACLE = "goal_frame_obstacle"
"""The name the exports record for the goal-frame features followed by the two obstacle distances."""
N_FEATURES = 7
"""How many numbers :func:`goal_frame_features` appends."""
FEATURE_COUNTS = {GOAL_FRAME: N_FEATURES, GOAL_FRAME_OBSTACLE: N_FEATURES + 2}
"""How many numbers each named feature set appends (the names an export may record)."""

_HEADING_INDEX = 4
"""theta_c inside the state (dasmr.envs.dasmr_env.OBSERVATION_LABELS)."""
_OBSTACLE_INDEX = 14
"""x_o, y_o inside the state."""


@dataclass(frozen=True)
class GoalFrameLayout:
    """Columns of the concatenated network input that the features are computed from."""

    position: int
    """First of the two columns of X_c (achieved_goal)."""
    goal: int
    """First of the two columns of the goal (desired_goal)."""
    heading: int
    """Column of theta_c."""
    obstacle: int
    """First of the two columns of X_o."""

    @classmethod
    def from_keys(cls, keys: tuple[str, ...], sizes: tuple[int, ...]) -> GoalFrameLayout:
        """The layout of ``concat(obs[k] for k in keys)``, the order the networks read the dict in."""
        starts, offset = {}, 0
        for key, size in zip(keys, sizes, strict=True):
            starts[key] = offset
            offset += size
        missing = {"achieved_goal", "desired_goal", "observation"} - set(starts)
        if missing:
            raise ValueError(f"goal-frame features need the observation keys {sorted(missing)}")
        state = starts["observation"]
        return cls(
            starts["achieved_goal"], starts["desired_goal"], state + _HEADING_INDEX, state + _OBSTACLE_INDEX
        )


def goal_frame_features(x: Any, layout: GoalFrameLayout, xp: Any, obstacle_distances: bool = False) -> Any:
    """``x`` (batch, inputs) with the seven goal-frame features appended (batch, inputs + 7), and
    with ``obstacle_distances`` the two obstacle distances after them (batch, inputs + 9).

    ``xp`` is the array module: ``numpy`` or ``jax.numpy``.
    """
    cos, sin = xp.cos(x[:, layout.heading]), xp.sin(x[:, layout.heading])

    def robot_frame(first: int) -> tuple[Any, Any]:
        dx = x[:, first] - x[:, layout.position]
        dy = x[:, first + 1] - x[:, layout.position + 1]
        return cos * dx + sin * dy, cos * dy - sin * dx

    goal_ahead, goal_left = robot_frame(layout.goal)
    obstacle_ahead, obstacle_left = robot_frame(layout.obstacle)
    distance = xp.sqrt(goal_ahead * goal_ahead + goal_left * goal_left)
    columns = [cos, sin, goal_ahead, goal_left, distance, obstacle_ahead, obstacle_left]
    if obstacle_distances:
        goal_dx = x[:, layout.goal] - x[:, layout.obstacle]
        goal_dy = x[:, layout.goal + 1] - x[:, layout.obstacle + 1]
        columns += [
            xp.sqrt(obstacle_ahead * obstacle_ahead + obstacle_left * obstacle_left),
            xp.sqrt(goal_dx * goal_dx + goal_dy * goal_dy),
        ]
    features = xp.stack(columns, axis=1)
    return xp.concatenate([x, features.astype(x.dtype)], axis=1)


def append_features(x: Any, layout: GoalFrameLayout, name: str, xp: Any) -> Any:
    """``x`` with the named feature set (:data:`FEATURE_COUNTS`) appended."""
    if name not in FEATURE_COUNTS:
        raise ValueError(f"unknown input features {name!r}: this dasmr reads {sorted(FEATURE_COUNTS)}")
    return goal_frame_features(x, layout, xp, obstacle_distances=name == GOAL_FRAME_OBSTACLE)
