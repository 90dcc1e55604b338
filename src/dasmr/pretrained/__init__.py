"""Policies shipped inside the package: policy-only exports (``dasmr export``), no critics,
optimiser state or replay buffer.

``fast.npz`` is the deterministic actor of a ``fast``-preset run; its metadata names the run, its
training steps and seed, and the env config it was trained for. docs/results.md gives its scores.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

DEFAULT = "fast"
"""The policy ``--pretrained`` uses."""


def available() -> tuple[str, ...]:
    """Names of the shipped policies (file stems)."""
    folder = resources.files(__name__)
    return tuple(sorted(p.name.removesuffix(".npz") for p in folder.iterdir() if p.name.endswith(".npz")))


def pretrained_path(name: str = DEFAULT) -> Path:
    """Path of the shipped policy ``name``; a clear error lists the shipped ones."""
    path = Path(str(resources.files(__name__).joinpath(f"{name}.npz")))
    if not path.is_file():
        shipped = ", ".join(available()) or "none"
        raise FileNotFoundError(f"no pretrained policy {name!r} in the package (shipped: {shipped})")
    return path
