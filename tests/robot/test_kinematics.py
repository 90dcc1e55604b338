"""Double-Ackermann kinematics against hand computation and the paper's equations (1)-(4)."""

import math

import numpy as np
import pytest

from dasmr.robot import RobotParams, forward_kinematics, inverse_kinematics, saturate, wheel_commands

P = RobotParams()
L, W, r = 0.55, 0.558, 0.21


def paper_equations(v: float, omega: float) -> tuple[float, float, float, float]:
    """Eq. (1)-(4) written with R, as in the paper, with the sign-correct wheel speeds of rr100.md."""
    if omega == 0:
        return 0.0, 0.0, v / r, v / r
    R = v / omega
    phi_l = math.atan((L / 2) / (R - W / 2))
    phi_r = math.atan((L / 2) / (R + W / 2))
    R_l = math.hypot(R - W / 2, L / 2)
    R_r = math.hypot(R + W / 2, L / 2)
    return phi_l, phi_r, v * R_l / (abs(R) * r), v * R_r / (abs(R) * r)


def test_robot_defaults_match_reference():
    assert P.wheelbase_m == pytest.approx(0.55)
    assert P.track_m == pytest.approx(0.558)
    assert P.max_speed_m_s == pytest.approx(math.pi * 0.21)
    assert P.min_turning_radius_m == pytest.approx(0.275 / math.tan(0.57) + 0.279)
    assert P.min_turning_radius_m == pytest.approx(0.708, abs=1e-3)
    assert P.max_yaw_rate_rad_s == pytest.approx(0.93, abs=0.01)
    assert P.chassis_mass_kg + 4 * (P.wheel_mass_kg + P.steering_link_mass_kg) == pytest.approx(100.0)


@pytest.mark.parametrize("v", [0.5, -0.5])
def test_straight_ahead_and_reverse(v):
    cmd, wheels = wheel_commands(P, v, 0.0)
    assert cmd.v_m_s == v and cmd.omega_rad_s == 0.0
    assert wheels.steering_rad == (0.0, 0.0, 0.0, 0.0)
    assert wheels.spin_rad_s == pytest.approx((v / r,) * 4)


def test_left_turn_forward_hand_computed():
    # v = 0.5 m/s, omega = 0.5 rad/s: R = 1 m, ICR on the left.
    _, wheels = wheel_commands(P, 0.5, 0.5)
    fl, fr, rl, rr = wheels.steering_rad
    assert fl == pytest.approx(math.atan(0.275 / 0.721))  # 0.36438 rad, inner wheel
    assert fr == pytest.approx(math.atan(0.275 / 1.279))  # 0.21179 rad, outer wheel
    assert fl == pytest.approx(0.364383, abs=1e-6)
    assert fr == pytest.approx(0.211787, abs=1e-6)
    assert (rl, rr) == pytest.approx((-fl, -fr))
    spin = wheels.spin_rad_s
    assert spin[0] == pytest.approx(0.5 * math.hypot(0.721, 0.275) / 0.21)  # 1.8373 rad/s
    assert spin[1] == pytest.approx(0.5 * math.hypot(1.279, 0.275) / 0.21)  # 3.1148 rad/s
    assert spin[0] == pytest.approx(1.837296, abs=1e-5)
    assert spin[2:] == pytest.approx(spin[:2])


@pytest.mark.parametrize(
    ("v", "omega"), [(0.5, 0.5), (0.5, -0.5), (-0.5, 0.5), (-0.5, -0.5), (0.3, 0.2), (-0.2, 0.25)]
)
def test_matches_paper_equations_in_every_quadrant(v, omega):
    phi_l, phi_r, w_l, w_r = paper_equations(v, omega)
    _, wheels = wheel_commands(P, v, omega)
    assert wheels.steering_rad[:2] == pytest.approx((phi_l, phi_r))
    assert wheels.spin_rad_s[:2] == pytest.approx((w_l, w_r))


def test_reverse_spins_wheels_backwards_whatever_omega():
    # The pitfall: the paper's omega_l = omega_c R_l / r would spin them forwards here.
    _, wheels = wheel_commands(P, -0.5, 0.5)
    assert all(s < 0 for s in wheels.spin_rad_s)
    # Reversing with omega > 0 puts the ICR on the right, like a forward right turn.
    _, forward_right = wheel_commands(P, 0.5, -0.5)
    assert wheels.steering_rad == pytest.approx(forward_right.steering_rad)


def test_right_turn_mirrors_left_turn():
    _, left = wheel_commands(P, 0.4, 0.3)
    _, right = wheel_commands(P, 0.4, -0.3)
    assert right.steering_rad[0] == pytest.approx(-left.steering_rad[1])
    assert right.steering_rad[1] == pytest.approx(-left.steering_rad[0])
    assert right.spin_rad_s[0] == pytest.approx(left.spin_rad_s[1])


def test_rear_mirrors_front_for_random_commands():
    rng = np.random.default_rng(0)
    for v, omega in rng.uniform(-1, 1, (200, 2)) * [0.66, 0.93]:
        _, wheels = wheel_commands(P, float(v), float(omega))
        fl, fr, rl, rr = wheels.steering_rad
        assert (rl, rr) == pytest.approx((-fl, -fr), abs=1e-12)
        assert max(abs(a) for a in wheels.steering_rad) <= P.steering_limit_rad + 1e-12
        assert max(abs(s) for s in wheels.spin_rad_s) <= P.wheel_max_speed_rad_s + 1e-9


def test_saturation_boundary():
    v = 0.4
    omega_edge = v / P.min_turning_radius_m
    at_edge, wheels = wheel_commands(P, v, omega_edge)
    assert not at_edge.steering_limited
    assert wheels.steering_rad[0] == pytest.approx(P.steering_limit_rad)
    beyond, wheels = wheel_commands(P, v, 1.5 * omega_edge)
    assert beyond.steering_limited
    assert beyond.v_m_s == v
    assert beyond.omega_rad_s == pytest.approx(omega_edge)
    assert wheels.steering_rad[0] == pytest.approx(P.steering_limit_rad)


def test_cannot_turn_on_the_spot():
    cmd = saturate(P, 0.0, 0.5)
    assert cmd.omega_rad_s == 0.0 and cmd.steering_limited


def test_wheel_speed_limit_scales_v_and_omega_together():
    cmd = saturate(P, 0.66, 0.9)
    assert cmd.wheel_limited
    assert cmd.v_m_s < 0.66
    assert cmd.omega_rad_s / cmd.v_m_s == pytest.approx(cmd.curvature_1_m)
    _, wheels = wheel_commands(P, 0.66, 0.9)
    assert max(abs(s) for s in wheels.spin_rad_s) == pytest.approx(P.wheel_max_speed_rad_s)


def test_speed_clipped_to_limit():
    assert saturate(P, 5.0, 0.0).v_m_s == pytest.approx(P.max_speed_m_s)
    assert saturate(P, -5.0, 0.0).v_m_s == pytest.approx(-P.max_speed_m_s)


def test_omega_near_zero_is_straight_and_continuous():
    tiny = saturate(P, 0.5, 1e-9)
    assert tiny.omega_rad_s == 0.0 and tiny.curvature_1_m == 0.0
    _, small = wheel_commands(P, 0.5, 1e-4)
    assert all(abs(a) < 1e-3 for a in small.steering_rad)
    assert small.spin_rad_s == pytest.approx((0.5 / r,) * 4, rel=1e-3)


def test_non_finite_command_raises():
    with pytest.raises(ValueError, match="finite"):
        saturate(P, math.nan, 0.0)


def test_inverse_rejects_icr_between_wheels():
    with pytest.raises(ValueError, match="saturate"):
        inverse_kinematics(P, 0.3, 1.0 / 0.2)


@pytest.mark.parametrize(("v", "omega"), [(0.5, 0.5), (-0.3, 0.2), (0.4, -0.5), (0.6, 0.0)])
def test_forward_kinematics_inverts_inverse(v, omega):
    cmd, wheels = wheel_commands(P, v, omega)
    twist = forward_kinematics(P, wheels.steering_rad, wheels.spin_rad_s)
    assert twist.v_m_s == pytest.approx(cmd.v_m_s)
    assert twist.omega_rad_s == pytest.approx(cmd.omega_rad_s, abs=1e-12)
    if omega != 0:
        assert twist.icr_y_m == pytest.approx(cmd.v_m_s / cmd.omega_rad_s)
    else:
        assert math.isinf(twist.icr_y_m)
