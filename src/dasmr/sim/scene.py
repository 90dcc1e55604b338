"""The simulated scene: workspace, obstacle, start pose and physics rates."""

from __future__ import annotations

from dataclasses import dataclass

from dasmr.validation import require_positive


@dataclass(frozen=True)
class SceneConfig:
    """Where the robot drives and how the physics is stepped (defaults: the paper's scene)."""

    workspace_size_m: float = 8.0
    """Side of the square workspace P, centred on the origin [m]."""
    obstacle_xy_m: tuple[float, float] = (0.0, 0.8)
    """Obstacle centre X_o in the plane [m]."""
    obstacle_radius_m: float = 0.2
    """Obstacle radius in the plane [m] (a sphere scaled into an upright ellipsoid)."""
    obstacle_half_height_m: float = 0.5
    """Obstacle half height [m]; its centre sits this high, so it is as tall as the robot."""
    start_xy_m: tuple[float, float] = (0.0, 0.0)
    """Robot centre at reset [m]."""
    start_yaw_rad: float = 0.0
    """Robot heading at reset [rad] (0: facing +x)."""
    ground_friction: float = 1.0
    """Lateral friction coefficient of the ground plane."""
    physics_hz: int = 240
    """Physics steps per second [Hz]."""
    substeps: int = 6
    """Physics steps per control step; control runs at physics_hz / substeps (40 Hz)."""
    gravity_m_s2: float = 9.81
    """Gravitational acceleration [m/s^2]."""
    clearance_range_m: float = 0.5
    """How far the robot-obstacle distance query looks [m]; farther clearances read as this."""

    def __post_init__(self) -> None:
        require_positive(
            self,
            "workspace_size_m",
            "obstacle_radius_m",
            "obstacle_half_height_m",
            "ground_friction",
            "gravity_m_s2",
            "clearance_range_m",
        )
        if self.physics_hz <= 0 or self.substeps <= 0:
            raise ValueError("SceneConfig.physics_hz and substeps must be positive integers")
        half = 0.5 * self.workspace_size_m
        if not all(abs(c) < half for c in self.start_xy_m):
            raise ValueError(f"SceneConfig.start_xy_m {self.start_xy_m} lies outside the workspace")

    @property
    def control_hz(self) -> float:
        """Control (action) rate [Hz]."""
        return self.physics_hz / self.substeps

    @property
    def control_dt_s(self) -> float:
        """Duration of one control step [s]."""
        return self.substeps / self.physics_hz

    @property
    def half_size_m(self) -> float:
        """Half the workspace side: P is |x| <= half and |y| <= half [m]."""
        return 0.5 * self.workspace_size_m

    def in_workspace(self, x_m: float, y_m: float) -> bool:
        """True when the point lies inside (or on the edge of) the workspace P."""
        return abs(x_m) <= self.half_size_m and abs(y_m) <= self.half_size_m
