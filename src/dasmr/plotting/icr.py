"""Fig. 2 of the paper for any command: footprint, the four wheels at their steering angles, the
instantaneous centre of rotation and each wheel's radius to it, from the env's own kinematics."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from dasmr.plotting.scene import save_figure
from dasmr.robot.kinematics import WHEEL_NAMES, wheel_commands, wheel_positions
from dasmr.robot.params import RobotParams


def plot_icr(params: RobotParams, v_m_s: float, omega_rad_s: float, out: Path) -> Path:
    """Draw the robot commanded with (v, omega): wheels, ICR, radii, and the numbers."""
    command, wheels = wheel_commands(params, v_m_s, omega_rad_s)
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    x_min, x_max, y_min, y_max = params.footprint_m
    ax.add_patch(
        Polygon(
            [[x_min, y_min], [x_max, y_min], [x_max, y_max], [x_min, y_max]],
            closed=True,
            fill=True,
            fc="#f4d9a6",
            ec="0.3",
            lw=1.0,
        )
    )
    ax.annotate("", xy=(x_max + 0.25, 0), xytext=(x_max, 0), arrowprops={"arrowstyle": "->", "color": "0.3"})
    ax.plot(0, 0, "k+", ms=10)
    ax.text(0.02, -0.08, "centre", fontsize=7)
    r, w = params.wheel_radius_m, params.wheel_width_m
    kappa = command.curvature_1_m
    icr_y = 1.0 / kappa if kappa != 0 else None
    lines = [
        f"command in: v = {v_m_s:.3f} m/s, omega = {omega_rad_s:.3f} rad/s",
        f"saturated: v = {command.v_m_s:.3f} m/s, omega = {command.omega_rad_s:.3f} rad/s"
        + (" (steering limit)" if command.steering_limited else "")
        + (" (wheel speed limit)" if command.wheel_limited else ""),
    ]
    for name, (x, y), phi, spin in zip(
        WHEEL_NAMES, wheel_positions(params), wheels.steering_rad, wheels.spin_rad_s, strict=True
    ):
        c, s = math.cos(phi), math.sin(phi)
        box = np.array([[-r, -w / 2], [r, -w / 2], [r, w / 2], [-r, w / 2]])
        ax.add_patch(Polygon(box @ np.array([[c, s], [-s, c]]) + [x, y], closed=True, fc="0.15"))
        if icr_y is not None:
            ax.plot([x, 0], [y, icr_y], color="#1f77b4", lw=0.7, ls="--")
            radius = math.hypot(x, y - icr_y)
            lines.append(f"{name}: phi = {phi:+.3f} rad, spin = {spin:+.2f} rad/s, R_i = {radius:.3f} m")
        else:
            lines.append(f"{name}: phi = {phi:+.3f} rad, spin = {spin:+.2f} rad/s")
    if icr_y is not None:
        ax.plot(0, icr_y, "o", color="#d62728")
        ax.annotate(
            f"ICR (0, {icr_y:.3f}) m",
            (0, icr_y),
            textcoords="offset points",
            xytext=(6, 6),
            fontsize=8,
            color="#d62728",
        )
        ax.axhline(icr_y, color="#d62728", lw=0.4, alpha=0.4)
        lines.append(f"R = v / omega = {icr_y:.3f} m (R_min = {params.min_turning_radius_m:.3f} m)")
    else:
        lines.append("straight line: ICR at infinity")
    ax.set_aspect("equal")
    span = max(1.0, min(abs(icr_y) + 0.4, 4.0)) if icr_y is not None else 1.0
    ax.set_xlim(-max(1.0, span * 0.6), max(1.0, span * 0.6))
    lo, hi = (-0.8, 0.8) if icr_y is None else (min(-0.8, icr_y - 0.3), max(0.8, icr_y + 0.3))
    ax.set_ylim(lo, hi)
    ax.set_xlabel("x (robot frame) [m]")
    ax.set_ylabel("y (robot frame) [m]")
    ax.set_title("double-Ackermann steering (rear mirrors front)", fontsize=9)
    fig.text(0.02, -0.02, "\n".join(lines), fontsize=7, family="monospace", va="top")
    return save_figure(fig, out)
