"""An exponential moving average of the actor: Polyak averaging of the policy for validation.

Validation success swings by 10-30 points between neighbouring validations of one run while the
runs still improve (docs/training.md): the actor follows a critic that keeps moving. Averaging the
policy's weights over the recent updates is the standard remedy (weight averaging in deep RL,
Nikishin et al. 2018, "Improving Stability in Deep Reinforcement Learning with Weight Averaging").
The average never feeds back into training: it is only validated beside the current actor, and
kept as ``best_model.zip`` when it validates best. It averages the actor's parameters and the
floating-point BatchRenorm statistics (running mean and variance), which the inference-mode actor
uses; BatchRenorm's integer counters are taken from the current actor.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import flax.serialization
import jax
import jax.numpy as jnp
import numpy as np


def _is_float(x: Any) -> bool:
    return np.issubdtype(np.asarray(x).dtype, np.floating)


class ActorAverage:
    """The exponential moving average of an SBX CrossQ or SAC model's actor.

    ``decay`` is the weight kept per gradient step: after k updates since the last call,
    ``average = decay**k * average + (1 - decay**k) * current``. Its horizon is about
    ``1 / (1 - decay)`` updates (0.9998: 5,000 updates, 10,000 steps of ``fast``).
    """

    FILE = "actor_average.msgpack"
    """The average's name inside a checkpoint folder."""

    def __init__(self, decay: float) -> None:
        if not 0.0 < decay < 1.0:
            raise ValueError(f"the actor average's decay must lie in (0, 1), got {decay}")
        self.decay = decay
        self.params: Any = None
        self.batch_stats: Any = None
        self.n_updates = 0
        """The model's gradient-step count when the average was last updated."""

    @property
    def started(self) -> bool:
        return self.params is not None

    def update(self, model: Any) -> None:
        """Fold in the model's current actor, weighted by the updates made since the last call.

        The first call copies the actor; a call with no update since the last one changes nothing
        (and copies nothing from the device: the checkpoint and the validation call it again)."""
        n_updates = int(model._n_updates)
        if self.started and n_updates <= self.n_updates:
            return
        state = model.policy.actor_state
        params = jax.device_get(state.params)
        stats = jax.device_get(getattr(state, "batch_stats", None) or {})
        if not self.started:
            self.params, self.batch_stats = params, stats
        else:
            kept = self.decay ** (n_updates - self.n_updates)

            def mix(avg: Any, cur: Any) -> Any:
                return kept * avg + (1.0 - kept) * cur if _is_float(cur) else cur

            self.params = jax.tree_util.tree_map(mix, self.params, params)
            self.batch_stats = jax.tree_util.tree_map(mix, self.batch_stats, stats)
        self.n_updates = n_updates

    @contextmanager
    def installed(self, model: Any) -> Iterator[None]:
        """Within the block the model's actor is the average (to export or save it); the current
        actor is put back afterwards, the very same object, so nothing of training changes."""
        if not self.started:
            raise RuntimeError("the actor average has no value yet: call update(model) first")
        current = model.policy.actor_state
        replaced = {"params": jax.tree_util.tree_map(jnp.asarray, self.params)}
        if getattr(current, "batch_stats", None) is not None:
            replaced["batch_stats"] = jax.tree_util.tree_map(jnp.asarray, self.batch_stats)
        model.policy.actor_state = current.replace(**replaced)
        try:
            yield
        finally:
            model.policy.actor_state = current

    def to_bytes(self) -> bytes:
        """The average and its update count, for a checkpoint."""
        state = {"params": self.params, "batch_stats": self.batch_stats, "n_updates": self.n_updates}
        return flax.serialization.msgpack_serialize(state)

    def restore(self, data: bytes) -> None:
        """Continue from a checkpoint's :meth:`to_bytes`."""
        state = flax.serialization.msgpack_restore(data)
        self.params, self.batch_stats = state["params"], state["batch_stats"]
        self.n_updates = int(state["n_updates"])
