"""Named flight states read by the guidance laws.

The guidance laws accept either a :class:`FlightState` or any ``Mapping[str, float]`` carrying
the keys in :data:`STATE_KEYS` (extra keys in a mapping are ignored, so an environment can pass a
richer dict). Each law reads only the keys it needs and raises a clear error naming a missing one.

Units and frames (SI, radians):

========================  =======  ==========================================================
key                       unit     meaning
========================  =======  ==========================================================
p, q, r                   rad/s    body-axis angular rates (x forward, y right wing, z down)
phi, theta, psi           rad      Euler angles (3-2-1); psi is the true heading
alpha, beta               rad      angle of attack, sideslip (positive: wind from the right)
vtas                      m/s      true airspeed
vcas                      m/s      calibrated airspeed
altitude                  m        altitude above mean sea level
vertical_speed            m/s      rate of climb, up positive
gamma                     rad      flight-path angle, climb positive
track                     rad      ground track (course over ground), same origin as psi
north, east               m        position in a local flat-earth frame (north, east)
ground_speed              m/s      horizontal speed over the ground
========================  =======  ==========================================================
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

from ftfc_gym._config import FromDict

STATE_KEYS: tuple[str, ...] = (
    "p",
    "q",
    "r",
    "phi",
    "theta",
    "psi",
    "alpha",
    "beta",
    "vtas",
    "vcas",
    "altitude",
    "vertical_speed",
    "gamma",
    "track",
    "north",
    "east",
    "ground_speed",
)


@dataclass(frozen=True)
class FlightState(FromDict):
    """A snapshot of the named states (see the module docstring for units and frames).

    Every field is optional (``None`` = not available); a guidance law that needs a missing
    field raises ``KeyError`` naming it.
    """

    p: float | None = None
    q: float | None = None
    r: float | None = None
    phi: float | None = None
    theta: float | None = None
    psi: float | None = None
    alpha: float | None = None
    beta: float | None = None
    vtas: float | None = None
    vcas: float | None = None
    altitude: float | None = None
    vertical_speed: float | None = None
    gamma: float | None = None
    track: float | None = None
    north: float | None = None
    east: float | None = None
    ground_speed: float | None = None

    def replace(self, **changes: float | None) -> FlightState:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """The available (non-``None``) fields as a plain dict."""
        return {k: float(v) for k, v in dataclasses.asdict(self).items() if v is not None}


StateLike = FlightState | Mapping[str, float]


def read(state: StateLike, key: str) -> float:
    """Read one named state as a finite float.

    Raises:
        KeyError: if ``key`` is not a known state name or the state does not carry it.
        ValueError: if the value is not finite.
    """
    if key not in STATE_KEYS:
        raise KeyError(f"unknown state name {key!r}; valid names: {list(STATE_KEYS)}")
    if isinstance(state, FlightState):
        value = getattr(state, key)
    elif isinstance(state, Mapping):
        value = state.get(key)
    else:
        raise TypeError(
            f"state must be a FlightState or a Mapping[str, float], got {type(state).__name__}"
        )
    if value is None:
        raise KeyError(
            f"state has no {key!r}; this guidance law needs it (valid names: {list(STATE_KEYS)})"
        )
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"state {key!r} is not finite: {value!r}")
    return value


def read_optional(state: StateLike, key: str, default: float) -> float:
    """Read one named state, returning ``default`` if the state does not carry it."""
    try:
        return read(state, key)
    except KeyError:
        if key not in STATE_KEYS:
            raise
        return default
