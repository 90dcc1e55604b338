"""One recorded evaluation episode: everything the metrics and the figures need, as arrays."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class EpisodeRecord:
    """A rollout of one policy to one goal. Units: m, rad, m/s, rad/s; dt = 1 / 40 s."""

    goal: np.ndarray
    """Goal (x, y) [m]."""
    distance_threshold_m: float
    """d_th the episode was judged with [m]."""
    dt_s: float
    """Control period [s]."""
    max_steps: int
    """The episode's step limit."""
    x: np.ndarray
    """Centre x [m], (T+1,)."""
    y: np.ndarray
    """Centre y [m], (T+1,)."""
    yaw: np.ndarray
    """Heading [rad], (T+1,)."""
    speed: np.ndarray
    """Longitudinal speed of the centre [m/s], negative reversing, (T+1,)."""
    steering: np.ndarray
    """Steering angles of the four wheels (FL, FR, RL, RR) [rad], (T+1, 4)."""
    clearance: np.ndarray
    """Closest robot-obstacle distance [m] (saturates at the query range), (T+1,)."""
    distance: np.ndarray
    """Distance of the centre to the goal [m], (T+1,)."""
    action: np.ndarray
    """Normalised actions (v, omega) in [-1, 1], (T, 2)."""
    command_v: np.ndarray
    """Speed command after saturation [m/s], (T,)."""
    command_omega: np.ndarray
    """Yaw-rate command after saturation [rad/s], (T,)."""
    reward: np.ndarray
    """Env reward of each step, (T,)."""
    collision: np.ndarray
    """Collision flag of each step (clearance below the margin), (T,) bool."""
    out_of_bounds: np.ndarray
    """Out-of-workspace flag of each step, (T,) bool."""

    @property
    def steps(self) -> int:
        """Number of steps T."""
        return len(self.reward)

    @property
    def start(self) -> np.ndarray:
        """Centre (x, y) at the start [m]."""
        return np.array([self.x[0], self.y[0]])

    def save(self, path: Path) -> None:
        """Write the record as a compressed .npz file."""
        np.savez_compressed(path, **{f.name: np.asarray(getattr(self, f.name)) for f in fields(self)})

    @classmethod
    def load(cls, path: Path) -> EpisodeRecord:
        """Read a record written by :meth:`save`."""
        with np.load(path) as data:
            values = {f.name: data[f.name] for f in fields(cls)}
        for name in ("distance_threshold_m", "dt_s"):
            values[name] = float(values[name])
        values["max_steps"] = int(values["max_steps"])
        return cls(**values)
