"""Double-Ackermann kinematics of a symmetric four-wheel-steering robot (pure Python, no simulator).

The paper's equations (1)-(4) are written with the turning radius R = v / omega_c. This module uses
the path curvature kappa = 1 / R = omega_c / v instead, which is the same geometry without the
singularity of a straight line (R = infinity) and with the signs right in every quadrant:

* steering angle of the wheel at (x_i, y_i): phi_i = atan(kappa x_i / (1 - kappa y_i)); for the
  front-left wheel (L/2, W/2) this is eq. (1), atan((L/2) / (R - W/2));
* wheel spin: omega_i = v sqrt((1 - kappa y_i)^2 + (kappa x_i)^2) / r, which equals
  v R_i / (|R| r) (the sign-correct form of eq. (4), see rr100.md), so reversing spins the wheels
  backwards whatever the sign of omega_c.

Wheel order everywhere: front-left, front-right, rear-left, rear-right. Angles are positive
counter-clockwise (seen from above), wheel spin positive when rolling forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dasmr.robot.params import RobotParams

OMEGA_EPSILON_RAD_S = 1e-6
"""|omega_c| below this is driven as a straight line (the paper's "otherwise" case)."""
SPEED_EPSILON_M_S = 1e-9
"""|v| below this is a standstill: no curvature can be defined, the wheels are set straight."""

WHEEL_NAMES = ("front_left", "front_right", "rear_left", "rear_right")


@dataclass(frozen=True)
class SaturatedCommand:
    """A centre command after it was made feasible for the robot."""

    v_m_s: float
    """Longitudinal speed of the centre [m/s]."""
    omega_rad_s: float
    """Yaw rate of the centre [rad/s]."""
    curvature_1_m: float
    """Path curvature omega / v [1/m] (0 when straight or standing)."""
    steering_limited: bool
    """True when omega was reduced to keep every steering angle within its limit."""
    wheel_limited: bool
    """True when v and omega were scaled down together to keep every wheel within its speed limit."""


@dataclass(frozen=True)
class WheelCommands:
    """Per-wheel set-points, in WHEEL_NAMES order."""

    steering_rad: tuple[float, float, float, float]
    """Steering angle of each wheel [rad], positive counter-clockwise."""
    spin_rad_s: tuple[float, float, float, float]
    """Spin rate of each wheel [rad/s], positive rolling forward."""


@dataclass(frozen=True)
class BodyTwist:
    """Motion of the centre recovered from the wheels (forward kinematics)."""

    v_m_s: float
    """Longitudinal speed of the centre [m/s]."""
    omega_rad_s: float
    """Yaw rate of the centre [rad/s]."""
    curvature_1_m: float
    """Path curvature [1/m]."""
    icr_y_m: float
    """Lateral position of the ICR in the robot frame [m] (+inf or -inf when driving straight)."""


def wheel_positions(params: RobotParams) -> tuple[tuple[float, float], ...]:
    """(x, y) of each steering joint relative to the centre [m], in WHEEL_NAMES order."""
    half_l = 0.5 * params.wheelbase_m
    half_w = 0.5 * params.track_m
    return ((half_l, half_w), (half_l, -half_w), (-half_l, half_w), (-half_l, -half_w))


def _distance_factors(params: RobotParams, curvature: float) -> list[float]:
    """Each wheel's distance to the ICR divided by the centre's, |R_i / R|."""
    return [math.hypot(1.0 - curvature * y, curvature * x) for x, y in wheel_positions(params)]


def saturate(params: RobotParams, v_m_s: float, omega_rad_s: float) -> SaturatedCommand:
    """Reduce a centre command (v, omega_c) to the nearest one the robot can drive.

    Three limits, applied in this order:

    1. |v| <= v_max (wheels at their spin limit driving straight).
    2. Steering: |omega_c| <= |v| / R_min, i.e. |curvature| <= 1 / R_min, so the inner wheels stay
       within the steering limit and all four wheels share one ICR. ``v`` is kept and ``omega_c``
       is clipped: the robot cannot turn on the spot, so at standstill omega_c becomes 0.
    3. Wheel speed: on a curve the outer wheels spin faster than v / r; if one would exceed its
       limit, v and omega_c are scaled down by the same factor, which keeps the curvature.
    """
    if not (math.isfinite(v_m_s) and math.isfinite(omega_rad_s)):
        raise ValueError(f"command must be finite, got v={v_m_s}, omega={omega_rad_s}")
    v = max(-params.max_speed_m_s, min(params.max_speed_m_s, v_m_s))
    kappa_max = params.max_curvature_1_m
    steering_limited = False
    if abs(omega_rad_s) < OMEGA_EPSILON_RAD_S:
        kappa = 0.0
    elif abs(v) < SPEED_EPSILON_M_S:
        kappa = 0.0
        steering_limited = True
    else:
        kappa = omega_rad_s / v
        if abs(kappa) > kappa_max:
            kappa = math.copysign(kappa_max, kappa)
            steering_limited = True
    fastest = abs(v) * max(_distance_factors(params, kappa)) / params.wheel_radius_m
    wheel_limited = fastest > params.wheel_max_speed_rad_s * (1.0 + 1e-12)
    if wheel_limited:
        v *= params.wheel_max_speed_rad_s / fastest
    omega = kappa * v if kappa != 0.0 else 0.0
    return SaturatedCommand(v, omega, kappa, steering_limited, wheel_limited)


def inverse_kinematics(params: RobotParams, v_m_s: float, curvature_1_m: float) -> WheelCommands:
    """Steering angles and wheel spins that drive the centre at ``v`` along ``curvature``.

    The curvature must already be feasible (see :func:`saturate`); a curvature whose ICR falls
    between the wheels (|R| <= W/2) has no consistent steering and raises ValueError.
    """
    if abs(curvature_1_m) * 0.5 * params.track_m >= 1.0:
        raise ValueError(f"curvature {curvature_1_m} 1/m puts the ICR between the wheels; saturate() first")
    angles = []
    spins = []
    for x, y in wheel_positions(params):
        angles.append(math.atan(curvature_1_m * x / (1.0 - curvature_1_m * y)))
        factor = math.hypot(1.0 - curvature_1_m * y, curvature_1_m * x)
        spins.append(v_m_s * factor / params.wheel_radius_m)
    return WheelCommands(tuple(angles), tuple(spins))  # type: ignore[arg-type]


def wheel_commands(
    params: RobotParams, v_m_s: float, omega_rad_s: float
) -> tuple[SaturatedCommand, WheelCommands]:
    """Saturate a centre command and compute the per-wheel set-points of the result."""
    command = saturate(params, v_m_s, omega_rad_s)
    return command, inverse_kinematics(params, command.v_m_s, command.curvature_1_m)


def curvature_from_steering(params: RobotParams, steering_rad: tuple[float, ...]) -> float:
    """Mean path curvature implied by the steering angles of the four wheels [1/m].

    Inverts phi_i = atan(kappa x_i / (1 - kappa y_i)): kappa = tan(phi_i) / (x_i + y_i tan(phi_i)).
    """
    estimates = []
    for (x, y), phi in zip(wheel_positions(params), steering_rad, strict=True):
        t = math.tan(phi)
        estimates.append(t / (x + y * t))
    return sum(estimates) / len(estimates)


def forward_kinematics(
    params: RobotParams, steering_rad: tuple[float, ...], spin_rad_s: tuple[float, ...]
) -> BodyTwist:
    """Centre twist from measured steering angles and wheel spins (least-squares over wheels).

    The curvature is the mean of the four wheels' estimates; the speed is the mean over wheels of
    r omega_i / |R_i / R|, the speed each wheel implies for the centre.
    """
    kappa = curvature_from_steering(params, steering_rad)
    factors = _distance_factors(params, kappa)
    v = sum(params.wheel_radius_m * w / f for w, f in zip(spin_rad_s, factors, strict=True)) / len(factors)
    icr = 1.0 / kappa if kappa != 0.0 else math.inf
    return BodyTwist(v, kappa * v, kappa, icr)
