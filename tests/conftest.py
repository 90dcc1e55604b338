"""Shared fixtures."""

import gc

import gymnasium as gym
import jax
import numpy as np
import pytest

import dasmr.envs  # noqa: F401  (registers DASMR-v0)
from dasmr.envs import DASMRGoalEnv, EnvConfig
from dasmr.sim import SceneConfig

FAR_OBSTACLE = EnvConfig(scene=SceneConfig(obstacle_xy_m=(3.5, -3.5)))
"""The paper's task with the obstacle moved out of the way, for driving tests."""


@pytest.fixture(autouse=True)
def _release_compiled_functions():
    """Drop JAX's compiled functions after each test. Every training compiles its own, about
    1,300 memory mappings a smoke run, and one pytest process trains dozens: past the kernel's
    vm.max_map_count (65,530) XLA's next compilation crashes with a segmentation fault (seen in
    session 33's clean-clone CI). Cleared, the process stays near 800 mappings."""
    yield
    gc.collect()
    jax.clear_caches()


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """A run directory trained with the smoke preset (once per test session)."""
    from dasmr.training.presets import smoke
    from dasmr.training.train import train

    run_dir = tmp_path_factory.mktemp("runs") / "smoke"
    result = train(smoke(), run_dir, progress=False)
    assert result.finished and result.steps == 600
    return run_dir


@pytest.fixture
def env():
    e = gym.make("DASMR-v0")
    yield e
    e.close()


@pytest.fixture
def open_field_env():
    e = DASMRGoalEnv(FAR_OBSTACLE)
    yield e
    e.close()


def action_for(env: DASMRGoalEnv, v: float, omega: float) -> np.ndarray:
    """Normalised action that commands (v [m/s], omega [rad/s])."""
    robot = env.config.robot
    return np.array([v / robot.max_speed_m_s, omega / robot.max_yaw_rate_rad_s], dtype=np.float32)
