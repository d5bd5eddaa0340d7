"""Recorded flight trajectories: sampled time histories with named channels and events.

A :class:`Trajectory` is what the assessment works on. It knows nothing of Gymnasium, JSBSim or
controllers: it is a time vector, a set of named 1-D channels of the same length, a tuple of
time-stamped :class:`Event` records and free-form metadata.

Channel naming convention
-------------------------
The environments record these channels (SI units, angles in radians, body axes x forward,
y right, z down):

======================  ==========  =====================================================
channel                 unit        meaning
======================  ==========  =====================================================
``p``, ``q``, ``r``     rad/s       body roll, pitch and yaw rates
``phi``                 rad         bank angle (Euler roll), positive right wing down
``theta``               rad         pitch attitude (Euler pitch), positive nose up
``psi``                 rad         Euler yaw angle
``heading``             rad         heading (true), wrapped to [-pi, pi) or [0, 2 pi)
``alpha``, ``beta``     rad         angle of attack, angle of sideslip
``gamma``               rad         flight-path angle, positive climbing
``vtas``, ``vcas``      m/s         true and calibrated airspeed
``mach``                --          Mach number
``qbar``                Pa          dynamic pressure
``altitude``            m           pressure/geometric altitude above mean sea level
``altitude_agl``        m           (optional) height above ground level
``nz``                  g           normal load factor, positive up: 1 in level flight
``vertical_speed``      m/s         rate of climb, positive up
``glideslope_dev``      rad         (approach only) angular deviation from the glide path,
                                    positive above
``localiser_dev``       rad         (approach only) angular deviation from the localiser
                                    course, positive right of it
``ref/<state>``         as state    reference for a tracked state, e.g. ``ref/q``
``err/<state>``         as state    (optional) tracking error as the env computed it
``cmd/<effector>``      rad or 0-1  commanded effector position (rad for surfaces,
                                    0..1 for engines and gear)
``pos/<effector>``      rad or 0-1  actual effector position, same units
======================  ==========  =====================================================

A state is *tracked* when a ``ref/<state>`` channel exists. Effector names are those of the
aircraft's effector table (e.g. ``elevator_left_inboard``, ``engine_1``).

Events
------
Event kinds are listed in :data:`EVENT_KINDS`: ``fault_onset`` (a fault became active),
``fdi_report`` (the fault detection and isolation layer reported a fault), ``termination`` (the
episode ended because a termination condition fired: the aircraft did not survive),
``truncation`` (the episode was cut at its time limit: not a failure) and ``note``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ftfc_gym._config import check_keys

__all__ = [
    "CMD_PREFIX",
    "ERR_PREFIX",
    "EVENT_KINDS",
    "POS_PREFIX",
    "REF_PREFIX",
    "STATE_UNITS",
    "Event",
    "MissingChannelError",
    "Trajectory",
    "TrajectoryError",
]

REF_PREFIX = "ref/"
ERR_PREFIX = "err/"
CMD_PREFIX = "cmd/"
POS_PREFIX = "pos/"

#: Unit of each conventional state channel (see the module docstring).
STATE_UNITS: Mapping[str, str] = MappingProxyType(
    {
        "p": "rad/s", "q": "rad/s", "r": "rad/s",
        "phi": "rad", "theta": "rad", "psi": "rad", "heading": "rad",
        "alpha": "rad", "beta": "rad", "gamma": "rad",
        "vtas": "m/s", "vcas": "m/s", "mach": "-", "qbar": "Pa",
        "altitude": "m", "altitude_agl": "m", "nz": "g", "vertical_speed": "m/s",
        "glideslope_dev": "rad", "localiser_dev": "rad",
    }
)

#: Valid values of :attr:`Event.kind`.
EVENT_KINDS: tuple[str, ...] = ("fault_onset", "fdi_report", "termination", "truncation", "note")


class TrajectoryError(ValueError):
    """A trajectory (or its dictionary form) is malformed; the message names the culprit."""


class MissingChannelError(KeyError):
    """A requested channel does not exist; the message lists the available channels."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = tuple(sorted(available))
        super().__init__(
            f"no channel {name!r} in trajectory; available channels: {list(self.available)}"
        )

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0])


@dataclass(frozen=True)
class Event:
    """A time-stamped event in a trajectory.

    Attributes:
        time_s: time of the event (s, same clock as :attr:`Trajectory.time`).
        kind: one of :data:`EVENT_KINDS`.
        description: free text, e.g. ``"aileron_left_outboard stuck at 0.1 rad"``.
    """

    time_s: float
    kind: str
    description: str = ""

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise TrajectoryError(
                f"unknown event kind {self.kind!r}; valid kinds: {list(EVENT_KINDS)}"
            )
        t = float(self.time_s)
        if not math.isfinite(t):
            raise TrajectoryError(f"event {self.kind!r} has non-finite time {self.time_s!r}")
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "description", str(self.description))

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form ``{"time_s", "kind", "description"}``."""
        return {"time_s": self.time_s, "kind": self.kind, "description": self.description}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Event:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`TrajectoryError`."""
        check_keys(data, ("time_s", "kind", "description"), "event", TrajectoryError)
        if "time_s" not in data or "kind" not in data:
            raise TrajectoryError(f"event needs 'time_s' and 'kind'; got keys {sorted(data)}")
        return cls(float(data["time_s"]), str(data["kind"]), str(data.get("description", "")))


def _frozen_array(values: Any, what: str) -> np.ndarray:
    try:
        arr = np.array(values, dtype=float)  # copy: the trajectory owns its data
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f"{what} is not numeric: {exc}") from exc
    if arr.ndim != 1:
        raise TrajectoryError(f"{what} must be 1-D, got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats to plain JSON types (NaN -> None)."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        if value.ndim == 1 and value.dtype.kind in "biuf":
            # the same list the element-wise conversion below builds, without a Python call
            # per sample (a 2-minute trajectory has about 400,000 of them): tolist() already
            # gives Python bools, ints and floats; only non-finite floats need replacing
            out = value.tolist()
            if value.dtype.kind == "f" and not np.isfinite(value).all():
                out = [v if math.isfinite(v) else None for v in out]
            return out
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled time history with named channels (see the module docstring for names).

    The constructor copies all arrays into read-only float arrays and checks the structure:
    ``time`` 1-D, finite and strictly increasing with at least one sample; every channel 1-D
    with the same length as ``time``; events sorted by time. Non-finite channel *values* are
    allowed at construction (a diverged simulation may produce them) and are rejected by
    :meth:`validate`, which the assessment calls before computing anything.

    Attributes:
        time: sample times (s), strictly increasing.
        channels: channel name -> samples (units per the naming convention).
        events: time-ordered events.
        meta: free-form metadata (scenario name, seed, policy...), JSON-serialisable values.
    """

    time: np.ndarray
    channels: Mapping[str, np.ndarray]
    events: tuple[Event, ...] = ()
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        time = _frozen_array(self.time, "time")
        if time.size == 0:
            raise TrajectoryError("time must have at least one sample")
        if not np.all(np.isfinite(time)):
            raise TrajectoryError("time contains NaN or inf")
        if time.size > 1 and not np.all(np.diff(time) > 0.0):
            k = int(np.argmin(np.diff(time) > 0.0))
            raise TrajectoryError(
                f"time must be strictly increasing; time[{k}]={time[k]} >= time[{k + 1}]="
                f"{time[k + 1]}"
            )
        channels: dict[str, np.ndarray] = {}
        for name, values in dict(self.channels).items():
            if not isinstance(name, str) or not name:
                raise TrajectoryError(f"channel names must be non-empty strings, got {name!r}")
            arr = _frozen_array(values, f"channel {name!r}")
            if arr.shape != time.shape:
                raise TrajectoryError(
                    f"channel {name!r} has {arr.size} samples but time has {time.size}"
                )
            channels[name] = arr
        events = tuple(
            e if isinstance(e, Event) else Event.from_dict(e) for e in self.events
        )
        events = tuple(sorted(events, key=lambda e: e.time_s))
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "channels", MappingProxyType(channels))
        object.__setattr__(self, "events", events)
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    # ------------------------------------------------------------------ access
    @property
    def names(self) -> tuple[str, ...]:
        """Channel names, sorted."""
        return tuple(sorted(self.channels))

    def has(self, name: str) -> bool:
        """True if channel ``name`` exists."""
        return name in self.channels

    def channel(self, name: str) -> np.ndarray:
        """The samples of channel ``name`` (read-only).

        Raises:
            MissingChannelError: (a ``KeyError``) listing the available channels.
        """
        try:
            return self.channels[name]
        except KeyError:
            raise MissingChannelError(name, self.channels) from None

    def tracked_states(self) -> tuple[str, ...]:
        """States that have a reference channel ``ref/<state>`` and a measured channel."""
        out = []
        for name in self.names:
            if name.startswith(REF_PREFIX):
                state = name[len(REF_PREFIX):]
                if state in self.channels:
                    out.append(state)
        return tuple(out)

    def effectors(self, prefix: str = CMD_PREFIX) -> tuple[str, ...]:
        """Effector names recorded under ``prefix`` (``"cmd/"`` or ``"pos/"``), sorted."""
        if prefix not in (CMD_PREFIX, POS_PREFIX):
            raise ValueError(f"prefix must be {CMD_PREFIX!r} or {POS_PREFIX!r}, got {prefix!r}")
        return tuple(n[len(prefix):] for n in self.names if n.startswith(prefix))

    def events_of(self, kind: str) -> tuple[Event, ...]:
        """Events of one kind, time-ordered (``kind`` must be in :data:`EVENT_KINDS`)."""
        if kind not in EVENT_KINDS:
            raise ValueError(f"unknown event kind {kind!r}; valid kinds: {list(EVENT_KINDS)}")
        return tuple(e for e in self.events if e.kind == kind)

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time.size)

    @property
    def dt(self) -> float:
        """Nominal sample interval (s): the median of the time steps.

        Raises:
            TrajectoryError: if the trajectory has a single sample.
        """
        if self.time.size < 2:
            raise TrajectoryError("dt is undefined for a trajectory with a single sample")
        return float(np.median(np.diff(self.time)))

    @property
    def duration(self) -> float:
        """Recorded duration ``time[-1] - time[0]`` (s)."""
        return float(self.time[-1] - self.time[0])

    @property
    def survived(self) -> bool:
        """True if no ``termination`` event was recorded."""
        return not any(e.kind == "termination" for e in self.events)

    # ------------------------------------------------------------------ transforms
    def slice(self, t0: float, t1: float) -> Trajectory:
        """The samples with ``t0 <= time <= t1`` (s) and the events in the same window.

        Metadata is kept. Raises :class:`TrajectoryError` if ``t1 < t0`` or no sample lies in
        the window.
        """
        if not t1 >= t0:
            raise TrajectoryError(f"slice needs t0 <= t1, got t0={t0}, t1={t1}")
        mask = (self.time >= t0) & (self.time <= t1)
        if not np.any(mask):
            raise TrajectoryError(
                f"no samples in [{t0}, {t1}] s; trajectory spans "
                f"[{self.time[0]}, {self.time[-1]}] s"
            )
        return Trajectory(
            time=self.time[mask],
            channels={k: v[mask] for k, v in self.channels.items()},
            events=tuple(e for e in self.events if t0 <= e.time_s <= t1),
            meta=dict(self.meta),
        )

    def validate(self) -> Trajectory:
        """Check that every channel is finite and as long as ``time``; return ``self``.

        Raises:
            TrajectoryError: naming the first offending channel, the number of bad samples
                and the time of the first one.
        """
        for name in self.names:
            arr = self.channels[name]
            if arr.shape != self.time.shape:
                raise TrajectoryError(
                    f"channel {name!r} has {arr.size} samples but time has {self.time.size}"
                )
            bad = ~np.isfinite(arr)
            if np.any(bad):
                k = int(np.argmax(bad))
                raise TrajectoryError(
                    f"channel {name!r} has {int(bad.sum())} non-finite sample(s) (NaN or inf);"
                    f" first at index {k}, t={self.time[k]:.6g} s"
                )
        return self

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form; non-finite samples become ``None`` (JSON null)."""
        return {
            "time": _jsonable(self.time),
            "channels": {k: _jsonable(self.channels[k]) for k in self.names},
            "events": [e.to_dict() for e in self.events],
            "meta": _jsonable(dict(self.meta)),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Trajectory:
        """Inverse of :meth:`to_dict` (``None`` samples become NaN); unknown keys are errors."""
        check_keys(data, ("time", "channels", "events", "meta"), "trajectory", TrajectoryError)
        if "time" not in data or "channels" not in data:
            raise TrajectoryError(
                f"trajectory dict needs 'time' and 'channels'; got keys {sorted(data)}"
            )

        def arr(values: Any) -> np.ndarray:
            return np.array([np.nan if v is None else v for v in values], dtype=float)

        return cls(
            time=arr(data["time"]),
            channels={str(k): arr(v) for k, v in dict(data["channels"]).items()},
            events=tuple(Event.from_dict(e) for e in data.get("events", ())),
            meta=dict(data.get("meta", {})),
        )
