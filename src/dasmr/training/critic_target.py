"""CrossQ's critic update with a TD target between the minimum and the mean of its critics.

SAC's clipped double Q (Fujimoto et al., 2018), which SBX's CrossQ keeps without target
networks, bootstraps each critic from the *minimum* of the critics' next-state estimates. That
minimum is biased low, and the bias compounds through every bootstrap: with a discount of 0.995 a
step's bias is summed over an effective horizon of 200 steps. The `fast` runs' critics end 3 to 7
times below the return of never arriving, the weaker runs further (docs/training.md, "The
critics' TD target"). A *pessimism* beta blends the two ends (the bound the TOP agent of Moskovitz et
al., 2021, tunes): the next value is ``beta * min + (1 - beta) * mean`` over the critics, so 1 is
SBX's minimum and 0 their mean (for two critics, mean - beta * half their spread). Only the
bootstrapped target changes; the actor keeps maximising the minimum.
"""

from __future__ import annotations

from functools import cache, partial
from typing import Any

import flax
import jax
import jax.numpy as jnp
from flax.training.train_state import TrainState
from sbx.common.type_aliases import BatchNormTrainState

SBX_PESSIMISM = 1.0
"""The pessimism of SBX's own update (the minimum of the critics), which is then used as is."""


def next_value(qf_next_values: jax.Array, pessimism: float) -> jax.Array:
    """The critics' combined next-state estimate, shape ``(n_critics, batch, 1)`` -> ``(batch,
    1)``: ``pessimism * min + (1 - pessimism) * mean`` over the critics."""
    lowest = jnp.min(qf_next_values, axis=0)
    return lowest + (1.0 - pessimism) * (jnp.mean(qf_next_values, axis=0) - lowest)


def update_critic(
    actor_state: BatchNormTrainState,
    qf_state: BatchNormTrainState,
    ent_coef_state: TrainState,
    observations: jax.Array,
    actions: jax.Array,
    next_observations: jax.Array,
    rewards: jax.Array,
    dones: jax.Array,
    discounts: jax.Array,
    key: jax.Array,
    *,
    pessimism: float,
) -> tuple[BatchNormTrainState, tuple[jax.Array, jax.Array], jax.Array]:
    """SBX 0.28's ``CrossQ.update_critic`` (same arguments, same random draws, same results at a
    pessimism of 1), with its next value from :func:`next_value`: one joint batch-normalised
    forward pass over current and next state-actions, the entropy term, the squared TD error
    summed over the critics."""
    key, noise_key, dropout_key_current = jax.random.split(key, 3)
    dist = actor_state.apply_fn(
        {"params": actor_state.params, "batch_stats": actor_state.batch_stats},
        next_observations,
        train=False,
    )
    next_state_actions = dist.sample(seed=noise_key)
    next_log_prob = dist.log_prob(next_state_actions)
    ent_coef_value = ent_coef_state.apply_fn({"params": ent_coef_state.params})

    def mse_loss(
        params: flax.core.FrozenDict, batch_stats: flax.core.FrozenDict, dropout_key: jax.Array
    ) -> tuple[jax.Array, Any]:
        # CrossQ's joint pass: the batch statistics are those of the mixture of both halves.
        q_values, state_updates = qf_state.apply_fn(
            {"params": params, "batch_stats": batch_stats},
            jnp.concatenate([observations, next_observations], axis=0),
            jnp.concatenate([actions, next_state_actions], axis=0),
            rngs={"dropout": dropout_key},
            mutable=["batch_stats"],
            train=True,
        )
        current_q_values, qf_next_values = jnp.split(q_values, 2, axis=1)
        next_q_values = next_value(qf_next_values, pessimism) - ent_coef_value * next_log_prob[:, None]
        target_q_values = rewards[:, None] + (1 - dones[:, None]) * discounts[:, None] * next_q_values
        loss = 0.5 * ((jax.lax.stop_gradient(target_q_values) - current_q_values) ** 2).mean(axis=1).sum()
        return loss, state_updates

    (qf_loss_value, state_updates), grads = jax.value_and_grad(mse_loss, has_aux=True)(
        qf_state.params, qf_state.batch_stats, dropout_key_current
    )
    qf_state = qf_state.apply_gradients(grads=grads)
    qf_state = qf_state.replace(batch_stats=state_updates["batch_stats"])
    return qf_state, (qf_loss_value, ent_coef_value), key


@cache
def with_pessimism(algorithm: type, pessimism: float) -> type:
    """A subclass of the CrossQ class ``algorithm`` whose critic update bootstraps with this
    pessimism. SBX's jitted update loop takes its class as a static argument and calls
    ``cls.update_critic``, so each pessimism compiles once, and its value is a constant of that
    compiled loop; cached, so a run switching at a late step compiles twice in all."""
    update = staticmethod(jax.jit(partial(update_critic, pessimism=pessimism)))
    namespace = {"update_critic": update, "__module__": algorithm.__module__}
    return type(algorithm.__name__, (algorithm,), namespace)


class CriticTargetPessimism:
    """Mixin for SBX's CrossQ: every update phase bootstraps its critics with the pessimism
    ``critic_target_pessimism`` (:func:`next_value`). At :data:`SBX_PESSIMISM` SBX's own update
    runs; otherwise the phase runs the jitted loop of :func:`with_pessimism`'s subclass. Set by
    ``set_step_settings()`` from the config and never saved: a model loaded elsewhere trains with
    SBX's minimum."""

    critic_target_pessimism: float = SBX_PESSIMISM
    """[0 to 1] The weight of the critics' minimum in the next value; the rest is their mean."""

    def train(self, gradient_steps: int, batch_size: int) -> None:
        """SBX's update phase, with this phase's critic-target pessimism."""
        if self.critic_target_pessimism == SBX_PESSIMISM:
            super().train(gradient_steps, batch_size)  # type: ignore[misc]
            return
        # SBX calls self._train(...); an instance attribute shadows the classmethod for this phase.
        self._train = with_pessimism(type(self), self.critic_target_pessimism)._train
        try:
            super().train(gradient_steps, batch_size)  # type: ignore[misc]
        finally:
            del self._train

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "critic_target_pessimism"]  # type: ignore[misc]
