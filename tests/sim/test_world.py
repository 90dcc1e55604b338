"""The PyBullet world: isolation between clients, clearance query, reset snapshot."""

import math

import numpy as np
import pytest

from dasmr.robot import RobotParams
from dasmr.robot.footprint import rectangle_circle_distance
from dasmr.sim import SceneConfig, World
from dasmr.sim.world import ellipsoid_mesh


@pytest.fixture
def world():
    w = World(RobotParams(), SceneConfig(), goal_radius_m=0.15)
    yield w
    w.close()


def drive(world, steps, spin=3.0):
    for _ in range(steps):
        world.command((0.0,) * 4, (spin,) * 4)
        world.step()
    return world.state()


def test_two_worlds_do_not_interfere(world):
    other = World(RobotParams(), SceneConfig(), goal_radius_m=0.15)
    try:
        alone = drive(world, 40)
        world.reset()
        for _ in range(40):  # interleave: one world drives, the other stands still
            world.command((0.0,) * 4, (3.0,) * 4)
            world.step()
            other.command((0.0,) * 4, (0.0,) * 4)
            other.step()
        assert world.state() == alone
        assert abs(other.state().x_m) < 1e-3
    finally:
        other.close()


def test_reset_restores_bit_identical_state(world):
    first = drive(world, 30)
    world.reset()
    assert world.state().x_m == pytest.approx(0.0, abs=1e-3)
    assert drive(world, 30) == first


def test_clearance_matches_geometry(world):
    scene = SceneConfig()
    # At the start the chassis side (0.325 m) faces the obstacle 0.8 m away.
    assert world.obstacle_distance() == pytest.approx(0.8 - 0.2 - 0.325, abs=3e-3)
    world.reset((0.0, 0.2, 0.0))
    assert world.obstacle_distance() == pytest.approx(0.6 - 0.2 - 0.325, abs=3e-3)
    world.reset((0.0, 0.26, 0.0))
    assert world.obstacle_distance() == pytest.approx(0.54 - 0.2 - 0.325, abs=3e-3)  # 15 mm
    world.reset((2.0, -2.0, 0.0))
    assert world.obstacle_distance() == scene.clearance_range_m  # out of query range
    # The planner's rectangle model agrees with PyBullet to within the mesh tolerance.
    for pose in [(0.5, 0.3, 0.4), (-0.4, 0.25, -0.3), (0.0, 0.1, math.pi / 2)]:
        world.reset(pose)
        model = rectangle_circle_distance(RobotParams(), pose, (0.0, 0.8), 0.2)
        if model < scene.clearance_range_m:
            assert world.obstacle_distance() >= model - 0.01


def test_ellipsoid_mesh_lies_on_the_surface():
    vertices, indices = ellipsoid_mesh(0.2, 0.5)
    v = np.array(vertices)
    assert np.allclose((v[:, 0] ** 2 + v[:, 1] ** 2) / 0.04 + v[:, 2] ** 2 / 0.25, 1.0)
    assert len(indices) % 3 == 0 and max(indices) == len(vertices) - 1


def test_render_is_a_top_down_image(world):
    world.set_goal_marker((1.0, 1.5))
    image = world.render(240, 240)
    assert image.shape == (240, 240, 3) and image.dtype == np.uint8
    red = (image[:, :, 0] > 150) & (image[:, :, 1] < 80) & (image[:, :, 2] < 80)
    blue = (image[:, :, 2] > 150) & (image[:, :, 0] < 100)
    assert red.sum() > 5 and blue.sum() > 5
    # The goal (x = 1 m) is right of the obstacle (x = 0): image x grows with world x.
    assert np.argwhere(red)[:, 1].mean() > np.argwhere(blue)[:, 1].mean()
