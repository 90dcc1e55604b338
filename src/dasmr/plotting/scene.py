"""Drawing the scene on matplotlib axes: workspace, obstacle, goal with its d_th circle, robot."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # headless: figures are written to files, never shown

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from dasmr.envs.config import EnvConfig
from dasmr.robot.footprint import footprint_polygon

OBSTACLE_COLOUR = "#2f5fd0"
GOAL_COLOUR = "#d62728"


def draw_scene(ax: Axes, config: EnvConfig, goal: np.ndarray | None = None, region: bool = True) -> None:
    """Workspace boundary, goal region, obstacle (radius + collision margin), goal and d_th."""
    scene = config.scene
    half = scene.half_size_m
    ax.add_patch(Rectangle((-half, -half), 2 * half, 2 * half, fill=False, lw=1.2, ec="0.2"))
    if region:
        (x0, x1), (y0, y1) = config.goal_x_range_m, config.goal_y_range_m
        ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                fill=True,
                fc="0.93",
                ec="0.7",
                lw=0.6,
                ls="--",
                zorder=0,
                label="goal region",
            )
        )
    ox, oy = scene.obstacle_xy_m
    ax.add_patch(Circle((ox, oy), scene.obstacle_radius_m, color=OBSTACLE_COLOUR, zorder=3, label="obstacle"))
    ax.add_patch(
        Circle(
            (ox, oy),
            scene.obstacle_radius_m + config.collision_margin_m,
            fill=False,
            ec=OBSTACLE_COLOUR,
            ls=":",
            lw=0.8,
            zorder=3,
        )
    )
    if goal is not None:
        ax.add_patch(
            Circle(tuple(goal), config.distance_threshold_m, fill=False, ec=GOAL_COLOUR, lw=1.0, zorder=4)
        )
        ax.plot(*goal, "o", color=GOAL_COLOUR, ms=4, zorder=5, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_robot(
    ax: Axes, config: EnvConfig, x: float, y: float, yaw: float, alpha: float = 0.35, colour: str = "0.3"
) -> None:
    """The footprint rectangle at a pose, with a tick marking its front."""
    corners = footprint_polygon(config.robot, x, y, yaw)
    ax.add_patch(Polygon(corners, closed=True, fill=False, ec=colour, lw=0.7, alpha=alpha, zorder=2))
    front = 0.5 * (corners[1] + corners[2])
    ax.plot([x, front[0]], [y, front[1]], color=colour, lw=0.7, alpha=alpha, zorder=2)


def view_around(ax: Axes, xs: np.ndarray, ys: np.ndarray, config: EnvConfig, pad_m: float = 0.6) -> None:
    """Zoom to the data plus the obstacle and goal region, within the workspace."""
    (x0, x1), (y0, y1) = config.goal_x_range_m, config.goal_y_range_m
    half = config.scene.half_size_m
    ax.set_xlim(max(-half, min(xs.min(), x0) - pad_m), min(half, max(xs.max(), x1) + pad_m))
    ax.set_ylim(max(-half, min(ys.min(), y0, 0.0) - pad_m), min(half, max(ys.max(), y1) + pad_m))


def save_figure(fig: Figure, out: Path) -> Path:
    """Write a figure (format from the suffix: .png, .svg, .pdf) at print resolution and close it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return out
