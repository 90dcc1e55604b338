"""Fig. 3 of the paper, for recorded episodes: paths coloured by time, footprints, reversals,
and the distance to the goal over time (the temporary loss a maneuver needs, Fig. 1's point)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from dasmr.envs.config import EnvConfig
from dasmr.evaluation.episode import EpisodeRecord
from dasmr.evaluation.metrics import succeeded
from dasmr.plotting.scene import draw_robot, draw_scene, save_figure, view_around


def _path(ax, e: EpisodeRecord, cmap: str = "viridis", lw: float = 2.0):
    points = np.column_stack([e.x, e.y])
    segments = np.stack([points[:-1], points[1:]], axis=1)
    t = np.arange(len(segments)) * e.dt_s
    reverse = e.speed[1:] < -1e-3
    lines = LineCollection(segments, cmap=cmap, linewidths=lw, zorder=3)
    lines.set_array(t)
    # Reversing segments dashed: forward and reverse told apart at a glance.
    lines.set_linestyles(["--" if r else "-" for r in reverse])
    ax.add_collection(lines)
    return lines


def plot_episodes(
    episodes: Sequence[EpisodeRecord],
    config: EnvConfig,
    out: Path,
    footprint_every_s: float = 1.0,
    titles: Sequence[str] | None = None,
) -> Path:
    """One column per episode: top-down path (top) and distance to goal over time (bottom)."""
    n = len(episodes)
    if n == 0:
        raise ValueError("no episodes to plot")
    fig, axes = plt.subplots(
        2, n, figsize=(3.4 * n, 5.6), squeeze=False, gridspec_kw={"height_ratios": [3, 1.2]}
    )
    for i, e in enumerate(episodes):
        ax, dist_ax = axes[0, i], axes[1, i]
        draw_scene(ax, config, e.goal)
        lines = _path(ax, e)
        every = max(1, round(footprint_every_s / e.dt_s))
        for k in range(0, len(e.x), every):
            draw_robot(ax, config, e.x[k], e.y[k], e.yaw[k])
        draw_robot(ax, config, e.x[-1], e.y[-1], e.yaw[-1], alpha=0.9, colour="k")
        view_around(ax, e.x, e.y, config)
        status = "success" if succeeded(e) else "failure"
        ax.set_title(
            titles[i] if titles else f"goal ({e.goal[0]:.2f}, {e.goal[1]:.2f}): {status}", fontsize=8
        )
        t = np.arange(len(e.distance)) * e.dt_s
        dist_ax.plot(t, e.distance, color="k", lw=1.0)
        dist_ax.axhline(e.distance_threshold_m, color="#d62728", lw=0.8, ls="--", label="d_th")
        rising = np.diff(e.distance) > 0
        dist_ax.fill_between(
            t[1:],
            0,
            e.distance[1:],
            where=rising,
            color="#ff7f0e",
            alpha=0.3,
            step="pre",
            label="moving away",
        )
        dist_ax.set_xlabel("time [s]")
        dist_ax.set_ylabel("distance to goal [m]")
        dist_ax.legend(fontsize=6, loc="upper right")
    fig.colorbar(lines, ax=axes[0, :].tolist(), label="time [s]", shrink=0.8)
    fig.suptitle(
        f"solid: forward, dashed: reverse; grey boxes: footprint every {footprint_every_s:g} s", fontsize=8
    )
    return save_figure(fig, out)


def plot_overlay(episodes: Sequence[EpisodeRecord], config: EnvConfig, out: Path) -> Path:
    """Many paths in one panel, green for successes and red for failures, goals marked."""
    if not episodes:
        raise ValueError("no episodes to plot")
    fig, ax = plt.subplots(figsize=(6, 5))
    draw_scene(ax, config)
    for e in episodes:
        colour = "#2ca02c" if succeeded(e) else "#d62728"
        ax.plot(e.x, e.y, color=colour, lw=0.7, alpha=0.6)
        ax.plot(*e.goal, "x", color=colour, ms=4)
    wins = sum(succeeded(e) for e in episodes)
    ax.set_title(f"{len(episodes)} episodes, {wins} successes (green)", fontsize=9)
    view_around(ax, np.concatenate([e.x for e in episodes]), np.concatenate([e.y for e in episodes]), config)
    return save_figure(fig, out)
