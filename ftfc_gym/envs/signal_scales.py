"""Typical sizes of the tracked signals, the one owner of the scales that make them of order one.

The observation transform (:data:`ftfc_gym.envs.scaling.CHANNEL_SCALING`) divides the body
rates by :data:`BODY_RATE_SCALE_RAD_S`; the tracking reward
(:data:`ftfc_gym.envs.rewards.DEFAULT_ERROR_SCALES`) maps a body-rate error of that size, and an
attitude or sideslip error of :data:`ATTITUDE_ERROR_SCALE_RAD`, to 1. Trained agents depend on
these values: changing one changes what a shipped agent sees and was rewarded for.
"""

from __future__ import annotations

import math

__all__ = ["ATTITUDE_ERROR_SCALE_RAD", "BODY_RATE_SCALE_RAD_S"]

BODY_RATE_SCALE_RAD_S: float = 5 * (math.pi / 180.0)
"""Typical body-rate (p, q, r) excursion of a transport aircraft, rad/s: 5 deg/s (project
default)."""

ATTITUDE_ERROR_SCALE_RAD: float = 5 * (math.pi / 180.0)
"""Attitude (phi, theta) and sideslip (beta) error counted as a typical one, rad: 5 deg
(project default)."""
