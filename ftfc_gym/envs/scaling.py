"""Observation scaling and action mapping for learners (pure numpy, no JSBSim, no torch).

The env's observation is a ``dict`` of SI values (rad, m/s, Pa, m, percent N1; N with
``privileged=True``; up to 1e5), and its action
zero is the middle of each effector's travel, not the trim. A network wants a flat vector of
order one and an action centred on the trim. :class:`ObservationActionTransform` does both, from
the documented observation layout (:mod:`ftfc_gym.envs.layout`) and a :class:`TransformConfig`:

* observation: every kept channel becomes ``clip((x - offset) / scale, -obs_clip, obs_clip)``,
  concatenated in layout order into one float32 vector. Offsets and scales are fixed and
  documented (:data:`CHANNEL_SCALING`, project defaults); channels not listed there map their
  layout bounds onto [-1, 1]. Channels with no meaning for an inner loop
  (:data:`DROPPED_CHANNELS`: heading, position, a duplicate altitude) are dropped. No running
  statistics, so nothing but this JSON needs saving with a trained model.
* action (``action_offset="trim"``): the network outputs ``u`` in [-1, 1] (one per effector,
  or with ``action_mixing="axes"`` one per axis, mapped to the effectors by
  :func:`axis_mixing`); the env receives ``clip(trim + action_scale * u, -1, 1)``, where
  ``trim`` is the observation's ``trim_action`` key (the episode's trim action, which the env
  publishes every step). With ``action_offset="previous"`` the offset is the observation's
  ``last_action`` key instead (the action of the step before): the network commands a change
  per control step, a surface rate, which the env integrates into the deflection command, as in
  Dally & van Kampen (2022). Nothing is remembered between steps (the previous action is in
  the observation), so a policy built on the transform is a pure function of the observation
  and works under any evaluation loop.

The public wrapper :class:`ftfc_gym.envs.wrappers.ScaledObservationAction` applies it to an env
(``gym.make(ID, scaled=True)`` does the same); a trained model stores :meth:`to_dict` so that
evaluation applies exactly what training applied.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ftfc_gym._config import FromDict
from ftfc_gym.envs.signal_scales import BODY_RATE_SCALE_RAD_S

__all__ = ["CHANNEL_SCALING", "DROPPED_CHANNELS", "TRANSFORM_VERSION", "ObservationActionTransform",
           "TransformConfig"]

TRANSFORM_VERSION = 2
"""Version of :meth:`ObservationActionTransform.to_dict` (2: one flat vector)."""

_D = math.pi / 180.0
#: (offset, scale) per observation channel (project defaults: a typical operating point and
#: a typical excursion of a transport aircraft in SI units, so scaled values are of order one).
#: ``ref/<c>`` and ``err/<c>`` use the scale of ``<c>`` with zero offset, except the tracking
#: errors, scaled by 1 deg/s (rates), 1 deg (pitch), 3 deg (bank) and 0.5 deg (sideslip) so that
#: the small errors that decide a tracking score are visible: at the attitudes' own scales a
#: 5 deg bank error was 0.17 of a unit, and attitude agents trained on it held their bank 5 deg
#: short of the reference (docs/rl-baselines.md). The references and states keep the coarse
#: scales, so larger errors stay visible through them where the error's channel is clipped.
#: Channels not listed (effector positions, actions, FDI report, throttle) map their layout
#: bounds onto [-1, 1].
CHANNEL_SCALING: Mapping[str, tuple[float, float]] = {
    **{c: (0.0, BODY_RATE_SCALE_RAD_S) for c in ("p", "q", "r")},        # rad/s
    "err/p": (0.0, 1 * _D), "err/q": (0.0, 1 * _D), "err/r": (0.0, 1 * _D),
    "err/theta": (0.0, 1 * _D), "err/phi": (0.0, 3 * _D), "err/beta": (0.0, 0.5 * _D),
    "phi": (0.0, 30 * _D), "theta": (0.0, 10 * _D), "alpha": (3 * _D, 5 * _D),  # rad
    "beta": (0.0, 3 * _D), "gamma": (0.0, 5 * _D), "alphadot": (0.0, 5 * _D),
    "vtas": (200.0, 50.0), "vcas": (150.0, 50.0),                           # m/s
    "mach": (0.6, 0.2), "qbar": (1.5e4, 1.0e4),                             # -, Pa
    "altitude": (5000.0, 3000.0),                                           # m
    "nz": (1.0, 0.5), "ny": (0.0, 0.1), "nx": (0.0, 0.1),                   # g
    "vertical_speed": (0.0, 10.0),                                          # m/s
    "thrust_1": (5.0e4, 5.0e4), "thrust_2": (5.0e4, 5.0e4),                 # N
    "thrust_3": (5.0e4, 5.0e4), "thrust_4": (5.0e4, 5.0e4),
    **{f"n1_{k}": (70.0, 20.0) for k in (1, 2, 3, 4)},                      # percent
    "target/altitude": (5000.0, 3000.0), "target/airspeed": (150.0, 50.0),
    "target/gamma": (0.0, 5 * _D),
    "glideslope_dev": (0.0, 1 * _D), "localiser_dev": (0.0, 1 * _D),        # rad
}

#: Channels the networks do not see (project default): absolute heading and position say
#: nothing about an inner-loop task and would not generalise; ``altitude_agl`` repeats
#: ``altitude`` away from the ground.
DROPPED_CHANNELS: frozenset[str] = frozenset(
    {"psi", "north", "east", "altitude_agl", "target/heading"})

_ACTION_OFFSETS = ("trim", "none", "previous")
_MIXINGS = ("none", "axes")
AXES: tuple[str, ...] = ("roll", "pitch", "yaw")
"""The network outputs of ``action_mixing="axes"``, in order."""
_AXIS_OF_GROUP = {"aileron": 0, "spoiler": 0, "elevator": 1, "stabiliser": 1, "rudder": 2}


def axis_mixing(effectors: Sequence[str], yaw_roll_gain: float = 0.0) -> np.ndarray:
    """The ``(n_effectors, 3)`` matrix from (roll, pitch, yaw) network outputs to effectors.

    Ailerons follow roll, with opposite signs on the two wings (``side``); the flight
    spoilers follow roll too, on the wing whose aileron goes trailing edge up (the 747's wheel
    drives both; a spoiler moves only up from its retracted trim, so the other wing's panels
    stay retracted at the clip of :meth:`ObservationActionTransform.env_action`); elevators and
    the stabiliser follow pitch (the stabiliser at its own, much lower, rate limit: it is the
    only pitch effector left when the elevators float); rudders follow yaw; every other
    effector (flaps, engines) gets zero and stays at its offset. Without ``yaw_roll_gain`` each
    row has at most one non-zero entry, of magnitude one, so an axis output of 1 moves each of
    its surfaces by ``action_scale`` of its half travel. ``yaw_roll_gain`` adds the roll
    output to the rudders' rows with that weight (:class:`TransformConfig`'s aileron-rudder
    interconnect).

    Raises:
        ValueError: an axis has no effector in ``effectors``.
    """
    from ftfc_gym.aircraft.effectors import effector

    m = np.zeros((len(effectors), len(AXES)))
    for i, name in enumerate(effectors):
        e = effector(name)
        axis = _AXIS_OF_GROUP.get(e.group)
        if axis is not None:
            # a positive roll output puts the right aileron trailing edge down and raises
            # the left wing's spoilers: both lower the left wing (sign measured in tests)
            m[i, axis] = {"aileron": float(e.side), "spoiler": -float(e.side)}.get(e.group, 1.0)
            if e.group == "rudder" and yaw_roll_gain:
                m[i, AXES.index("roll")] = yaw_roll_gain
    empty = [AXES[j] for j in range(len(AXES)) if not np.any(m[:, j])]
    if empty:
        raise ValueError(f"action_mixing='axes' needs effectors on every axis; none drive "
                         f"{empty} among {list(effectors)}")
    return m
_TRIM_KEY = "trim_action"
_PREVIOUS_KEY = "last_action"
_SIDESLIP_CHANNEL = "beta"


@dataclass(frozen=True)
class TransformConfig(FromDict):
    """How observations are scaled and network outputs mapped to env actions.

    Attributes:
        action_offset: ``"trim"``: env action = trim + ``action_scale`` * network output;
            ``"none"``: env action = ``action_scale`` * network output; ``"previous"``: env
            action = the previous step's action (the observation's ``last_action``, the
            trim at reset) + ``action_scale`` * network output, an incremental or rate action
            (``action_scale`` is then the largest change per control step: 0.04 of a half
            travel per 0.02-s step is 2 half travels per second, about the 747 surfaces' rate
            limits).
        action_scale: the network's authority, as a fraction of each effector's half travel
            (the env's normalised action units); in (0, 2].
        obs_clip: scaled observations are clipped to ``[-obs_clip, obs_clip]`` (> 0).
        action_mixing: ``"none"``: one network output per action effector; ``"axes"``: three
            outputs (roll, pitch, yaw), each driving its surfaces together (see
            :func:`axis_mixing`): the one-elevator, one-aileron, one-rudder action of the
            RL flight-control literature, which keeps every healthy surface of an axis
            moving when another is stuck.
        action_expo: curvature of the map from network output ``u`` to offset, in [0, 1):
            offset = ``action_scale * ((1 - action_expo) * u + action_expo * u**3)``, the
            "exponential" stick of radio-controlled flight. It keeps a fine resolution about
            trim (slope ``action_scale * (1 - action_expo)``) and still reaches
            ``action_scale`` at full output, so that a learner can hold a hard-over surface
            without a coarse action everywhere.
        yaw_sideslip_gain: a fixed sideslip feedback on the yaw axis, in the env's normalised
            action (half travels of each rudder) per rad of measured sideslip (the
            observation's ``state`` channel ``beta``): the rudders receive ``gain * beta`` on
            top of the network's yaw output, before the clip. 0 (the default) adds nothing.
            The sideslip-feedback "turn coordinator" of a conventional yaw stability
            augmentation system (e.g. Stevens, Lewis & Johnson, "Aircraft Control and
            Simulation", 3rd ed., 2016, on lateral-directional stability augmentation), meant
            to spare a learner the rudder-aileron coordination of a bank reversal (measured in
            docs/rl-baselines.md: -10 for the 747; it did not make an attitude agent better).
            Needs ``action_mixing="axes"``; still a pure function of the observation.
        yaw_roll_gain: an aileron-rudder interconnect in the axis mixing: the rudders also
            follow the roll output, ``gain`` times as far as the yaw output moves them (with
            rate actions, each rudder's deflection from its offset follows ``gain`` times the
            roll axis's, the fixed crossfeed with which an airliner's yaw channel meets the
            sideslip a roll brings; e.g. Stevens, Lewis & Johnson 2016, lateral-directional
            augmentation). 0 (the default) adds nothing; positive values coordinate a roll
            of the 747 (measured in docs/rl-baselines.md; at 1 it did not make an attitude
            agent better). Needs ``action_mixing="axes"``; a pure function of the network
            output.
        observation_channels: which observation channels the network sees: ``()`` (the
            default) every channel but :data:`DROPPED_CHANNELS`; otherwise selectors, each an
            observation key (``"err_attitude"``: every channel of that key) or one channel as
            ``"key:channel"`` (``"state:p"``). The vector keeps the layout's order whatever the
            selectors' order. A compact observation of tracking errors, body rates and surface
            positions is the one of Dally & van Kampen (2022); the full one also carries the
            FDI report, the trim and the air data. A selector that matches nothing in the
            layout raises when the transform is built.
    """

    action_offset: str = "trim"
    action_scale: float = 0.5
    obs_clip: float = 10.0
    action_mixing: str = "none"
    action_expo: float = 0.0
    yaw_sideslip_gain: float = 0.0
    observation_channels: Sequence[str] = ()  # stored as a tuple
    yaw_roll_gain: float = 0.0

    def __post_init__(self) -> None:
        sel = self.observation_channels
        if isinstance(sel, str) or not isinstance(sel, Sequence) or not all(
                isinstance(x, str) and x and x.count(":") <= 1 for x in sel):
            raise ValueError(f"observation_channels must be a sequence of observation keys or "
                             f"'key:channel' selectors (e.g. ['state:p', 'err_attitude']; empty: "
                             f"every channel), got {sel!r}")
        if len(set(sel)) != len(sel):
            raise ValueError(f"observation_channels has repeated selectors: {list(sel)}")
        object.__setattr__(self, "observation_channels", tuple(sel))
        if not isinstance(self.action_offset, str) or self.action_offset not in _ACTION_OFFSETS:
            raise ValueError(f"unknown action_offset {self.action_offset!r}; valid: "
                             f"{list(_ACTION_OFFSETS)}")
        if not isinstance(self.action_mixing, str) or self.action_mixing not in _MIXINGS:
            raise ValueError(f"unknown action_mixing {self.action_mixing!r}; valid: "
                             f"{list(_MIXINGS)}")
        expo = self.action_expo
        if (isinstance(expo, bool) or not isinstance(expo, int | float)
                or not 0.0 <= expo < 1.0):
            raise ValueError(f"action_expo must be a number in [0, 1), got {expo!r}")
        for name, value, bound, unit, what in (
                ("yaw_sideslip_gain", self.yaw_sideslip_gain, 100.0,
                 "normalised action per rad of sideslip", "it adds to the yaw axis"),
                ("yaw_roll_gain", self.yaw_roll_gain, 10.0,
                 "rudder travel per unit of the roll output",
                 "it mixes the roll axis into the rudders")):
            if (isinstance(value, bool) or not isinstance(value, int | float)
                    or not -bound <= value <= bound):  # NaN fails the comparison too
                raise ValueError(f"{name} must be a number in [{-bound:g}, {bound:g}] ({unit}), "
                                 f"got {value!r}")
            if value and self.action_mixing != "axes":
                raise ValueError(f"{name}={value!r} needs action_mixing='axes' ({what}), got "
                                 f"action_mixing={self.action_mixing!r}")
        for name, value, low, high in (("action_scale", self.action_scale, 0.0, 2.0),
                                       ("obs_clip", self.obs_clip, 0.0, 1e6)):
            if (isinstance(value, bool) or not isinstance(value, int | float)
                    or not low < value <= high):
                raise ValueError(f"{name} must be a number in ({low:g}, {high:g}], got "
                                 f"{value!r}")



def _selected(layout: Any, selectors: Sequence[str]) -> set[tuple[str, str]] | None:
    """The ``(key, channel)`` pairs ``selectors`` name in ``layout`` (None: no selection).

    Raises:
        ValueError: a selector names a key or channel the layout does not have.
    """
    if not selectors:
        return None
    keep: set[tuple[str, str]] = set()
    for sel in selectors:
        key, sep, channel = sel.partition(":")
        names = tuple(c for c in layout.keys.get(key, ()) if c not in DROPPED_CHANNELS)
        if not names:
            raise ValueError(f"observation_channels: no observation key {key!r} (in "
                             f"{sel!r}); valid keys: {list(layout.keys)}")
        if sep and channel not in names:
            raise ValueError(f"observation_channels: key {key!r} has no channel {channel!r}; "
                             f"valid: {list(names)}")
        keep.update((key, c) for c in names if not sep or c == channel)
    return keep


def _channel_scaling(channel: str, low: float, high: float) -> tuple[float, float]:
    if channel in CHANNEL_SCALING:
        return CHANNEL_SCALING[channel]
    head, sep, base = channel.partition("/")
    if sep and head in ("ref", "err") and base in CHANNEL_SCALING:
        return 0.0, CHANNEL_SCALING[base][1]
    half = 0.5 * (high - low)
    return 0.5 * (high + low), (half if half > 0.0 else 1.0)


class ObservationActionTransform:
    """The observation scaling and action mapping of a trained model (pure numpy).

    Built with :meth:`from_layout` for training and :meth:`from_dict` (the JSON stored with the
    model) for evaluation; :meth:`bind` resolves the stored channel names against an env's
    layout, so it works on any env that follows the documented observation layout. Works on
    single observations (1-D arrays per key) and batches (2-D, one row per env).

    Attributes:
        channels: the kept channels, as ``(key, channel)`` pairs in vector order.
        effectors: the action effectors, in action order.
        config: the :class:`TransformConfig`.
    """

    def __init__(self, channels: Sequence[tuple[str, str]], offsets: Sequence[float],
                 scales: Sequence[float], effectors: Sequence[str],
                 config: TransformConfig) -> None:
        self.channels = tuple((str(k), str(c)) for k, c in channels)
        self.offsets = np.asarray(offsets, dtype=np.float64)
        self.scales = np.asarray(scales, dtype=np.float64)
        n = len(self.channels)
        if self.offsets.shape != (n,) or self.scales.shape != (n,):
            raise ValueError(f"transform: {n} channels but offsets/scales of shapes "
                             f"{self.offsets.shape}/{self.scales.shape}")
        if not np.all(self.scales > 0.0):
            raise ValueError("transform: every scale must be > 0")
        self.effectors = tuple(effectors)
        self.config = config
        self._groups: list[tuple[str, np.ndarray]] | None = None
        self._inv = 1.0 / self.scales
        self._mix = (axis_mixing(self.effectors, float(config.yaw_roll_gain))
                     if config.action_mixing == "axes" else None)
        self._sideslip: tuple[str, int, np.ndarray] | None = None  # key, index, rudder column

    # -- construction and serialisation
    @classmethod
    def from_layout(cls, layout: Any, config: TransformConfig | None = None
                    ) -> ObservationActionTransform:
        """Scaling for every channel of ``layout`` (an
        :class:`~ftfc_gym.envs.layout.ObservationLayout`) except :data:`DROPPED_CHANNELS`;
        the action effectors are read from its ``last_action`` channels ``act/<name>``."""
        config = config or TransformConfig()
        for key in ("last_action", _TRIM_KEY):
            if key not in layout.keys:
                raise ValueError(f"the observation layout has no {key!r} key; it is needed "
                                 f"for the action effectors and the trim")
        keep = _selected(layout, config.observation_channels)
        channels, offsets, scales = [], [], []
        for key, names in layout.keys.items():
            for i, c in enumerate(names):
                if c in DROPPED_CHANNELS or (keep is not None and (key, c) not in keep):
                    continue
                off, sc = _channel_scaling(c, float(layout.low[key][i]),
                                           float(layout.high[key][i]))
                channels.append((key, c))
                offsets.append(off)
                scales.append(sc)
        effectors = [c.partition("/")[2] for c in layout.keys["last_action"]]
        return cls(channels, offsets, scales, effectors, config).bind(layout)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (what a trained model stores)."""
        return {"version": TRANSFORM_VERSION, "config": self.config.to_dict(),
                "effectors": list(self.effectors),
                "channels": [[k, c] for k, c in self.channels],
                "offset": self.offsets.tolist(), "scale": self.scales.tolist()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ObservationActionTransform:
        """Inverse of :meth:`to_dict`; unknown fields or another version raise."""
        valid = ("version", "config", "effectors", "channels", "offset", "scale")
        if not isinstance(data, Mapping):
            raise ValueError(f"a transform must be a mapping, got {type(data).__name__}")
        unknown = sorted(set(data) - set(valid))
        if unknown:
            raise ValueError(f"unknown transform field(s) {unknown}; valid fields: {list(valid)}")
        if data.get("version") != TRANSFORM_VERSION:
            raise ValueError(f"unsupported transform version {data.get('version')!r}; this "
                             f"ftfc-gym reads version {TRANSFORM_VERSION}")
        missing = [k for k in valid if k not in data]
        if missing:
            raise ValueError(f"transform lacks field(s) {missing}")
        return cls([tuple(p) for p in data["channels"]], data["offset"], data["scale"],
                   data["effectors"], TransformConfig.from_dict(data["config"]))

    def bind(self, layout: Any) -> ObservationActionTransform:
        """Resolve the channels against ``layout`` (``env.unwrapped.layout``); returns self.

        Raises:
            ValueError: the layout lacks channels the transform needs, or its action effectors
                differ (the model was trained on another env configuration).
        """
        missing = [f"{k}:{c}" for k, c in self.channels
                   if c not in tuple(layout.keys.get(k, ()))]
        if missing:
            from ftfc_gym.envs.layout import PRIVILEGED_CHANNELS

            hint = (" (thrust and alphadot are observed only with gym.make(..., "
                    "privileged=True))" if any(m.partition(":")[2] in PRIVILEGED_CHANNELS
                                               for m in missing) else "")
            raise ValueError(f"the model needs observation channels the env does not have: "
                             f"{missing[:6]}{' ...' if len(missing) > 6 else ''} "
                             f"({len(missing)} in all); train and evaluate with the same task, "
                             f"effector set, FDI mode and observation regime{hint} (env keys: "
                             f"{list(layout.keys)})")
        env_effectors = tuple(c.partition("/")[2] for c in layout.keys.get("last_action", ()))
        if env_effectors != self.effectors:
            raise ValueError(f"the model commands effectors {list(self.effectors)}, the env's "
                             f"action effectors are {list(env_effectors)}; use the same "
                             f"effectors= set as in training")
        groups: dict[str, list[int]] = {}
        for k, c in self.channels:
            groups.setdefault(k, []).append(tuple(layout.keys[k]).index(c))
        order = [k for k, _ in self.channels]
        if order != sorted(order, key=lambda k: list(groups).index(k)):
            raise ValueError("transform channels must be grouped by observation key")
        self._groups = [(k, np.asarray(idx, dtype=np.intp)) for k, idx in groups.items()]
        gain = float(self.config.yaw_sideslip_gain)
        if gain:
            try:
                key, index = layout.locate(_SIDESLIP_CHANNEL)
            except KeyError:
                raise ValueError(f"yaw_sideslip_gain needs the observation channel "
                                 f"state:{_SIDESLIP_CHANNEL}; env keys: "
                                 f"{list(layout.keys)}") from None
            assert self._mix is not None  # the config allows the gain only with "axes"
            self._sideslip = (key, index, gain * self._mix[:, AXES.index("yaw")])
        return self

    # -- spaces
    @property
    def size(self) -> int:
        """Length of the network's observation vector."""
        return len(self.channels)

    def observation_space(self) -> Any:
        """The network's observation space: ``Box(-obs_clip, obs_clip, (size,), float32)``."""
        from gymnasium import spaces

        clip = float(self.config.obs_clip)
        return spaces.Box(-clip, clip, shape=(self.size,), dtype=np.float32)

    @property
    def action_size(self) -> int:
        """Length of the network's action vector: the number of action effectors, or 3 for
        ``action_mixing="axes"``."""
        return len(self.effectors) if self._mix is None else len(AXES)

    def action_space(self) -> Any:
        """The network's action space: ``Box(-1, 1, (action_size,), float32)``."""
        from gymnasium import spaces

        return spaces.Box(-1.0, 1.0, shape=(self.action_size,), dtype=np.float32)

    # -- the maps
    def observation(self, obs: Mapping[str, Any]) -> np.ndarray:
        """Scale an env observation (one, or a batch with one row per env) for the network."""
        if self._groups is None:
            raise RuntimeError("bind(layout) the transform to the env's layout first")
        parts = [np.asarray(obs[k], dtype=np.float64)[..., idx] for k, idx in self._groups]
        x = np.concatenate(parts, axis=-1)
        clip = float(self.config.obs_clip)
        return np.clip((x - self.offsets) * self._inv, -clip, clip).astype(np.float32)

    def trim(self, obs: Mapping[str, Any]) -> np.ndarray:
        """The action offset: the observation's ``trim_action`` (zeros for
        ``action_offset="none"``, its ``last_action`` for ``"previous"``)."""
        offset = self.config.action_offset
        if offset == "previous":
            return np.asarray(obs[_PREVIOUS_KEY], dtype=np.float64)
        t = np.asarray(obs[_TRIM_KEY], dtype=np.float64)
        return np.zeros_like(t) if offset == "none" else t

    def env_action(self, network_action: Any, obs: Mapping[str, Any]) -> np.ndarray:
        """The env's normalised action for the network's output in [-1, 1], given the
        observation the network saw (its ``trim_action`` key is the offset)."""
        u = np.asarray(network_action, dtype=np.float64)
        if u.dtype.kind not in "fiu" or not np.all(np.isfinite(u)):
            raise ValueError(f"the network produced a non-finite action: {u}")
        u = np.clip(u, -1.0, 1.0)
        k = float(self.config.action_expo)
        if k:
            u = (1.0 - k) * u + k * u * u * u
        if self._mix is not None:
            u = u @ self._mix.T
        a = self.trim(obs) + float(self.config.action_scale) * u
        if self.config.yaw_sideslip_gain:
            if self._sideslip is None:
                raise RuntimeError("bind(layout) the transform to the env's layout first")
            key, index, column = self._sideslip
            beta = np.asarray(obs[key], dtype=np.float64)[..., index]
            a = a + beta[..., None] * column
        return np.clip(a, -1.0, 1.0).astype(np.float32)
