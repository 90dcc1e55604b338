"""The simulated robot follows its kinematics: circles and straight lines (issue 2's bars)."""

import math

import numpy as np
import pytest

from tests.conftest import action_for

SETTLE_S = 2.0
"""Time for the ramps (steering 1.1 s to full lock, wheels 0.5 s to full speed) to finish."""
MEASURE_S = 5.0


def drive(env, v, omega, seconds):
    env.reset(options={"goal": (2.0, 2.0)})
    a = action_for(env.unwrapped, v, omega)
    rows = []
    for _ in range(round(seconds * 40)):
        obs, *_ = env.step(a)
        o = obs["observation"]
        rows.append((o[0], o[1], o[4], o[11], o[12], o[13]))
    return np.array(rows, dtype=np.float64)


def fit_circle(x, y):
    a = np.c_[2 * x, 2 * y, np.ones_like(x)]
    cx, cy, c = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    return math.sqrt(c + cx**2 + cy**2)


@pytest.mark.parametrize(("v", "omega"), [(0.5, 0.5), (0.3, -0.4), (-0.4, 0.3), (-0.3, -0.35), (0.6, 0.2)])
def test_constant_command_drives_the_kinematic_circle(open_field_env, v, omega):
    rows = drive(open_field_env, v, omega, SETTLE_S + MEASURE_S)[round(SETTLE_S * 40) :]
    radius = fit_circle(rows[:, 0], rows[:, 1])
    speed = np.hypot(rows[:, 3], rows[:, 4]).mean()
    assert radius == pytest.approx(abs(v / omega), rel=0.05)
    assert speed == pytest.approx(abs(v), rel=0.05)
    assert rows[:, 5].mean() == pytest.approx(omega, rel=0.05)


@pytest.mark.parametrize("v", [0.66, -0.5])
def test_straight_line_drifts_less_than_2cm_over_3m(open_field_env, v):
    rows = drive(open_field_env, v, 0.0, 8.0)
    travelled = np.abs(rows[:, 0])
    assert travelled.max() >= 3.0
    upto = rows[: np.argmax(travelled >= 3.0) + 1]
    assert np.abs(upto[:, 1]).max() < 0.02
    assert np.abs(upto[:, 2]).max() < 0.01  # heading stays put too [rad]
