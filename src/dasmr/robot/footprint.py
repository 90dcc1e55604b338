"""The robot's footprint rectangle placed at a pose (pure numpy)."""

from __future__ import annotations

import numpy as np

from dasmr.robot.params import RobotParams


def footprint_polygon(params: RobotParams, x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
    """Corners (4, 2) of the footprint of a robot whose centre is at (x, y) heading ``yaw``.

    Corners run counter-clockwise from rear-right, in world coordinates [m].
    """
    x_min, x_max, y_min, y_max = params.footprint_m
    local = np.array([[x_min, y_min], [x_max, y_min], [x_max, y_max], [x_min, y_max]])
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    rotation = np.array([[c, -s], [s, c]])
    return local @ rotation.T + np.array([x_m, y_m])


def rectangle_circle_distance(
    params: RobotParams,
    pose: tuple[float, float, float],
    circle_xy_m: tuple[float, float],
    radius_m: float,
) -> float:
    """Signed distance between the footprint at ``pose`` (x, y, yaw) and a circle [m].

    Negative when they overlap. Uses the signed distance function of a box.
    """
    x_min, x_max, y_min, y_max = params.footprint_m
    x, y, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = circle_xy_m[0] - x, circle_xy_m[1] - y
    # Circle centre in the robot frame, relative to the rectangle's own centre.
    lx = c * dx + s * dy - 0.5 * (x_min + x_max)
    ly = -s * dx + c * dy - 0.5 * (y_min + y_max)
    qx = abs(lx) - 0.5 * (x_max - x_min)
    qy = abs(ly) - 0.5 * (y_max - y_min)
    box_distance = float(np.hypot(max(qx, 0.0), max(qy, 0.0))) + min(max(qx, qy), 0.0)
    return box_distance - radius_m
