"""A PyBullet world holding one robot, the obstacle, a goal marker and the workspace boundary.

Each world owns its own physics client, so several worlds (several envs) in one process never
interfere. All PyBullet calls pass that client's id explicitly; the calls are made directly rather
than through ``bullet_client.BulletClient``, whose per-call wrapping costs several percent of a
control step.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pybullet as p

from dasmr.robot.kinematics import WHEEL_NAMES
from dasmr.robot.params import RobotParams
from dasmr.sim.scene import SceneConfig
from dasmr.sim.urdf import robot_urdf, steering_joint_name, wheel_joint_name

_BOUNDARY_WIDTH_M = 0.04
_RENDER_MARGIN_M = 0.3
_CAMERA_HEIGHT_M = 40.0
_SETTLE_STEPS = 60


@dataclass(frozen=True)
class RobotState:
    """What the simulator measures of the robot after a control step (world frame, SI units)."""

    x_m: float
    """Centre x [m]."""
    y_m: float
    """Centre y [m]."""
    yaw_rad: float
    """Heading, counter-clockwise from +x, in (-pi, pi] [rad]."""
    vx_m_s: float
    """Centre velocity, world x [m/s]."""
    vy_m_s: float
    """Centre velocity, world y [m/s]."""
    yaw_rate_rad_s: float
    """Yaw rate [rad/s]."""
    steering_rad: tuple[float, float, float, float]
    """Steering angles, in WHEEL_NAMES order."""
    steering_rate_rad_s: tuple[float, float, float, float]
    """Steering angle rates [rad/s]."""
    spin_rad_s: tuple[float, float, float, float]
    """Wheel spin rates, positive rolling forward."""
    obstacle_distance_m: float
    """Closest distance between any robot link and the obstacle (PyBullet closest points)."""


def ellipsoid_mesh(
    radius_m: float, half_height_m: float, segments: int = 24, rings: int = 12
) -> tuple[list[list[float]], list[int]]:
    """Vertices and triangle indices of an upright ellipsoid centred on the origin.

    Vertices lie on the surface; with 24 segments the polyhedron's faces sit at most
    radius * (1 - cos(pi / 24)) inside it (1.7 mm for the paper's 0.2 m obstacle). The collision
    shape is the convex hull of these vertices; fewer vertices keep the distance query fast.
    """
    vertices = [[0.0, 0.0, half_height_m]]
    for ring in range(1, rings):
        polar = math.pi * ring / rings
        for seg in range(segments):
            azimuth = 2.0 * math.pi * seg / segments
            vertices.append(
                [
                    radius_m * math.sin(polar) * math.cos(azimuth),
                    radius_m * math.sin(polar) * math.sin(azimuth),
                    half_height_m * math.cos(polar),
                ]
            )
    vertices.append([0.0, 0.0, -half_height_m])
    bottom = len(vertices) - 1
    indices: list[int] = []
    for seg in range(segments):
        nxt = (seg + 1) % segments
        indices += [0, 1 + seg, 1 + nxt]
        last = 1 + (rings - 2) * segments
        indices += [bottom, last + nxt, last + seg]
    for ring in range(rings - 2):
        for seg in range(segments):
            nxt = (seg + 1) % segments
            a, b = 1 + ring * segments + seg, 1 + ring * segments + nxt
            c, d = a + segments, b + segments
            indices += [a, c, b, b, c, d]
    return vertices, indices


class World:
    """The physics scene of one environment. ``reset`` restores a snapshot taken at start-up."""

    def __init__(
        self, robot: RobotParams, scene: SceneConfig, goal_radius_m: float, gui: bool = False
    ) -> None:
        self.robot_params = robot
        self.scene = scene
        self._cid = p.connect(p.GUI if gui else p.DIRECT)
        if self._cid < 0:
            raise RuntimeError("could not connect to PyBullet (a GUI may already be open)")
        cid = self._cid
        p.resetSimulation(physicsClientId=cid)
        p.setTimeStep(1.0 / scene.physics_hz, physicsClientId=cid)
        p.setGravity(0, 0, -scene.gravity_m_s2, physicsClientId=cid)
        self._ground = self._make_ground()
        self._robot = self._load_robot()
        self._obstacle = self._make_obstacle()
        self._goal_marker = self._make_goal_marker(goal_radius_m)
        self._make_boundary()
        joints = {
            p.getJointInfo(self._robot, j, physicsClientId=cid)[1].decode(): j
            for j in range(p.getNumJoints(self._robot, physicsClientId=cid))
        }
        self._steering_joints = [joints[steering_joint_name(w)] for w in WHEEL_NAMES]
        self._wheel_joints = [joints[wheel_joint_name(w)] for w in WHEEL_NAMES]
        self._all_joints = self._steering_joints + self._wheel_joints
        # Wheel spheres touch only the ground, knuckle cylinders everything but the ground.
        for steer_link, wheel_link in zip(self._steering_joints, self._wheel_joints, strict=True):
            p.setCollisionFilterPair(self._robot, self._ground, steer_link, -1, 0, physicsClientId=cid)
            p.setCollisionFilterPair(self._robot, self._obstacle, wheel_link, -1, 0, physicsClientId=cid)
        self._wheel_links = frozenset(self._wheel_joints)
        for j in self._wheel_joints:
            p.changeDynamics(
                self._robot,
                j,
                lateralFriction=robot.wheel_friction,
                rollingFriction=0.0,
                spinningFriction=0.0,
                physicsClientId=cid,
            )
        self._distance_cutoff_m = scene.clearance_range_m
        self._com_offset = p.getDynamicsInfo(self._robot, -1, physicsClientId=cid)[3]
        self._com_to_centre = [-c for c in self._com_offset]
        self._reset_pose(scene.start_xy_m, scene.start_yaw_rad)
        self._snapshot = p.saveState(physicsClientId=cid)

    # -- construction -----------------------------------------------------------------------
    def _make_ground(self) -> int:
        cid = self._cid
        half = self.scene.half_size_m + _RENDER_MARGIN_M
        collision = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        visual = p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=[half, half, 0.001],
            rgbaColor=[0.93, 0.93, 0.9, 1],
            visualFramePosition=[0, 0, -0.001],
            physicsClientId=cid,
        )
        body = p.createMultiBody(0, collision, visual, physicsClientId=cid)
        p.changeDynamics(body, -1, lateralFriction=self.scene.ground_friction, physicsClientId=cid)
        return body

    def _load_robot(self) -> int:
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as handle:
            handle.write(robot_urdf(self.robot_params))
            path = handle.name
        try:
            x, y = self.scene.start_xy_m
            return p.loadURDF(
                path,
                [x, y, self.robot_params.wheel_radius_m],
                flags=p.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=self._cid,
            )
        finally:
            os.unlink(path)

    def _make_obstacle(self) -> int:
        cid = self._cid
        vertices, indices = ellipsoid_mesh(self.scene.obstacle_radius_m, self.scene.obstacle_half_height_m)
        collision = p.createCollisionShape(p.GEOM_MESH, vertices=vertices, physicsClientId=cid)
        visual = p.createVisualShape(
            p.GEOM_MESH,
            vertices=vertices,
            indices=indices,
            rgbaColor=[0.15, 0.35, 0.9, 1],
            physicsClientId=cid,
        )
        x, y = self.scene.obstacle_xy_m
        return p.createMultiBody(
            0, collision, visual, [x, y, self.scene.obstacle_half_height_m], physicsClientId=cid
        )

    def _make_goal_marker(self, radius_m: float) -> int:
        visual = p.createVisualShape(
            p.GEOM_CYLINDER,
            radius=radius_m,
            length=0.01,
            rgbaColor=[0.9, 0.1, 0.1, 0.8],
            physicsClientId=self._cid,
        )
        return p.createMultiBody(0, -1, visual, [0, 0, -1], physicsClientId=self._cid)

    def _make_boundary(self) -> None:
        half = self.scene.half_size_m
        w = _BOUNDARY_WIDTH_M
        for (cx, cy), (hx, hy) in (
            ((0, half), (half + w, w)),
            ((0, -half), (half + w, w)),
            ((half, 0), (w, half + w)),
            ((-half, 0), (w, half + w)),
        ):
            visual = p.createVisualShape(
                p.GEOM_BOX,
                halfExtents=[hx, hy, 0.002],
                rgbaColor=[0.2, 0.2, 0.2, 1],
                physicsClientId=self._cid,
            )
            p.createMultiBody(0, -1, visual, [cx, cy, 0.002], physicsClientId=self._cid)

    def _reset_pose(self, xy: tuple[float, float], yaw: float) -> None:
        """Place the robot's centre at ``xy`` heading ``yaw``, wheels straight, then let it settle."""
        cid = self._cid
        orientation = p.getQuaternionFromEuler([0, 0, yaw])
        # PyBullet places the base by its centre of mass, which sits off the kinematic centre.
        com, _ = p.multiplyTransforms(
            [xy[0], xy[1], self.robot_params.wheel_radius_m],
            orientation,
            self._com_offset,
            [0, 0, 0, 1],
        )
        p.resetBasePositionAndOrientation(self._robot, com, orientation, physicsClientId=cid)
        p.resetBaseVelocity(self._robot, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        for j in self._all_joints:
            p.resetJointState(self._robot, j, 0.0, 0.0, physicsClientId=cid)
        self.command((0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))
        # Let the suspension-less robot sink into its contact equilibrium before anything starts.
        for _ in range(_SETTLE_STEPS):
            p.stepSimulation(physicsClientId=cid)

    # -- use --------------------------------------------------------------------------------
    def reset(self, pose: tuple[float, float, float] | None = None) -> None:
        """Put the world back to its start-up snapshot, optionally with the robot at ``pose``.

        Restoring a snapshot (rather than re-placing bodies) also restores the solver's contact
        cache, which makes every episode bit-identical to a fresh world's.
        """
        p.restoreState(self._snapshot, physicsClientId=self._cid)
        # Motor targets are not part of a snapshot: zero them (_reset_pose does it for a pose).
        if pose is None:
            self.command((0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))
        else:
            self._reset_pose((pose[0], pose[1]), pose[2])

    def command(self, steering_rad: tuple[float, ...], spin_rad_s: tuple[float, ...]) -> None:
        """Set the steering position targets and the wheel velocity targets (WHEEL_NAMES order)."""
        cid = self._cid
        params = self.robot_params
        for joint, angle in zip(self._steering_joints, steering_rad, strict=True):
            p.setJointMotorControl2(
                self._robot,
                joint,
                p.POSITION_CONTROL,
                targetPosition=angle,
                force=params.steering_max_torque_nm,
                maxVelocity=params.steering_max_speed_rad_s,
                physicsClientId=cid,
            )
        p.setJointMotorControlArray(
            self._robot,
            self._wheel_joints,
            p.VELOCITY_CONTROL,
            targetVelocities=spin_rad_s,
            forces=[params.wheel_max_torque_nm] * 4,
            physicsClientId=cid,
        )

    def step(self) -> None:
        """Advance the physics by one control step (``substeps`` physics steps)."""
        for _ in range(self.scene.substeps):
            p.stepSimulation(physicsClientId=self._cid)

    def state(self) -> RobotState:
        """Measure the robot after the last step."""
        cid = self._cid
        com, orientation = p.getBasePositionAndOrientation(self._robot, physicsClientId=cid)
        linear, angular = p.getBaseVelocity(self._robot, physicsClientId=cid)
        joints = p.getJointStates(self._robot, self._all_joints, physicsClientId=cid)
        # PyBullet reports the base's centre of mass; the robot's centre is the link origin.
        centre, _ = p.multiplyTransforms(com, orientation, self._com_to_centre, [0, 0, 0, 1])
        rx, ry, rz = centre[0] - com[0], centre[1] - com[1], centre[2] - com[2]
        wx, wy, wz = angular
        x, y, z, w = orientation
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return RobotState(
            x_m=centre[0],
            y_m=centre[1],
            yaw_rad=yaw,
            vx_m_s=linear[0] + wy * rz - wz * ry,
            vy_m_s=linear[1] + wz * rx - wx * rz,
            yaw_rate_rad_s=wz,
            steering_rad=tuple(s[0] for s in joints[:4]),  # type: ignore[arg-type]
            steering_rate_rad_s=tuple(s[1] for s in joints[:4]),  # type: ignore[arg-type]
            spin_rad_s=tuple(s[1] for s in joints[4:]),  # type: ignore[arg-type]
            obstacle_distance_m=self.obstacle_distance(),
        )

    def obstacle_distance(self) -> float:
        """Closest robot-obstacle distance [m] from PyBullet's closest-points query.

        Saturates at ``SceneConfig.clearance_range_m``: the query only looks that far, which keeps
        it cheap while the robot is away from the obstacle (the broad phase then rejects it).
        """
        points = p.getClosestPoints(
            self._robot, self._obstacle, self._distance_cutoff_m, physicsClientId=self._cid
        )
        # The query ignores collision filters: leave out the ground-contact spheres.
        distances = [pt[8] for pt in points if pt[3] not in self._wheel_links]
        return min(distances) if distances else self._distance_cutoff_m

    def set_goal_marker(self, xy: tuple[float, float]) -> None:
        """Move the (visual-only) goal marker."""
        p.resetBasePositionAndOrientation(
            self._goal_marker, [xy[0], xy[1], 0.005], [0, 0, 0, 1], physicsClientId=self._cid
        )

    def render(self, width_px: int = 480, height_px: int = 480) -> np.ndarray:
        """Top-down RGB image of the whole workspace, (height, width, 3) uint8.

        The camera looks straight down from far above with a narrow field of view, which is
        close to orthographic (the 0.8 m tall robot's top is magnified by 2 %); PyBullet's
        software renderer works headless.
        """
        half = self.scene.half_size_m + _RENDER_MARGIN_M
        height = _CAMERA_HEIGHT_M
        view = p.computeViewMatrix([0, 0, height], [0, 0, 0], [0, 1, 0], physicsClientId=self._cid)
        fov_deg = math.degrees(2.0 * math.atan(half / height))
        projection = p.computeProjectionMatrixFOV(
            fov_deg, width_px / height_px, height - 2.0, height + 1.0, physicsClientId=self._cid
        )
        _, _, rgba, _, _ = p.getCameraImage(
            width_px, height_px, view, projection, renderer=p.ER_TINY_RENDERER, physicsClientId=self._cid
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height_px, width_px, 4)[:, :, :3].copy()

    @property
    def robot_id(self) -> int:
        """PyBullet body id of the robot (for users who want to query PyBullet directly)."""
        return self._robot

    @property
    def client_id(self) -> int:
        """PyBullet physics client id of this world."""
        return self._cid

    def close(self) -> None:
        """Disconnect this world's physics client (idempotent)."""
        if self._cid >= 0:
            p.disconnect(physicsClientId=self._cid)
            self._cid = -1
