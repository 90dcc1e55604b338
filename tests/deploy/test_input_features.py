"""Goal-frame input features (and the obstacle distances after them): their geometry, and networks
using them export exactly."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dasmr.deploy import input_features
from dasmr.deploy.export import export_policy
from dasmr.deploy.input_features import (
    FEATURE_COUNTS,
    N_FEATURES,
    GoalFrameLayout,
    append_features,
    goal_frame_features,
)
from dasmr.deploy.numpy_policy import NumpyPolicy
from dasmr.deploy.onnx_policy import OnnxPolicy, save_onnx
from dasmr.training.config import apply_overrides
from dasmr.training.loading import load_model
from dasmr.training.presets import smoke
from dasmr.training.train import build_model, make_env
from tests.deploy.test_export import random_observations

KEYS = ("achieved_goal", "desired_goal", "observation")
SIZES = (2, 2, 16)
LAYOUT = GoalFrameLayout.from_keys(KEYS, SIZES)


def flat_input(position, heading, goal, obstacle) -> np.ndarray:
    state = np.zeros(16, np.float32)
    state[0:2], state[4], state[14:16] = position, heading, obstacle
    return np.concatenate([position, goal, state]).astype(np.float32)[None, :]


def test_state_columns_are_the_envs():
    # The deployed policy must not import the env (PyBullet), so the columns are constants there.
    from dasmr.envs import OBSERVATION_LABELS

    assert OBSERVATION_LABELS[input_features._HEADING_INDEX] == "theta_c [rad]"
    assert OBSERVATION_LABELS[input_features._OBSTACLE_INDEX : input_features._OBSTACLE_INDEX + 2] == (
        "x_o [m]",
        "y_o [m]",
    )


def test_layout_follows_the_key_order():
    assert GoalFrameLayout(position=0, goal=2, heading=8, obstacle=18) == LAYOUT
    assert GoalFrameLayout.from_keys(KEYS[::-1], SIZES[::-1]) == GoalFrameLayout(18, 16, 4, 14)
    with pytest.raises(ValueError, match="desired_goal"):
        GoalFrameLayout.from_keys(("achieved_goal", "observation"), (2, 16))


@pytest.mark.parametrize(
    ("heading", "goal", "expected"),
    [
        (0.0, (2.0, 1.0), (1.0, 0.0)),  # heading +x, goal 1 m ahead
        (math.pi / 2, (1.0, 2.0), (1.0, 0.0)),  # heading +y, goal 1 m ahead
        (math.pi / 2, (0.0, 1.0), (0.0, 1.0)),  # heading +y, goal 1 m to the left
        (math.pi, (1.0, 0.5), (0.0, 0.5)),  # heading -x, goal 0.5 m to the left (south)
        (-math.pi / 2, (2.0, 1.0), (0.0, 1.0)),  # heading -y, goal to the left (east)
    ],
)
def test_goal_and_obstacle_in_the_robot_frame(heading, goal, expected):
    x = flat_input((1.0, 1.0), heading, goal, (1.0, 1.0 + 0.8))
    out = goal_frame_features(x, LAYOUT, np)
    assert out.shape == (1, 20 + N_FEATURES)
    assert np.array_equal(out[:, :20], x)  # the state itself is kept as it is
    cos, sin, ahead, left, distance, obstacle_ahead, obstacle_left = out[0, 20:]
    assert (cos, sin) == pytest.approx((math.cos(heading), math.sin(heading)), abs=1e-6)
    assert (ahead, left) == pytest.approx(expected, abs=1e-6)
    assert distance == pytest.approx(math.hypot(*expected), abs=1e-6)
    # The obstacle 0.8 m north of the robot: ahead when heading +y, on the right when heading +x.
    north = (math.sin(heading) * 0.8, math.cos(heading) * 0.8)
    assert (obstacle_ahead, obstacle_left) == pytest.approx(north, abs=1e-6)


def test_obstacle_distances_follow_the_goal_frame_features():
    # Robot at (1, 1), obstacle at (1, 1.8): 0.8 m apart; goal at (1.3, 2.2): 0.5 m from the obstacle.
    x = flat_input((1.0, 1.0), 0.3, (1.3, 2.2), (1.0, 1.8))
    out = append_features(x, LAYOUT, "goal_frame_obstacle", np)
    assert out.shape == (1, 20 + FEATURE_COUNTS["goal_frame_obstacle"]) == (1, 29)
    assert np.array_equal(out[:, : 20 + N_FEATURES], goal_frame_features(x, LAYOUT, np))
    assert out[0, 27:] == pytest.approx((0.8, 0.5), abs=1e-6)
    # The goal's distance to the obstacle does not depend on where the robot is or faces.
    moved = append_features(
        flat_input((-1.5, 0.2), 2.0, (1.3, 2.2), (1.0, 1.8)), LAYOUT, "goal_frame_obstacle", np
    )
    assert moved[0, 28] == pytest.approx(0.5, abs=1e-6)
    assert moved[0, 27] == pytest.approx(math.hypot(2.5, 1.6), abs=1e-6)
    with pytest.raises(ValueError, match="unknown input features 'polar'"):
        append_features(x, LAYOUT, "polar", np)


@pytest.mark.parametrize("name", sorted(FEATURE_COUNTS))
def test_numpy_and_jax_compute_the_same_features(name):
    obs = random_observations(1000, seed=3)
    x = np.concatenate([obs[k] for k in KEYS], axis=1)
    numpy_out = append_features(x, LAYOUT, name, np)
    jax_out = np.asarray(append_features(jnp.asarray(x), LAYOUT, name, jnp))
    assert numpy_out.shape == (1000, 20 + FEATURE_COUNTS[name])
    assert numpy_out.dtype == np.float32
    assert np.abs(numpy_out - jax_out).max() < 1e-5


def _perturbed_statistics(model, seed: int) -> None:
    """Give the actor's batch normalisation running statistics far from their initial 0 / 1,
    so that folding them into the export is exercised (SAC's actor has none)."""
    state = model.policy.actor_state
    stats = getattr(state, "batch_stats", None)
    if not stats:
        return
    keys = iter(jax.random.split(jax.random.PRNGKey(seed), 64))

    def perturb(path, leaf):
        name = path[-1].key
        if name == "mean":
            return jax.random.normal(next(keys), leaf.shape) * 3.0
        if name == "var":
            return jax.random.uniform(next(keys), leaf.shape, minval=0.2, maxval=5.0)
        return leaf

    model.policy.actor_state = state.replace(batch_stats=jax.tree_util.tree_map_with_path(perturb, stats))


@pytest.mark.parametrize(
    ("overrides", "features"),
    [
        ([], "goal_frame"),
        (["algo.algorithm=sac", "her.enabled=false", "env.reward_type=dense"], "goal_frame"),
        (["networks.obstacle_distance_features=true"], "goal_frame_obstacle"),
    ],
    ids=["crossq", "sac", "crossq-obstacle-distances"],
)
def test_goal_frame_networks_export_and_reload_exactly(tmp_path, overrides, features):
    config = apply_overrides(smoke(), ["networks.goal_frame_features=true", *overrides])
    inputs = 20 + FEATURE_COUNTS[features]
    model = build_model(config, make_env(config), tmp_path)
    _perturbed_statistics(model, seed=1)
    obs = random_observations(2000, seed=2)
    expected, _ = model.predict(obs, deterministic=True)

    policy = export_policy(model, {})
    assert policy.input_features == features
    assert policy.weights[0].shape[0] == inputs
    # Both critics read the augmented observation too (their first layer: the inputs + 2 actions).
    critic_inputs = {
        leaf.shape[-2] for leaf in jax.tree_util.tree_leaves(model.policy.qf_state.params) if leaf.ndim == 3
    }
    assert inputs + 2 in critic_inputs

    saved = policy.save(tmp_path / "p.npz")
    onnx_path = save_onnx(NumpyPolicy.load(saved), tmp_path / "p.onnx")
    for actions in (
        policy.predict(obs)[0],
        NumpyPolicy.load(saved).predict(obs)[0],
        OnnxPolicy(onnx_path).predict(obs)[0],
    ):
        assert np.abs(actions - expected).max() < 1e-5

    # A saved model (what checkpoints and best_model.zip are) comes back with the same networks.
    model.save(tmp_path / "model.zip")
    reloaded = load_model(tmp_path / "model.zip", config.algo.algorithm)
    assert reloaded.policy.actor.input_features == features
    assert np.abs(reloaded.predict(obs, deterministic=True)[0] - expected).max() < 1e-6


def test_an_export_with_unknown_features_is_refused():
    weights = (np.zeros((20, 4), np.float32), np.zeros((4, 2), np.float32))
    biases = (np.zeros(4, np.float32), np.zeros(2, np.float32))
    low, high = -np.ones(2, np.float32), np.ones(2, np.float32)
    with pytest.raises(ValueError, match="unknown input features"):
        NumpyPolicy(weights, biases, KEYS, SIZES, low, high, {}, input_features="polar")
    with pytest.raises(ValueError, match="first layer"):
        NumpyPolicy(weights, biases, KEYS, SIZES, low, high, {}, input_features="goal_frame")
