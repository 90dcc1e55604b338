"""Checks shared by the config dataclasses (kept free of any simulator or RL import)."""

from __future__ import annotations

import math


def require_positive(config: object, *names: str) -> None:
    """Raise ValueError naming the first field of ``config`` that is not a positive finite number."""
    for name in names:
        value = getattr(config, name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{type(config).__name__}.{name} must be a number, got {value!r}")
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{type(config).__name__}.{name} must be a positive finite number, got {value}")
