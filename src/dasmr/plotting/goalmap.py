"""Where a policy works: success and time to goal over a grid of goals (from saved episodes)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from dasmr.envs.config import EnvConfig
from dasmr.evaluation.episode import EpisodeRecord
from dasmr.evaluation.metrics import success_step
from dasmr.plotting.scene import draw_scene, save_figure


def plot_goalmap(episodes: Sequence[EpisodeRecord], config: EnvConfig, out: Path) -> Path:
    """Left: success (green) / failure (red) at each goal. Right: time to goal [s] of successes."""
    if not episodes:
        raise ValueError("no episodes to map")
    goals = np.array([e.goal for e in episodes])
    steps = [success_step(e) for e in episodes]
    ok = np.array([s is not None for s in steps])
    times = np.array([s * e.dt_s if s is not None else np.nan for s, e in zip(steps, episodes, strict=True)])
    fig, (ax_ok, ax_t) = plt.subplots(1, 2, figsize=(11, 4.2))
    spacing = _spacing(goals)
    for ax in (ax_ok, ax_t):
        draw_scene(ax, config, region=True)
    ax_ok.scatter(goals[ok, 0], goals[ok, 1], c="#2ca02c", marker="s", s=_marker(spacing), label="success")
    ax_ok.scatter(goals[~ok, 0], goals[~ok, 1], c="#d62728", marker="s", s=_marker(spacing), label="failure")
    ax_ok.set_title(f"success: {ok.sum()} / {len(ok)} goals", fontsize=9)
    ax_ok.legend(fontsize=7, loc="lower right", markerscale=0.3)
    sc = ax_t.scatter(goals[ok, 0], goals[ok, 1], c=times[ok], cmap="viridis", marker="s", s=_marker(spacing))
    ax_t.scatter(goals[~ok, 0], goals[~ok, 1], c="0.8", marker="s", s=_marker(spacing))
    fig.colorbar(sc, ax=ax_t, label="time to goal [s]")
    ax_t.set_title("time to goal (grey: failed)", fontsize=9)
    pad = 0.3
    for ax in (ax_ok, ax_t):
        ax.set_xlim(goals[:, 0].min() - pad, goals[:, 0].max() + pad)
        ax.set_ylim(min(goals[:, 1].min(), 0.0) - pad, goals[:, 1].max() + pad)
    return save_figure(fig, out)


def _spacing(goals: np.ndarray) -> float:
    xs = np.unique(np.round(goals[:, 0], 6))
    return float(np.min(np.diff(xs))) if len(xs) > 1 else 0.25


def _marker(spacing_m: float) -> float:
    return max(4.0, 900.0 * spacing_m**2)
