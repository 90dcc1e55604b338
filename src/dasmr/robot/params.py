"""Physical parameters of a double-Ackermann-steering mobile robot (defaults: the RR100).

Sources of the defaults are in ``shared/reference/rr100.md``: the paper fixes the total mass and
the outer dimensions, the public robot description fills in the rest. Everything here is plain
numbers; nothing depends on a simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dasmr.validation import require_positive


@dataclass(frozen=True)
class RobotParams:
    """Geometry, mass and actuator limits of a symmetric double-Ackermann robot.

    The robot's *centre* is the midpoint between the front and rear steering axles: with rear
    angles mirroring the front ones, the instantaneous centre of rotation (ICR) always lies on the
    lateral line through that point, which is what the paper's equations (1)-(4) assume.
    """

    front_axle_x_m: float = 0.30
    """Front steering joints' x in the chassis frame [m] (chassis frame: centre of the body box)."""
    rear_axle_x_m: float = -0.25
    """Rear steering joints' x in the chassis frame [m]; the wheelbase is front minus rear."""
    track_m: float = 0.558
    """Lateral distance between left and right steering joints (W in the paper) [m]."""
    wheel_radius_m: float = 0.21
    """Wheel radius (r in the paper) [m]."""
    wheel_width_m: float = 0.095
    """Wheel width [m]."""
    wheel_mass_kg: float = 3.0
    """Mass of one wheel [kg]; not in the description, chosen so the total stays the paper's."""
    steering_link_mass_kg: float = 5.0
    """Mass of one steering link (the knuckle between chassis and wheel) [kg]."""
    steering_link_size_m: tuple[float, float, float] = (0.02, 0.1, 0.02)
    """Box size of one steering link (x, y, z) [m]."""
    total_mass_kg: float = 100.0
    """Total robot mass [kg] (paper: about 100 kg); the chassis gets what the wheels leave."""
    body_length_m: float = 0.90
    """Overall length of the robot footprint [m]."""
    body_width_m: float = 0.65
    """Overall width of the robot footprint, wheels included [m]."""
    body_height_m: float = 0.80
    """Overall height of the robot [m]."""
    chassis_bottom_m: float = 0.30
    """Height of the underside of the chassis box above the ground [m] (ground clearance)."""
    steering_limit_rad: float = 0.57
    """Steering joint limit, symmetric [rad]."""
    steering_max_speed_rad_s: float = 3.14
    """Steering joint speed limit [rad/s]."""
    steering_max_torque_nm: float = 10.0
    """Steering joint effort limit [N m]."""
    steering_damping: float = 0.7
    """Steering joint viscous damping [N m s/rad]."""
    steering_command_rate_rad_s: float = math.pi / 6
    """Slew-rate limit on the steering-angle command [rad/s] (rr100.md's pi/6 rate limiter)."""
    wheel_max_speed_rad_s: float = math.pi
    """Wheel spin command limit [rad/s]; v_max = this times the wheel radius."""
    wheel_max_torque_nm: float = 20.0
    """Wheel motor force limit [N m]."""
    wheel_acceleration_rad_s2: float = 2 * math.pi
    """Slew-rate limit on the wheel spin command [rad/s^2]."""
    wheel_friction: float = 1.0
    """Lateral friction coefficient of the wheel-ground contact."""

    def __post_init__(self) -> None:
        require_positive(
            self,
            "track_m",
            "wheel_radius_m",
            "wheel_width_m",
            "wheel_mass_kg",
            "steering_link_mass_kg",
            "total_mass_kg",
            "body_length_m",
            "body_width_m",
            "body_height_m",
            "steering_limit_rad",
            "steering_max_speed_rad_s",
            "steering_max_torque_nm",
            "steering_command_rate_rad_s",
            "wheel_max_speed_rad_s",
            "wheel_max_torque_nm",
            "wheel_acceleration_rad_s2",
            "wheel_friction",
        )
        if self.wheelbase_m <= 0:
            raise ValueError(
                "RobotParams: front_axle_x_m must be greater than rear_axle_x_m "
                f"(got {self.front_axle_x_m} and {self.rear_axle_x_m})"
            )
        if self.steering_limit_rad >= math.pi / 2:
            raise ValueError("RobotParams.steering_limit_rad must be below pi/2")
        if self.chassis_bottom_m < 0 or self.chassis_bottom_m >= self.body_height_m:
            raise ValueError("RobotParams.chassis_bottom_m must lie in [0, body_height_m)")
        if self.chassis_mass_kg <= 0:
            raise ValueError(
                "RobotParams.total_mass_kg must exceed the four wheels and steering links "
                f"({4 * (self.wheel_mass_kg + self.steering_link_mass_kg)} kg)"
            )
        if any(not (s > 0) for s in self.steering_link_size_m):
            raise ValueError("RobotParams.steering_link_size_m must be three positive sizes")

    @property
    def wheelbase_m(self) -> float:
        """Distance between front and rear steering axles (L in the paper) [m]."""
        return self.front_axle_x_m - self.rear_axle_x_m

    @property
    def centre_x_in_chassis_m(self) -> float:
        """x of the kinematic centre (axle midpoint) in the chassis frame [m]."""
        return 0.5 * (self.front_axle_x_m + self.rear_axle_x_m)

    @property
    def chassis_mass_kg(self) -> float:
        """Mass left for the chassis body once wheels and steering links are counted [kg]."""
        return self.total_mass_kg - 4 * (self.wheel_mass_kg + self.steering_link_mass_kg)

    @property
    def max_speed_m_s(self) -> float:
        """Largest centre speed, reached driving straight with wheels at their limit [m/s]."""
        return self.wheel_max_speed_rad_s * self.wheel_radius_m

    @property
    def min_turning_radius_m(self) -> float:
        """Smallest turning radius of the centre, inner front wheel at the steering limit [m]."""
        return 0.5 * self.wheelbase_m / math.tan(self.steering_limit_rad) + 0.5 * self.track_m

    @property
    def max_curvature_1_m(self) -> float:
        """Largest path curvature of the centre, 1 / min_turning_radius_m [1/m]."""
        return 1.0 / self.min_turning_radius_m

    @property
    def max_yaw_rate_rad_s(self) -> float:
        """Largest yaw rate, reached at full speed on the tightest circle [rad/s]."""
        return self.max_speed_m_s / self.min_turning_radius_m

    @property
    def footprint_m(self) -> tuple[float, float, float, float]:
        """Bounding rectangle of chassis and wheels about the centre: (x_min, x_max, y_min, y_max) [m].

        The wheels of the RR100 stick out in front of the 0.90 m body box, so the footprint is the
        union of both; it is what the planner checks against obstacles and what the plots draw.
        """
        cx = self.centre_x_in_chassis_m
        half_l = 0.5 * self.wheelbase_m
        x_min = min(-0.5 * self.body_length_m - cx, -half_l - self.wheel_radius_m)
        x_max = max(0.5 * self.body_length_m - cx, half_l + self.wheel_radius_m)
        half_w = max(0.5 * self.body_width_m, 0.5 * (self.track_m + self.wheel_width_m))
        return (x_min, x_max, -half_w, half_w)
