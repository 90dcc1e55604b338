"""URDF of a double-Ackermann robot generated from its parameters (no mesh download needed)."""

from __future__ import annotations

from dasmr.robot.kinematics import WHEEL_NAMES, wheel_positions
from dasmr.robot.params import RobotParams


def _box_inertia(mass: float, sx: float, sy: float, sz: float) -> str:
    ixx = mass * (sy**2 + sz**2) / 12
    iyy = mass * (sx**2 + sz**2) / 12
    izz = mass * (sx**2 + sy**2) / 12
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'


def _cylinder_inertia(mass: float, radius: float, length: float) -> str:
    # Axis along the cylinder's own z; the wheel link rotates it onto y.
    side = mass * (3 * radius**2 + length**2) / 12
    axial = 0.5 * mass * radius**2
    return f'<inertia ixx="{side:.6g}" ixy="0" ixz="0" iyy="{side:.6g}" iyz="0" izz="{axial:.6g}"/>'


def steering_joint_name(wheel: str) -> str:
    """Name of a wheel's steering joint in the generated URDF."""
    return f"{wheel}_steering_joint"


def wheel_joint_name(wheel: str) -> str:
    """Name of a wheel's spin joint in the generated URDF."""
    return f"{wheel}_wheel_joint"


def robot_urdf(params: RobotParams) -> str:
    """URDF text of the robot. The base link's origin is the kinematic centre at axle height.

    Links: the chassis box (base link), and for each wheel a steering knuckle (revolute about z,
    limited) carrying the wheel (continuous about y, so positive spin rolls forward). Each wheel
    has two collision shapes: a sphere on the spinning link that touches the ground, and the true
    cylinder on the knuckle that touches obstacles; :class:`dasmr.sim.world.World` filters each
    from the other's partner.
    """
    r = params.wheel_radius_m
    chassis_h = params.body_height_m - params.chassis_bottom_m
    chassis_z = params.chassis_bottom_m + 0.5 * chassis_h - r
    chassis_x = -params.centre_x_in_chassis_m
    size = (params.body_length_m, params.body_width_m, chassis_h)
    box = f'<box size="{size[0]} {size[1]} {size[2]}"/>'
    parts = [
        '<?xml version="1.0"?>',
        '<robot name="dasmr">',
        '<material name="body"><color rgba="0.85 0.55 0.1 1"/></material>',
        '<material name="tyre"><color rgba="0.1 0.1 0.1 1"/></material>',
        '<link name="base_link">',
        f'<inertial><origin xyz="{chassis_x} 0 {chassis_z}"/><mass value="{params.chassis_mass_kg}"/>'
        f"{_box_inertia(params.chassis_mass_kg, *size)}</inertial>",
        f'<visual><origin xyz="{chassis_x} 0 {chassis_z}"/><geometry>{box}</geometry>'
        '<material name="body"/></visual>',
        f'<collision><origin xyz="{chassis_x} 0 {chassis_z}"/><geometry>{box}</geometry></collision>',
        "</link>",
    ]
    knuckle = params.steering_link_size_m
    knuckle_box = f'<box size="{knuckle[0]} {knuckle[1]} {knuckle[2]}"/>'
    wheel_geom = f'<cylinder radius="{r}" length="{params.wheel_width_m}"/>'
    for name, (x, y) in zip(WHEEL_NAMES, wheel_positions(params), strict=True):
        parts += [
            f'<link name="{name}_steering_link">',
            f'<inertial><mass value="{params.steering_link_mass_kg}"/>'
            f"{_box_inertia(params.steering_link_mass_kg, *knuckle)}</inertial>",
            f"<visual><geometry>{knuckle_box}</geometry></visual>",
            # The wheel's true shape, for obstacle contact and clearance (it does not spin, but
            # a cylinder is the same shape at any spin angle); kept off the ground by a filter.
            f'<collision><origin rpy="1.5707963 0 0"/><geometry>{wheel_geom}</geometry></collision>',
            "</link>",
            f'<joint name="{steering_joint_name(name)}" type="revolute">',
            f'<parent link="base_link"/><child link="{name}_steering_link"/>',
            f'<origin xyz="{x} {y} 0"/><axis xyz="0 0 1"/>',
            f'<limit lower="{-params.steering_limit_rad}" upper="{params.steering_limit_rad}" '
            f'effort="{params.steering_max_torque_nm}" velocity="{params.steering_max_speed_rad_s}"/>',
            f'<dynamics damping="{params.steering_damping}"/>',
            "</joint>",
            f'<link name="{name}_wheel">',
            f'<inertial><origin rpy="1.5707963 0 0"/><mass value="{params.wheel_mass_kg}"/>'
            f"{_cylinder_inertia(params.wheel_mass_kg, r, params.wheel_width_m)}</inertial>",
            f'<visual><origin rpy="1.5707963 0 0"/><geometry>{wheel_geom}</geometry>'
            '<material name="tyre"/></visual>',
            # Ground contact through a sphere of the wheel's radius: one contact point under the
            # axle, where a cylinder's edge contacts make the robot yaw when driving straight.
            f'<collision><geometry><sphere radius="{r}"/></geometry></collision>',
            "</link>",
            f'<joint name="{wheel_joint_name(name)}" type="continuous">',
            f'<parent link="{name}_steering_link"/><child link="{name}_wheel"/>',
            '<origin xyz="0 0 0"/><axis xyz="0 1 0"/>',
            f'<limit effort="{params.wheel_max_torque_nm}" velocity="{params.wheel_max_speed_rad_s}"/>',
            "</joint>",
        ]
    parts.append("</robot>")
    return "\n".join(parts)
