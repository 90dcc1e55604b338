"""Rate limiting of actuator commands (pure Python, no simulator).

The real RR100 drivers ramp their set-points; so does the simulated one. The ramp moves the whole
vector of four set-points (four steering angles, or four wheel spins) along a straight line
towards the target, by one common fraction per control step. Scaling the change of all wheels
together, rather than clipping each wheel on its own, keeps their ratios, so during a ramp the
wheels still agree on one instantaneous centre of rotation to first order.
"""

from __future__ import annotations

Vector4 = tuple[float, float, float, float]


def slew(previous: Vector4, target: Vector4, max_change: float) -> Vector4:
    """Move ``previous`` towards ``target`` so no component changes by more than ``max_change``."""
    if max_change < 0:
        raise ValueError(f"max_change must be non-negative, got {max_change}")
    deltas = [t - p for p, t in zip(previous, target, strict=True)]
    largest = max(abs(d) for d in deltas)
    if largest <= max_change:
        return target
    fraction = max_change / largest
    return tuple(p + fraction * d for p, d in zip(previous, deltas, strict=True))  # type: ignore[return-value]
