"""Small shared helpers of the guidance package: angle wrapping, value checks, constants.

Private module: nothing here is part of the public API except through re-exports.
"""

from __future__ import annotations

import math

from ftfc_gym.units import G0  # noqa: F401  (re-exported for the guidance modules)

_DEG = math.pi / 180.0



def deg(value_deg: float) -> float:
    """Convert degrees to radians."""
    return value_deg * _DEG


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to the interval [-pi, pi) rad."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def clip(value: float, low: float, high: float) -> float:
    """Clip ``value`` to [low, high] (requires low <= high)."""
    return min(max(value, low), high)


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ValueError naming ``name`` if it is not finite."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ValueError naming ``name`` unless it is finite > 0."""
    value = check_finite(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return value


def check_nonnegative(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ValueError naming ``name`` unless finite >= 0."""
    value = check_finite(name, value)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return value
