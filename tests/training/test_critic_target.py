"""The critic update with a TD target between the minimum and the mean of CrossQ's critics."""

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from sbx import CrossQ

from dasmr.training.algorithms import ExploringCrossQ, ScheduledCrossQ
from dasmr.training.critic_target import next_value, update_critic, with_pessimism

BATCH = 64


@pytest.fixture(scope="module")
def crossq_batch():
    """A small CrossQ (Pendulum: 3 observations, 1 action) a few hundred updates in, so its two
    critics disagree, and a batch of random transitions."""
    small = {"net_arch": [32, 32]}
    model = CrossQ("MlpPolicy", "Pendulum-v1", policy_kwargs=small, learning_starts=200, seed=3)
    model.learn(400)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(BATCH, 3)).astype(np.float32)
    batch = (
        obs,
        rng.uniform(-1, 1, size=(BATCH, 1)).astype(np.float32),
        obs + 0.1 * rng.normal(size=(BATCH, 3)).astype(np.float32),
        rng.normal(size=BATCH).astype(np.float32),
        (rng.uniform(size=BATCH) < 0.1).astype(np.float32),
        np.full(BATCH, 0.99, np.float32),
    )
    return model, batch


def _update(model, batch, update):
    p = model.policy
    return update(p.actor_state, p.qf_state, model.ent_coef_state, *batch, jax.random.PRNGKey(7))


def test_next_value_blends_minimum_and_mean():
    q = jnp.array([[[1.0], [-4.0]], [[3.0], [-2.0]]])  # two critics, two samples
    np.testing.assert_allclose(next_value(q, 1.0), [[1.0], [-4.0]])
    np.testing.assert_allclose(next_value(q, 0.0), [[2.0], [-3.0]])
    np.testing.assert_allclose(next_value(q, 0.5), [[1.5], [-3.5]])


def test_a_pessimism_of_one_is_sbx_update(crossq_batch):
    """The copy of SBX's critic update gives SBX's loss and new parameters at a pessimism of 1:
    it would fail if SBX's update changed under it."""
    model, batch = crossq_batch
    theirs_state, (theirs_loss, _), theirs_key = _update(model, batch, CrossQ.update_critic)
    ours = jax.jit(partial(update_critic, pessimism=1.0))
    ours_state, (ours_loss, _), ours_key = _update(model, batch, ours)
    assert float(ours_loss) == pytest.approx(float(theirs_loss), rel=1e-6)
    np.testing.assert_array_equal(ours_key, theirs_key)
    leaves = zip(jax.tree.leaves(ours_state.params), jax.tree.leaves(theirs_state.params), strict=True)
    for mine, sbx in leaves:
        np.testing.assert_allclose(mine, sbx, rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("pessimism", [0.0, 0.5])
def test_the_loss_bootstraps_from_the_blend(crossq_batch, pessimism):
    """The loss is the squared TD error against reward + discount * (blend - alpha * log pi),
    recomputed here from the critics' own joint forward pass with the update's random draws."""
    model, batch = crossq_batch
    obs, actions, next_obs, rewards, dones, discounts = batch
    p = model.policy
    _, (loss, alpha), _ = _update(model, batch, jax.jit(partial(update_critic, pessimism=pessimism)))

    _, noise_key, dropout_key = jax.random.split(jax.random.PRNGKey(7), 3)
    actor = p.actor_state
    dist = actor.apply_fn({"params": actor.params, "batch_stats": actor.batch_stats}, next_obs, train=False)
    next_actions = dist.sample(seed=noise_key)
    q, _ = p.qf_state.apply_fn(
        {"params": p.qf_state.params, "batch_stats": p.qf_state.batch_stats},
        np.concatenate([obs, next_obs]),
        jnp.concatenate([actions, next_actions]),
        rngs={"dropout": dropout_key},
        mutable=["batch_stats"],
        train=True,
    )
    q = np.asarray(q)[..., 0]  # (critics, 2 * batch)
    current, following = q[:, :BATCH], q[:, BATCH:]
    assert np.abs(following[0] - following[1]).mean() > 1e-3  # the critics disagree
    blend = pessimism * following.min(axis=0) + (1 - pessimism) * following.mean(axis=0)
    log_prob = np.asarray(dist.log_prob(next_actions))
    target = rewards + (1 - dones) * discounts * (blend - float(alpha) * log_prob)
    expected = 0.5 * ((target - current) ** 2).mean(axis=1).sum()
    assert float(loss) == pytest.approx(expected, rel=1e-4)
    _, (sbx_loss, _), _ = _update(model, batch, CrossQ.update_critic)
    assert abs(float(loss) - float(sbx_loss)) > 1e-4 * abs(float(sbx_loss))  # not the minimum's


def test_each_pessimism_gets_one_subclass_of_the_training_class():
    half = with_pessimism(ScheduledCrossQ, 0.5)
    assert issubclass(half, ScheduledCrossQ) and half.__name__ == "ScheduledCrossQ"
    assert with_pessimism(ScheduledCrossQ, 0.5) is half
    assert with_pessimism(ScheduledCrossQ, 0.0) is not half
    assert with_pessimism(ExploringCrossQ, 0.5) is not half
