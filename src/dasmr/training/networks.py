"""SBX's actor and critic networks with the goal-frame input features (``networks.goal_frame_features``,
``networks.obstacle_distance_features``).

Each class is SBX's own network (the same layers, names and batch normalisation) reading its
input with a feature set of :mod:`dasmr.deploy.input_features` appended, so the folded export
(:func:`dasmr.deploy.export.fold_actor`) and every numpy rollout need only the same features in
front of the first layer.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import flax.linen as nn
import jax.numpy as jnp
from gymnasium import spaces
from sbx.common.policies import SquashedGaussianActor
from sbx.common.policies import VectorCritic as SACVectorCritic
from sbx.crossq.policies import Actor as CrossQActor
from sbx.crossq.policies import VectorCritic as CrossQVectorCritic

from dasmr.deploy.input_features import GOAL_FRAME, GOAL_FRAME_OBSTACLE, GoalFrameLayout, append_features
from dasmr.training.config import Algorithm


class GoalFrameCrossQActor(CrossQActor):
    """CrossQ's actor (BatchRenorm on the input and every hidden layer) on the augmented input."""

    layout: GoalFrameLayout | None = None
    """Where the features read the flattened observation (set by :func:`goal_frame_policy_kwargs`)."""
    input_features: str = GOAL_FRAME
    """The feature set appended (:data:`dasmr.deploy.input_features.FEATURE_COUNTS`), which the
    export records."""

    @nn.compact
    def __call__(self, x: jnp.ndarray, train: bool = False) -> Any:
        return super().__call__(append_features(x, self.layout, self.input_features, jnp), train)


class GoalFrameCrossQCritic(CrossQVectorCritic):
    """CrossQ's pair of critics on the augmented observation (the action is appended after it)."""

    layout: GoalFrameLayout | None = None
    input_features: str = GOAL_FRAME

    @nn.compact
    def __call__(self, obs: jnp.ndarray, action: jnp.ndarray, train: bool = False) -> jnp.ndarray:
        return super().__call__(append_features(obs, self.layout, self.input_features, jnp), action, train)


class GoalFrameSACActor(SquashedGaussianActor):
    """SAC's squashed Gaussian actor on the augmented input."""

    layout: GoalFrameLayout | None = None
    input_features: str = GOAL_FRAME
    """As the CrossQ actor's."""

    @nn.compact
    def __call__(self, x: jnp.ndarray) -> Any:
        return super().__call__(append_features(x, self.layout, self.input_features, jnp))


class GoalFrameSACCritic(SACVectorCritic):
    """SAC's pair of critics on the augmented observation."""

    layout: GoalFrameLayout | None = None
    input_features: str = GOAL_FRAME

    @nn.compact
    def __call__(self, obs: jnp.ndarray, action: jnp.ndarray) -> jnp.ndarray:
        return super().__call__(append_features(obs, self.layout, self.input_features, jnp), action)


_CLASSES = {
    "crossq": (GoalFrameCrossQActor, GoalFrameCrossQCritic),
    "sac": (GoalFrameSACActor, GoalFrameSACCritic),
}


def goal_frame_policy_kwargs(
    algorithm: Algorithm, observation_space: spaces.Dict, obstacle_distances: bool = False
) -> dict[str, Any]:
    """``policy_kwargs`` entries that give an SBX policy the goal-frame networks for this space
    (with ``obstacle_distances``, the feature set with the two obstacle distances).

    SBX flattens a Dict observation in the space's key order before its networks see it, the
    order the layout is computed in.
    """
    keys = tuple(observation_space.spaces)
    sizes = tuple(int(observation_space[k].shape[0]) for k in keys)
    layout = GoalFrameLayout.from_keys(keys, sizes)
    actor, critic = _CLASSES[algorithm]
    features = GOAL_FRAME_OBSTACLE if obstacle_distances else GOAL_FRAME
    return {
        "actor_class": partial(actor, layout=layout, input_features=features),
        "vector_critic_class": partial(critic, layout=layout, input_features=features),
    }
