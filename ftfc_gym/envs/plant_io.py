"""The env's hot-path I/O with the plant: the true state and effector positions read in one
sweep of bound JSBSim getters, the action effectors' commands written by bound setters.

The true state is :data:`~ftfc_gym.envs.layout.TRUTH_CHANNELS`. Its JSBSim property names come
from the plant's one table (:data:`~ftfc_gym.aircraft.plant.STATE_FIELDS`), except the channels
that table does not carry, read here (:data:`EXTRA_PROPERTIES`): ``nx`` is JSBSim's
``accelerations/Nx``, the body-x component of the specific force (non-gravitational force over
mass) at the c.g. over standard gravity, the quantity ``accelerations/Ny`` and ``Nz`` give for
the other axes (not ``accelerations/n-pilot-x-norm``, which is at the pilot's eye point);
``n1_k`` is ``propulsion/engine[k-1]/n1``, the fan speed N1 in percent, read as 0 once engine
``k`` has separated (the fault layer's truth says it is no longer attached: the sensor left with
the engine, while JSBSim's seized turbine only spools down). north and east are computed from
latitude and longitude in the episode's local frame
(:meth:`~ftfc_gym.aircraft.plant.Plant.geodetic_origin`); flap and gear are actual effector
positions.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence

import numpy as np

from ftfc_gym.aircraft.effectors import EFFECTORS, Effector
from ftfc_gym.aircraft.geometry import FT
from ftfc_gym.aircraft.plant import STATE_FIELDS, Plant
from ftfc_gym.envs.fault_timeline import FaultTimeline
from ftfc_gym.envs.layout import TRUTH_CHANNELS

__all__ = ["PlantIO"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_ENGINE_SUFFIX = ("", "[1]", "[2]", "[3]")
EXTRA_PROPERTIES: dict[str, tuple[str, float]] = {
    "nx": ("accelerations/Nx", 1.0),
    **{f"n1_{k + 1}": (f"propulsion/engine{s}/n1", 1.0) for k, s in enumerate(_ENGINE_SUFFIX)},
}
"""(JSBSim property, factor to SI) of the true-state channels the plant's table does not
carry."""
# two state channels are actual effector positions (consecutive): the mean flap angle, the gear
_POSITION_STATES = ("flap", "gear")
# north/east are computed from latitude and longitude (the scenario's own frame)
_GEODETIC = {"north": ("position/lat-geod-rad", 1.0), "east": ("position/long-gc-rad", 1.0)}
_PLANT_FIELDS = {name: (prop, scale) for name, prop, scale in STATE_FIELDS}
# (state channel, JSBSim property, factor to SI) of every true-state channel but flap and gear
_STATE_PROPS: tuple[tuple[str, str, float], ...] = tuple(
    (c, *(_GEODETIC.get(c) or EXTRA_PROPERTIES.get(c) or _PLANT_FIELDS[c]))
    for c in TRUTH_CHANNELS if c not in _POSITION_STATES)
_N_PROPS = len(_STATE_PROPS)
_I_FLAP = TRUTH_CHANNELS.index("flap")
assert TRUTH_CHANNELS[_I_FLAP:_I_FLAP + 2] == _POSITION_STATES
assert tuple(s[0] for s in _STATE_PROPS) == tuple(
    c for c in TRUTH_CHANNELS if c not in _POSITION_STATES)
_FLAP_IDX = [e.index for e in EFFECTORS if e.group == "flap"]
_GEAR_IDX = [e.index for e in EFFECTORS if e.group == "gear"]
assert len(_FLAP_IDX) == 2 and len(_GEAR_IDX) == 1
_I_PSI, _I_NORTH, _I_EAST = (TRUTH_CHANNELS.index(c) for c in ("psi", "north", "east"))
_I_N1 = TRUTH_CHANNELS.index("n1_1")
ENGINE_INDEX = [e.index for e in EFFECTORS if e.group == "engine"]
_ENGINE_IDX_ARR = np.array(ENGINE_INDEX, dtype=np.intp)


class PlantIO:
    """Bound getters and setters of one :class:`Plant` for the action ``effectors``.

    Action ``a_i`` in [-1, 1] commands effector ``i`` to ``mid_i + half_i * a_i`` (the middle
    and half the travel); effectors outside the action hold the positions given to
    :meth:`start`.

    Attributes:
        plant: the plant.
        state: the true state of the last :meth:`read` (``TRUTH_CHANNELS`` order, SI).
        positions: the actual positions of the action effectors of the last :meth:`read`.
    """

    def __init__(self, plant: Plant, effectors: Sequence[Effector]) -> None:
        self.plant = plant
        act_idx = [e.index for e in effectors]
        self._act_idx = act_idx
        self._act_idx_arr = np.array(act_idx, dtype=np.intp)
        lo = np.array([e.min_value for e in effectors])
        hi = np.array([e.max_value for e in effectors])
        self._mid, self._half = 0.5 * (hi + lo), 0.5 * (hi - lo)
        self._mid_list, self._half_list = self._mid.tolist(), self._half.tolist()
        self._full = np.zeros(len(EFFECTORS))
        # one read of every JSBSim value a step needs: the state channels, the flap and gear
        # positions, then the actual positions of the action effectors (raw JSBSim units)
        self._getters = (plant.property_getters([p for _, p, _ in _STATE_PROPS])
                         + plant.position_getters(_FLAP_IDX + _GEAR_IDX)
                         + plant.position_getters(list(act_idx)))
        # the separated engines (indices 0-3) of the fault truth last seen by :meth:`command`
        self._truth: object = None
        self._separated: list[int] = []
        self._scale_list = [s for _, _, s in _STATE_PROPS]
        self.set_cmd = plant.command_setters(list(act_idx))
        self.set_engine = plant.command_setters(ENGINE_INDEX)
        self._get_vg, self._get_track = plant.property_getters(
            ["velocities/vg-fps", "flight-path/psi-gt-rad"])
        self.run = plant.fdm.run
        self.geo = (0.0, 0.0, 1.0, 1.0, 0.0, 0.0)
        self.state: list[float] = [0.0] * len(TRUTH_CHANNELS)
        self.positions: list[float] = [0.0] * len(act_idx)

    def read(self) -> bool:
        """Read the state and the action effectors' positions; False if non-finite (the
        non-finite values are then replaced by 0)."""
        raw = [g() for g in self._getters]
        x = list(map(operator.mul, raw, self._scale_list))  # stops after the properties
        # the mean flap angle and the gear, in their place
        x[_I_FLAP:_I_FLAP] = (0.5 * (raw[_N_PROPS] + raw[_N_PROPS + 1]), raw[_N_PROPS + 2])
        for k in self._separated:  # no N1 sensor any more
            x[_I_N1 + k] = 0.0
        if x[_I_PSI] >= _PI:
            x[_I_PSI] -= _TWO_PI
        lat0, lon0, rm, rn, north0, east0 = self.geo
        x[_I_NORTH] = (x[_I_NORTH] - lat0) * rm + north0
        x[_I_EAST] = (x[_I_EAST] - lon0) * rn + east0
        finite = math.isfinite(sum(raw))
        if not finite:
            raw = [v if math.isfinite(v) else 0.0 for v in raw]
            x = [v if math.isfinite(v) else 0.0 for v in x]
        self.state = x
        self.positions = raw[_N_PROPS + 3:]
        return finite

    def ground_track(self) -> tuple[float, float]:
        """(ground speed m/s, ground track rad)."""
        return self._get_vg() * FT, self._get_track()

    def start(self, positions: np.ndarray, faults: FaultTimeline | None = None) -> list[float]:
        """Hold every effector at ``positions`` (``EFFECTORS`` order, e.g. the trim) unless
        commanded; return the normalised action of the action effectors that holds them.
        The engines that the truth of ``faults`` says have separated already (a damaged
        start) read N1 0 from the first :meth:`read` on."""
        self._full = positions.copy()
        if faults is not None:
            self._truth = truth = faults.truth
            self._separated = [k for k, on in enumerate(truth.engines_attached) if not on]
        return ((positions[self._act_idx] - self._mid) / self._half).tolist()

    def command(self, act: list[float], t: float, faults: FaultTimeline | None,
                throttle: float | None) -> None:
        """Command the action effectors to normalised ``act`` and, unless ``throttle`` is
        ``None``, every engine to ``throttle``, through the ``faults`` (at time ``t``, s)
        when there are any."""
        if faults is None:
            for set_cmd, m, h, v in zip(self.set_cmd, self._mid_list, self._half_list, act,
                                        strict=True):
                set_cmd(m + h * v)
            if throttle is not None:
                for set_cmd in self.set_engine:
                    set_cmd(throttle)
            return
        full = self._full
        # Python floats (the same IEEE-754 products and sums as numpy's), one numpy call
        full[self._act_idx_arr] = [m + h * v for m, h, v in zip(
            self._mid_list, self._half_list, act, strict=True)]
        if throttle is not None:
            full[_ENGINE_IDX_ARR] = throttle
        self.plant.set_commands(faults.apply(t, full))
        truth = faults.truth  # a new object at every change of the fault state
        if truth is not self._truth:
            self._truth = truth
            self._separated = [k for k, on in enumerate(truth.engines_attached) if not on]
