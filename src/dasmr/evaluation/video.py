"""Headless video of one episode: PyBullet's top-down render of every other control step."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from dasmr.envs.config import EnvConfig
from dasmr.envs.dasmr_env import DASMRGoalEnv
from dasmr.envs.goals import validate_goal
from dasmr.evaluation.rollout import EpisodeAware, Policy

FRAME_EVERY = 2
"""Render every second 40 Hz step: 20 frames per second of simulated time."""


def render_episode(
    policy: Policy, config: EnvConfig, goal: tuple[float, float], out: Path, size_px: int = 400
) -> tuple[Path, dict[str, object]]:
    """Drive one episode to ``goal`` and write it as .gif or .mp4 (by the suffix of ``out``)."""
    out = Path(out)
    if out.suffix not in (".gif", ".mp4"):
        raise ValueError(f"video file must end in .gif or .mp4, got {out.name}")
    goal = validate_goal(config, goal)
    env = DASMRGoalEnv(config, render_mode="rgb_array", render_size_px=size_px)
    try:
        obs, info = env.reset(options={"goal": goal})
        if isinstance(policy, EpisodeAware):
            policy.reset(env)
        frames = [env.render()]
        step = 0
        while True:
            action, _ = policy.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
            step += 1
            if step % FRAME_EVERY == 0 or terminated or truncated:
                frames.append(env.render())
            if terminated or truncated:
                break
    finally:
        env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    fps = config.scene.control_hz / FRAME_EVERY
    if out.suffix == ".gif":
        imageio.mimsave(out, frames, duration=1000.0 / fps, loop=0)
    else:
        try:
            imageio.mimsave(out, frames, fps=fps)
        except (ImportError, ValueError) as err:
            raise ValueError(f"writing mp4 needs imageio-ffmpeg ({err}); use a .gif name") from err
    summary = {"steps": step, "is_success": bool(info["is_success"]), "distance": info["distance"]}
    return out, summary
