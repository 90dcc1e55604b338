import math

import numpy as np
import pytest

from dasmr.robot import RobotParams
from dasmr.robot.actuation import slew
from dasmr.robot.footprint import footprint_polygon, rectangle_circle_distance


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("wheel_radius_m", -0.2),
        ("track_m", 0.0),
        ("total_mass_kg", 10.0),
        ("steering_limit_rad", 2.0),
        ("wheel_max_speed_rad_s", math.nan),
        ("rear_axle_x_m", 0.5),
    ],
)
def test_invalid_params_fail_with_field_name(field, value):
    key = "front_axle_x_m" if field == "rear_axle_x_m" else field
    with pytest.raises(ValueError, match=key.split("_m")[0] if field != "total_mass_kg" else "total_mass"):
        RobotParams(**{field: value})


def test_footprint_covers_body_and_wheels():
    x_min, x_max, y_min, y_max = RobotParams().footprint_m
    assert x_max == pytest.approx(0.275 + 0.21)  # front wheel sticks out of the body box
    assert x_min == pytest.approx(-0.275 - 0.21)
    assert y_max == pytest.approx(0.3265) and y_min == pytest.approx(-0.3265)


def test_footprint_polygon_rotates():
    corners = footprint_polygon(RobotParams(), 1.0, 2.0, math.pi / 2)
    assert corners[:, 0].min() == pytest.approx(1.0 - 0.3265)
    assert corners[:, 1].max() == pytest.approx(2.0 + 0.485)


def test_rectangle_circle_distance():
    p = RobotParams()
    assert rectangle_circle_distance(p, (0, 0, 0), (0, 0.8), 0.2) == pytest.approx(0.8 - 0.2 - 0.3265)
    assert rectangle_circle_distance(p, (0, 0, math.pi / 2), (0, 0.8), 0.2) == pytest.approx(
        0.8 - 0.2 - 0.485
    )
    corner = np.hypot(1.0 - 0.485, 1.0 - 0.3265) - 0.1
    assert rectangle_circle_distance(p, (0, 0, 0), (1.0, 1.0), 0.1) == pytest.approx(corner)
    assert rectangle_circle_distance(p, (0, 0, 0), (0.0, 0.0), 0.1) < 0


def test_slew_moves_all_components_by_one_fraction():
    out = slew((0.0, 0.0, 0.0, 0.0), (1.0, 0.5, -1.0, 0.0), 0.1)
    assert out == pytest.approx((0.1, 0.05, -0.1, 0.0))
    assert slew((0.0,) * 4, (0.05, 0, 0, 0), 0.1) == (0.05, 0, 0, 0)
    with pytest.raises(ValueError):
        slew((0.0,) * 4, (0.0,) * 4, -1.0)
