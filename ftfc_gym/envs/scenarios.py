"""Scenarios: a flight condition, a fault schedule, a reference (or manoeuvre) and a task.

A :class:`Scenario` is a frozen description of one flight; a :class:`ScenarioDistribution`
samples scenarios (fault type, severity, onset, flight condition, reference) from a numpy
Generator, so an env given one draws a new flight at every reset from ``self.np_random``.
:data:`SCENARIO_NAMES` lists the catalogue; :func:`get_scenario` builds an entry by name.

Conventions: the attitude task's pitch reference is an *increment on the trim pitch attitude*
(the episode starts in trim); roll and sideslip references are absolute. Fault onsets are
seconds from the episode start. All numbers in the catalogue are project defaults unless a
comment cites a source.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ftfc_gym._config import FromDict, choice, strict_from_dict
from ftfc_gym.aircraft.conditions import CONDITIONS, FlightCondition, get_condition
from ftfc_gym.aircraft.geometry import FT
from ftfc_gym.aircraft.uncertainty import resolve_uncertainty
from ftfc_gym.envs.disturbances import Disturbances, SensorNoise, resolve_disturbances
from ftfc_gym.envs.layout import TASKS
from ftfc_gym.guidance import (
    AltitudeChange,
    Approach,
    ApproachStart,
    AttitudeReference,
    BodyRateReference,
    Constant,
    Doublet,
    HeadingChange,
    RandomDoublet,
    RandomStepSequence,
    Sum,
    dally_van_kampen_2022,
    joosten_2008_rate_reference,
)

_DEG = math.pi / 180.0
FDI_MODES: tuple[str, ...] = ("oracle", "delayed", "none")
START_MODES: tuple[str, ...] = ("trimmed-healthy", "trimmed-damaged")
"""How an episode starts (:attr:`Scenario.start`): trimmed healthy, every fault at its onset
(the default), or trimmed with the faults of t = 0 already in place (the aircraft has flown
with its failure for a while: the El Al 1862 approach)."""

Reference = BodyRateReference | AttitudeReference | AltitudeChange | HeadingChange | Approach


def _faults_module() -> Any:
    from ftfc_gym.aircraft import faults  # written in parallel; imported lazily

    return faults


ATTITUDE_PITCH_SCALE = 0.25
ATTITUDE_ROLL_SCALE = 0.5
"""Scale of the Dally & van Kampen (2022) sequence on the attitude task (project default): it
was flown by a Cessna Citation; a 747 at fixed thrust cannot hold its +20 deg pitch for 16 s
(it loses its speed and stalls, whatever the controller), so the default asks for 5 deg steps
and 15 deg banks. ``nominal-attitude-full`` asks for the full size, which the reference sizing
(:mod:`ftfc_gym.envs.reference_sizing`) scales to the condition's margins."""


RUNAWAY_SECOND_DOUBLET_S = 22.0
"""Start of the second pitch-rate doublet of the stabiliser-runaway scenario, s: the paper's
doublet is flown again once the stabiliser has reached its runaway position (project
default), so that tracking after the failure shows."""


def runaway_reference() -> BodyRateReference:
    """The paper's pitch-rate doublet at 2 s and again at :data:`RUNAWAY_SECOND_DOUBLET_S`."""
    return doublet_twice(RUNAWAY_SECOND_DOUBLET_S)


def default_reference(task: str) -> Reference:
    """The default reference of a task: the Joosten et al. (2008) pitch-rate doublet, the
    Dally & van Kampen (2022) 80 s pitch/roll sequence scaled for a transport, or a 300 m climb
    (project default)."""
    choice("task", task, TASKS)
    if task == "rate":
        return joosten_2008_rate_reference()
    if task == "attitude":
        return _default_attitude_reference()
    return AltitudeChange(delta_m=300.0, start_s=5.0)


def _default_attitude_reference() -> AttitudeReference:
    """The attitude task's default: Dally & van Kampen (2022) scaled for a transport."""
    return dally_van_kampen_2022(pitch_scale=ATTITUDE_PITCH_SCALE,
                                 roll_scale=ATTITUDE_ROLL_SCALE)


def _reference_task(ref: Reference) -> str:
    if isinstance(ref, BodyRateReference):
        return "rate"
    if isinstance(ref, AttitudeReference):
        return "attitude"
    if isinstance(ref, AltitudeChange | HeadingChange | Approach):
        return "manoeuvre"
    raise TypeError(f"reference must be a BodyRateReference, an AttitudeReference or a "
                    f"manoeuvre (AltitudeChange, HeadingChange, Approach), got {ref!r}")


@dataclass(frozen=True)
class Scenario:
    """One flight to fly.

    Attributes:
        name: identifier.
        task: ``"rate"``, ``"attitude"`` or ``"manoeuvre"`` (the task it belongs to by default).
        condition: flight-condition name (``"FC5"``, ``"ElAl1862"``) or a FlightCondition.
        faults: fault objects of :mod:`ftfc_gym.aircraft.faults` (or a ``FaultSchedule``).
        reference: body-rate reference (rate task), attitude reference (attitude task, pitch
            relative to trim) or manoeuvre (manoeuvre task); ``None``: the task default.
        duration_s: episode length, s (the time limit: ``truncated``).
        fdi_mode: ``"oracle"``, ``"delayed"`` or ``"none"``.
        fdi_latency_s: FDI reporting delay in ``"delayed"`` mode, s (>= 0).
        disturbances: turbulence, wind and sensor noise.
        description: free text.
        aero_uncertainty: plant uncertainty (``None``: the tables), anything
            :func:`~ftfc_gym.aircraft.uncertainty.resolve_uncertainty` accepts; stored resolved.
        size_reference: scale a rate or attitude reference down to what the healthy aircraft
            flies at ``condition`` with the margins of
            :mod:`ftfc_gym.envs.reference_sizing` (``False``: fly it as given).
        start: how the episode starts, one of :data:`START_MODES`. ``"trimmed-healthy"``
            (default): the healthy aircraft trimmed at ``condition``, every fault at its onset.
            ``"trimmed-damaged"``: the faults whose onset is t = 0 act from the reset on, and
            the aircraft is trimmed wings level with them at ``condition`` (its remaining
            surfaces and engines; :func:`~ftfc_gym.aircraft.feasibility.trim_in_place`); below
            the lowest speed at which that trim exists it starts from the least-residual
            state and diverges from there. Needs at least one fault with ``onset_s = 0``.
    """

    name: str
    task: str = "rate"
    condition: str | FlightCondition = "FC5"
    faults: Any = ()
    reference: Reference | None = None
    duration_s: float = 30.0
    fdi_mode: str = "oracle"
    fdi_latency_s: float = 0.0
    disturbances: Disturbances = field(default_factory=Disturbances)
    description: str = ""
    aero_uncertainty: Any = None
    size_reference: bool = True
    start: str = "trimmed-healthy"

    def __post_init__(self) -> None:
        object.__setattr__(self, "aero_uncertainty", resolve_uncertainty(self.aero_uncertainty))
        choice("task", self.task, TASKS)
        choice("FDI mode", self.fdi_mode, FDI_MODES)
        self._check_start()
        get_condition(self.condition)
        if not (math.isfinite(self.duration_s) and self.duration_s > 0.0):
            raise ValueError(f"scenario {self.name!r}: duration_s must be > 0, got "
                             f"{self.duration_s}")
        if not (math.isfinite(self.fdi_latency_s) and self.fdi_latency_s >= 0.0):
            raise ValueError(f"scenario {self.name!r}: fdi_latency_s must be >= 0 s, got "
                             f"{self.fdi_latency_s}")
        object.__setattr__(self, "disturbances", resolve_disturbances(self.disturbances))
        if self.reference is not None and _reference_task(self.reference) != self.task:
            raise ValueError(f"scenario {self.name!r}: its reference is for the "
                             f"{_reference_task(self.reference)!r} task, not {self.task!r}")
        check_onsets(self.fault_list(), self.duration_s)

    def _check_start(self) -> None:
        if not isinstance(self.start, str) or self.start not in START_MODES:
            raise ValueError(f"scenario {self.name!r}: unknown start {self.start!r}; valid "
                             f"choices: {list(START_MODES)}")
        if self.start == "trimmed-damaged" and not self.start_faults():
            onsets = [float(getattr(f, "onset_s", 0.0)) for f in self.fault_list()]
            raise ValueError(f"scenario {self.name!r}: start='trimmed-damaged' trims with the "
                             f"faults of t = 0 in place, but no fault has onset_s = 0 "
                             f"(onsets: {onsets}); give one, or start='trimmed-healthy'")

    def start_faults(self) -> tuple[Any, ...]:
        """The faults whose onset is the episode start, t = 0 (those a
        ``"trimmed-damaged"`` start trims with)."""
        return tuple(f for f in self.fault_list() if float(getattr(f, "onset_s", 0.0)) <= 0.0)

    def fault_list(self) -> tuple[Any, ...]:
        """The faults as a tuple (a ``FaultSchedule`` is unpacked)."""
        f = self.faults
        if hasattr(f, "faults"):
            return tuple(f.faults)
        return tuple(f) if isinstance(f, Sequence) else (f,)

    @property
    def flight_condition(self) -> FlightCondition:
        """The resolved flight condition."""
        return get_condition(self.condition)

    def resolved_reference(self) -> Reference:
        """The reference, or the task default when none is given, sized to the flight
        condition when :attr:`size_reference` is set."""
        ref = self.reference if self.reference is not None else default_reference(self.task)
        if not self.size_reference:
            return ref
        from ftfc_gym.envs.reference_sizing import sized_reference

        return sized_reference(ref, self.flight_condition, self.duration_s)

    def for_task(self, task: str) -> Scenario:
        """This scenario flown as ``task``: condition, faults and disturbances kept, the
        reference replaced by the task default when it belongs to another task."""
        choice("task", task, TASKS)
        if task == self.task:
            return self
        return dataclasses.replace(self, task=task, reference=None)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable description."""
        return {"name": self.name, "task": self.task,
                "condition": self.flight_condition.name,
                "faults": [repr(f) for f in self.fault_list()],
                "reference": repr(self.resolved_reference()),
                "duration_s": self.duration_s, "fdi_mode": self.fdi_mode,
                "fdi_latency_s": self.fdi_latency_s,
                "turbulence": self.disturbances.turbulence, "description": self.description,
                "aero_uncertainty": (None if self.aero_uncertainty is None
                                     else self.aero_uncertainty.to_dict()),
                "start": self.start}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scenario:
        """Build from a mapping (faults and reference as objects); unknown keys raise."""
        return strict_from_dict(cls, data)


def check_onsets(faults: Sequence[Any], duration_s: float) -> None:
    """Raise if a fault's onset lies outside the episode [0, duration_s)."""
    for f in faults:
        onset = float(getattr(f, "onset_s", 0.0))
        if not (0.0 <= onset < duration_s):
            raise ValueError(f"fault {f!r} has onset_s={onset} s outside the episode; valid "
                             f"onsets: 0 <= onset_s < duration_s = {duration_s} s")


# --------------------------------------------------------------------------------------------
# randomised training distributions
# --------------------------------------------------------------------------------------------

FAULT_KINDS: tuple[str, ...] = (
    "none", "stabiliser_runaway", "elevator_stuck", "aileron_stuck", "rudder_hardover",
    "hydraulic_loss", "engine_failure", "loss_of_effectiveness",
)
_ELEVATOR_PAIRS = (("elevator_left_outboard", "elevator_left_inboard"),
                   ("elevator_right_inboard", "elevator_right_outboard"))
_AILERONS = ("aileron_left_outboard", "aileron_left_inboard", "aileron_right_inboard",
             "aileron_right_outboard")
_LOE_SURFACES = (*_AILERONS, *_ELEVATOR_PAIRS[0], *_ELEVATOR_PAIRS[1], "rudder_upper",
                 "rudder_lower")


def make_fault(kind: str, onset_s: float, severity: float, rng: np.random.Generator
               ) -> tuple[Any, ...]:
    """Faults of one ``kind`` at ``onset_s`` with ``severity`` in [0, 1] (signs, surfaces and
    engines drawn with ``rng``). Severity scales: a stuck elevator pair at up to 10 deg, a
    stuck aileron at up to 15 deg, a stabiliser runaway to up to its travel limit, loss of
    effectiveness of up to 100 % (project defaults). A rudder hard-over is one panel (upper
    or lower, drawn) at its full travel, whatever the severity."""
    choice("fault kind", kind, FAULT_KINDS)
    if kind == "none":
        return ()
    F = _faults_module()
    sign = 1.0 if rng.random() < 0.5 else -1.0
    s = float(np.clip(severity, 0.0, 1.0))
    if kind == "stabiliser_runaway":
        return (F.StabiliserRunaway(onset_s=onset_s,
                                    target_rad=s * (3.0 if sign > 0 else -12.0) * _DEG),)
    if kind == "elevator_stuck":
        pair = _ELEVATOR_PAIRS[int(rng.integers(2))]
        return tuple(F.SurfaceStuck(e, onset_s, sign * s * 10 * _DEG) for e in pair)
    if kind == "aileron_stuck":
        e = _AILERONS[int(rng.integers(4))]
        return (F.SurfaceStuck(e, onset_s, sign * s * 15 * _DEG),)
    if kind == "rudder_hardover":
        # one panel, as the fixed FC5 case: both panels at full travel cannot be held on the
        # rate task (scenario rudder-hardover-both), so training on it taught nothing
        panel = F.RUDDERS[int(rng.integers(len(F.RUDDERS)))]  # the effector table's rudders
        return (F.RudderHardover(onset_s, int(sign), (panel,)),)
    if kind == "hydraulic_loss":
        systems = tuple(sorted(rng.choice(4, size=2, replace=False) + 1))
        return (F.HydraulicLoss(tuple(int(x) for x in systems), onset_s),)
    if kind == "engine_failure":
        return (F.EngineFailure(int(rng.integers(1, 5)), onset_s),)
    e = _LOE_SURFACES[int(rng.integers(len(_LOE_SURFACES)))]
    return (F.LossOfEffectiveness(e, onset_s, 1.0 - s),)


@dataclass(frozen=True)
class ScenarioDistribution(FromDict):
    """Randomised scenarios for training: every :meth:`sample` draws a flight condition, a
    fault kind, its severity and onset, and a random reference.

    Attributes:
        name, task: identifier and task.
        conditions: flight-condition names to draw from (uniformly).
        fault_kinds: fault kinds to draw from (uniformly), see :data:`FAULT_KINDS`.
        onset_range_s: (min, max) onset time, s.
        severity_range: (min, max) severity in [0, 1].
        duration_s: episode length, s.
        turbulence: turbulence presets to draw from.
        fdi_mode, fdi_latency_s: FDI configuration of the sampled scenarios.
        description: free text.
        aero_uncertainty: plant uncertainty of the sampled scenarios (``None``: the tables; a
            bound draws new factors every episode), see :class:`Scenario`.
    """

    name: str
    task: str = "rate"
    conditions: tuple[str, ...] = ("FC3", "FC5", "FC6", "FC7")
    fault_kinds: tuple[str, ...] = FAULT_KINDS
    onset_range_s: tuple[float, float] = (5.0, 15.0)
    severity_range: tuple[float, float] = (0.3, 1.0)
    duration_s: float = 30.0
    turbulence: tuple[str, ...] = ("none",)
    fdi_mode: str = "oracle"
    fdi_latency_s: float = 0.0
    description: str = ""
    aero_uncertainty: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "aero_uncertainty", resolve_uncertainty(self.aero_uncertainty))
        choice("task", self.task, TASKS)
        for c in self.conditions:
            get_condition(c)
        for k in self.fault_kinds:
            choice("fault kind", k, FAULT_KINDS)
        lo, hi = self.onset_range_s
        if not 0.0 <= lo <= hi < self.duration_s:
            raise ValueError(f"onset_range_s {self.onset_range_s} must satisfy 0 <= min <= max "
                             f"< duration_s = {self.duration_s}")
        a, b = self.severity_range
        if not 0.0 <= a <= b <= 1.0:
            raise ValueError(f"severity_range {self.severity_range} must lie in [0, 1]")
        for t in self.turbulence:
            resolve_disturbances(t)
        choice("FDI mode", self.fdi_mode, FDI_MODES)

    def _reference(self, rng: np.random.Generator) -> Reference:
        if self.task == "rate":
            q = RandomDoublet().draw(rng)
            p = RandomDoublet(min_amplitude=1 * _DEG, max_amplitude=4 * _DEG).draw(rng)
            return BodyRateReference(p=p, q=q, r=Constant(0.0))
        if self.task == "attitude":
            theta = RandomStepSequence(duration_s=self.duration_s, min_value=-8 * _DEG,
                                       max_value=8 * _DEG, rise_s=3.0).draw(rng)
            phi = RandomStepSequence(duration_s=self.duration_s, min_value=-30 * _DEG,
                                     max_value=30 * _DEG, rise_s=3.0).draw(rng)
            return AttitudeReference(theta=theta, phi=phi, beta=Constant(0.0))
        if rng.random() < 0.5:
            return AltitudeChange(delta_m=float(rng.uniform(-400, 400)),
                                  start_s=float(rng.uniform(2, 8)))
        return HeadingChange(delta_rad=float(rng.uniform(-40, 40)) * _DEG,
                             start_s=float(rng.uniform(2, 8)))

    def sample(self, rng: np.random.Generator) -> Scenario:
        """Draw one scenario with ``rng`` (same generator state, same scenario)."""
        cond = self.conditions[int(rng.integers(len(self.conditions)))]
        kind = self.fault_kinds[int(rng.integers(len(self.fault_kinds)))]
        onset = float(rng.uniform(*self.onset_range_s))
        severity = float(rng.uniform(*self.severity_range))
        faults = make_fault(kind, onset, severity, rng)
        turb = self.turbulence[int(rng.integers(len(self.turbulence)))]
        return Scenario(
            name=f"{self.name}/{cond}/{kind}", task=self.task, condition=cond, faults=faults,
            reference=self._reference(rng), duration_s=self.duration_s,
            fdi_mode=self.fdi_mode, fdi_latency_s=self.fdi_latency_s,
            disturbances=Disturbances(turbulence=turb),
            description=f"sampled from {self.name}: {kind}, severity {severity:.2f}, "
                        f"onset {onset:.1f} s", aero_uncertainty=self.aero_uncertainty,
        )

    def for_task(self, task: str) -> ScenarioDistribution:
        """The same distribution for another task."""
        choice("task", task, TASKS)
        return self if task == self.task else dataclasses.replace(self, task=task)

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable description."""
        return {"name": self.name, "task": self.task, "randomised": True,
                "conditions": list(self.conditions), "fault_kinds": list(self.fault_kinds),
                "onset_range_s": list(self.onset_range_s),
                "severity_range": list(self.severity_range), "duration_s": self.duration_s,
                "description": self.description,
                "aero_uncertainty": (None if self.aero_uncertainty is None
                                     else self.aero_uncertainty.to_dict())}



# --------------------------------------------------------------------------------------------
# the catalogue
# --------------------------------------------------------------------------------------------

RUNAWAY_ONSET_S = 10.0
"""Stabiliser-runaway onset, s: t = 10 s as in the paper's experiment."""
FAULT_ONSET_S = 10.0
"""Onset of the other catalogue faults, s (project default, after Dally & van Kampen 2022)."""

#: Approach: FC1's landing configuration (flaps 30, gear down) on a 3 deg glide path from
#: 15 km out, 300 m right of the extended centreline on a parallel course (project default: a
#: localiser intercept, so that holding the trim does not fly the approach); the trim altitude
#: is the glide path's there, the speed the approach speed V_REF + 5 kt of the model's own
#: stall speed (:func:`~ftfc_gym.envs.reference_sizing.approach_speed_cas_kts`).
APPROACH_LATERAL_OFFSET_M = 300.0
_APPROACH = Approach(glide_path_deg=3.0,
                     start=ApproachStart(lateral_m=APPROACH_LATERAL_OFFSET_M))


def _approach_condition() -> FlightCondition:
    from ftfc_gym.envs.reference_sizing import approach_speed_cas_kts

    alt_m = _APPROACH.initial_position()["altitude"]
    fc = CONDITIONS["FC1"].replace(name="FC1-approach", altitude_ft=alt_m / FT,
                                   gamma_deg=-_APPROACH.glide_path_deg)
    return fc.replace(mach=None, vcas_kts=round(approach_speed_cas_kts(fc), 1))


def _catalogue() -> dict[str, Callable[[], Scenario | ScenarioDistribution]]:
    def faults(*names_args: tuple[str, tuple[Any, ...]]) -> Callable[[], tuple[Any, ...]]:
        def make() -> tuple[Any, ...]:
            F = _faults_module()
            return tuple(getattr(F, n)(*a) for n, a in names_args)
        return make

    def sc(name: str, desc: str, *, fault_fn: Callable[[], Any] | None = None,
           **kw: Any) -> Callable[[], Scenario]:
        return lambda: Scenario(name=name, description=desc,
                                faults=fault_fn() if fault_fn else (), **kw)

    return {
        "nominal": sc("nominal", "FC5, no fault, the Joosten et al. (2008) pitch-rate doublet",
                      task="rate", condition="FC5", duration_s=20.0),
        "nominal-attitude": sc(
            "nominal-attitude", "FC5, no fault, the Dally & van Kampen (2022) 80 s pitch/roll "
            "sequence scaled for a transport (pitch x 0.25, roll x 0.5)", task="attitude",
            condition="FC5", duration_s=80.0),
        "nominal-attitude-full": sc(
            "nominal-attitude-full", "FC5, no fault, the full-size Dally & van Kampen (2022) "
            "sequence (20 deg pitch, 30 deg bank), sized to what the healthy aircraft flies at "
            "FC5 within the envelope margins",
            task="attitude", condition="FC5", duration_s=80.0,
            reference=dally_van_kampen_2022()),
        "altitude-change": sc("altitude-change", "FC5, no fault, climb 300 m",
                              task="manoeuvre", condition="FC5", duration_s=120.0,
                              reference=AltitudeChange(delta_m=300.0, start_s=5.0)),
        "heading-change": sc("heading-change", "FC5, no fault, turn right 30 deg",
                             task="manoeuvre", condition="FC5", duration_s=120.0,
                             reference=HeadingChange(delta_rad=30 * _DEG, start_s=5.0)),
        "approach": sc("approach", "FC1 landing configuration at V_REF + 5 kt, 3 deg "
                       "approach from 15 km, intercepting the localiser from 300 m right of "
                       "the centreline (ends about 3 km before the threshold)",
                       task="manoeuvre", condition=_approach_condition(), duration_s=150.0,
                       reference=_APPROACH),
        "stabiliser-runaway": sc(
            "stabiliser-runaway", "FC5, stabiliser runs away to +2 deg (nose down) at t = 10 s, "
            "the experiment of Joosten et al. (2008); pitch-rate doublets before (2 s) and "
            "after (22 s) the runaway", task="rate", condition="FC5",
            duration_s=40.0, reference=runaway_reference(),
            fault_fn=faults(("StabiliserRunaway", (RUNAWAY_ONSET_S,)))),
        "elevator-stuck": sc(
            "elevator-stuck", "FC5, both left elevators stuck at +5 deg (trailing edge down) "
            "at t = 10 s", task="rate", condition="FC5", duration_s=30.0,
            fault_fn=faults(("SurfaceStuck", ("elevator_left_outboard", FAULT_ONSET_S,
                                              5 * _DEG)),
                            ("SurfaceStuck", ("elevator_left_inboard", FAULT_ONSET_S,
                                              5 * _DEG)))),
        "aileron-stuck": sc(
            "aileron-stuck", "FC5, left inboard aileron stuck at +10 deg (trailing edge "
            "down) at t = 10 s (the inboard one: the outboard ailerons are locked out with "
            "the flaps up)", task="rate", condition="FC5", duration_s=30.0,
            fault_fn=faults(("SurfaceStuck", ("aileron_left_inboard", FAULT_ONSET_S,
                                              10 * _DEG)))),
        "rudder-hardover": sc(
            "rudder-hardover", "FC5, the upper rudder hard over to +25 deg (trailing edge "
            "left) at t = 10 s; the lower rudder still works", task="rate", condition="FC5",
            duration_s=30.0,
            fault_fn=faults(("RudderHardover", (FAULT_ONSET_S, 1, ("rudder_upper",))))),
        "rudder-hardover-both": sc(
            "rudder-hardover-both", "FC5, both rudders hard over to +25 deg at t = 10 s (beyond "
            "what the 11 surfaces can hold on the rate task: every built-in policy departs)",
            task="rate", condition="FC5", duration_s=30.0,
            fault_fn=faults(("RudderHardover", (FAULT_ONSET_S, 1)))),
        "hydraulic-loss-1-4": sc(
            "hydraulic-loss-1-4", "FC5, hydraulic systems 1 and 4 lost at t = 10 s (the elevators "
            "float)", task="rate", condition="FC5", duration_s=30.0,
            fault_fn=faults(("HydraulicLoss", ((1, 4), FAULT_ONSET_S)))),
        "engine-failure": sc(
            "engine-failure", "FC5, engine 1 (left outboard) fails at t = 10 s", task="rate",
            condition="FC5", duration_s=30.0,
            fault_fn=faults(("EngineFailure", (1, FAULT_ONSET_S)))),
        "el-al-1862": lambda: Scenario(
            name="el-al-1862", task="manoeuvre", condition="ElAl1862",
            faults=_faults_module().el_al_1862(FAULT_ONSET_S),
            reference=HeadingChange(delta_rad=30 * _DEG, start_s=20.0), duration_s=90.0,
            description="El Al 1862 departure: engines 3 and 4 separate at t = 10 s climbing "
                        "through 6,500 ft at 260 kt; then a 30 deg right turn (project default "
                        "manoeuvre, after the accident flight's turn back)"),
        **_el_al_family(),
        # ---------------------------------------------------------------- graded severities
        # each failure kind at a second severity, and references that make the
        # surfaces' travel and rate limits bind. Rationale and sources per scenario in
        # docs/benchmark-scenarios.md; travel and rate limits are those of the effector table
        # (b747-public-data.md section 5, public proxy values for the -100/-200).
        **_graded_scenarios(faults, sc),
        **_combinations(faults, sc),
        "random-rate": lambda: ScenarioDistribution(
            "random-rate", task="rate", fault_kinds=("none",),
            description="nominal rate tracking, random doublets and flight conditions"),
        "random-attitude": lambda: ScenarioDistribution(
            "random-attitude", task="attitude", fault_kinds=("none",), duration_s=60.0,
            description="nominal attitude tracking, random step sequences"),
        "random-faults": lambda: ScenarioDistribution(
            "random-faults", task="rate",
            description="rate tracking with a random fault (kind, severity 0.3-1, onset "
                        "5-15 s) at a random flight condition"),
        "random-faults-attitude": lambda: ScenarioDistribution(
            "random-faults-attitude", task="attitude", duration_s=60.0,
            onset_range_s=(5.0, 30.0),
            description="attitude tracking with a random fault"),
        "random-faults-manoeuvre": lambda: ScenarioDistribution(
            "random-faults-manoeuvre", task="manoeuvre", duration_s=90.0,
            conditions=("FC5", "FC6", "ElAl1862"), onset_range_s=(5.0, 30.0),
            description="random altitude or heading changes with a random fault"),
    }


# --------------------------------------------------------------------------------------------
# El Al 1862 as it happened (docs/el-al-1862.md; the damage: aircraft/el_al_damage.py)
# --------------------------------------------------------------------------------------------

EL_AL_APPROACH_ALTITUDE_FT = 2000.0
"""Altitude of the El Al approach scenarios, ft (project default: the accident aircraft was
descending towards Schiphol's runway 27 below a few thousand feet when it was lost)."""
EL_AL_APPROACH_VCAS_KTS = 260.0
"""Calibrated airspeed of the El Al approach scenarios, kt: about the speed at which the crew
lost control (the accident investigation's question "why was control lost at about 260 kt?",
docs/el-al-1862.md). ``ftfc-gym sweep --over airspeed`` varies it."""
EL_AL_APPROACH_FLAP_DEG = 10.0
"""Flap setting of ``el-al-1862-approach``, deg: the model's first flapped detent, standing in
for the accident's first flap selection."""
EL_AL_TURN_BACK_RAD = 90.0 * _DEG
"""Heading change of ``el-al-1862-departure``: a right turn back towards the airfield (project
default; the accident flight turned right through more than this, in two circuits)."""


def el_al_approach_condition(vcas_kts: float = EL_AL_APPROACH_VCAS_KTS,
                             flap_deg: float = EL_AL_APPROACH_FLAP_DEG) -> FlightCondition:
    """The El Al approach condition: the departure's weight, level at
    :data:`EL_AL_APPROACH_ALTITUDE_FT`, at ``vcas_kts`` (kt) with the flaps at ``flap_deg``."""
    return CONDITIONS["ElAl1862"].replace(
        name=f"ElAl1862-approach-{flap_deg:g}", altitude_ft=EL_AL_APPROACH_ALTITUDE_FT,
        vcas_kts=vcas_kts, mach=None, flap_deg=flap_deg, gamma_deg=0.0, alpha0_deg=None,
        description=f"El Al 1862 approach: {EL_AL_APPROACH_ALTITUDE_FT:,.0f} ft, "
                    f"{vcas_kts:g} kt, flaps {flap_deg:g} (project defaults)")


def _el_al_family() -> dict[str, Callable[[], Scenario]]:
    """The El Al 1862 family: the separation in the climb and the turn back, the deceleration
    in clean configuration, and the approach with the flaps selected. On plant version v1 the
    damage is the reconstructed one; the policy owns the remaining throttles with
    ``effectors="all"`` (the env's autothrottle is then off)."""
    def faults(onset_s: float) -> Callable[[], Any]:
        return lambda: _faults_module().el_al_1862(onset_s)

    descent = AltitudeChange(delta_m=-150.0, start_s=10.0)
    return {
        "el-al-1862-departure": lambda: Scenario(
            name="el-al-1862-departure", task="manoeuvre", condition="ElAl1862",
            faults=faults(FAULT_ONSET_S)(), duration_s=150.0,
            reference=HeadingChange(delta_rad=EL_AL_TURN_BACK_RAD, start_s=20.0),
            description="El Al 1862 as it happened, part 1: engines 3 and 4 separate at "
                        "t = 10 s at climb power, climbing through 6,500 ft at 260 kt; then "
                        "the turn back, 90 deg to the right (project default)"),
        "el-al-1862-approach-clean": lambda: Scenario(
            name="el-al-1862-approach-clean", task="manoeuvre",
            condition=el_al_approach_condition(flap_deg=0.0), faults=faults(0.0)(),
            duration_s=120.0, reference=descent, start="trimmed-damaged",
            description="El Al 1862 as it happened, part 2: the damaged aircraft (engines 3 "
                        "and 4 gone) starts trimmed wings level with its damage, as after the "
                        "accident flight's eight minutes of damaged flight, at 2,000 ft and "
                        "260 kt, flaps up, then descends 150 m; sweep its airspeed for the "
                        "deceleration"),
        "el-al-1862-approach": lambda: Scenario(
            name="el-al-1862-approach", task="manoeuvre",
            condition=el_al_approach_condition(), faults=faults(0.0)(), duration_s=120.0,
            reference=descent, start="trimmed-damaged",
            description="El Al 1862 as it happened, part 3: the approach, flaps 10 selected "
                        "(on v1 they extend on the left wing only); the damaged aircraft "
                        "starts trimmed wings level with its damage at 2,000 ft and 260 kt, "
                        "then descends 150 m; sweep its airspeed for the minimum controllable "
                        "airspeed (below the lowest trimmable speed it starts from the "
                        "least-residual state)"),
    }


# --------------------------------------------------------------------------------------------
# plant uncertainty and blind faults: the plant differs from the onboard model
# --------------------------------------------------------------------------------------------

UNCERTAIN_AERO_BOUND = 0.25
"""Bound of the ``uncertain-aero`` draw: every uncertain derivative within +-25 %."""
BLIND_LOE_REMAINING = 0.4
"""Remaining effectiveness of the four elevators in ``blind-elevator-loe``."""
BLIND_LOE_SECOND_DOUBLET_S = 11.0
"""Start of the second pitch-rate doublet of ``blind-elevator-loe``, s: 1 s after the onset,
so that identification has a manoeuvre to learn from (project default)."""


def doublet_twice(second_start_s: float) -> BodyRateReference:
    """The paper's pitch-rate doublet at 2 s and again at ``second_start_s``."""
    d = joosten_2008_rate_reference().q
    assert isinstance(d, Doublet), "the paper's pitch-rate reference is a doublet"
    again = Doublet(d.amplitude, start_s=second_start_s, half_period_s=d.half_period_s,
                    rise_s=d.rise_s)
    return BodyRateReference(p=Constant(0.0), q=Sum((d, again)), r=Constant(0.0))


def _uncertainty_catalogue() -> dict[str, Callable[[], Scenario | ScenarioDistribution]]:
    noisy = Disturbances(sensor_noise=SensorNoise(enabled=True))

    def elevator_loe() -> tuple[Any, ...]:
        F = _faults_module()
        return tuple(F.LossOfEffectiveness(n, FAULT_ONSET_S, BLIND_LOE_REMAINING)
                     for pair in _ELEVATOR_PAIRS for n in pair)

    return {
        "uncertain-aero": lambda: Scenario(
            name="uncertain-aero", task="rate", condition="FC5", duration_s=20.0,
            aero_uncertainty=UNCERTAIN_AERO_BOUND, disturbances=noisy,
            description="FC5, no fault, the Joosten et al. (2008) pitch-rate doublet; the "
                        "plant's main derivatives are off by a factor drawn in [0.75, 1.25] "
                        "every episode (the onboard model keeps the tables); sensor noise on"),
        "uncertain-aero-attitude": lambda: Scenario(
            name="uncertain-aero-attitude", task="attitude", condition="FC5", duration_s=80.0,
            aero_uncertainty=UNCERTAIN_AERO_BOUND, disturbances=noisy,
            description="the nominal-attitude sequence with the uncertain-aero plant (+-25 % "
                        "draw every episode); sensor noise on"),
        "cg-aft": lambda: Scenario(
            name="cg-aft", task="rate", condition="FC5", duration_s=20.0,
            aero_uncertainty="cg-aft", disturbances=noisy,
            description="FC5, the pitch-rate doublet with the c.g. 0.10 MAC aft of where the "
                        "controller thinks it is (static margin about 0.15 instead of 0.25 "
                        "MAC; after Dally & van Kampen 2022); sensor noise on"),
        "icing": lambda: Scenario(
            name="icing", task="rate", condition="FC5", duration_s=20.0,
            aero_uncertainty="icing", disturbances=noisy,
            description="FC5, the pitch-rate doublet on an iced aircraft: lift slope -10 %, "
                        "control effectiveness -20 %, lift-curve break at 9 deg (after Dally "
                        "& van Kampen 2022); sensor noise on"),
        "blind-elevator-loe": lambda: Scenario(
            name="blind-elevator-loe", task="rate", condition="FC5", duration_s=30.0,
            faults=elevator_loe(), fdi_mode="none", disturbances=noisy,
            reference=doublet_twice(BLIND_LOE_SECOND_DOUBLET_S),
            description="FC5, all four elevators keep 40 % of their effectiveness from t = 10 "
                        "s, no FDI (the controller is not told); pitch-rate doublets at 2 and "
                        "11 s; sensor noise on"),
        "random-faults-uncertain": lambda: ScenarioDistribution(
            "random-faults-uncertain", task="rate", aero_uncertainty=UNCERTAIN_AERO_BOUND,
            description="random-faults with the uncertain-aero plant (+-25 % draw every "
                        "episode)"),
    }


#: The pitch-rate doublet of the constraint-binding scenarios: 5 deg/s for 2 s each way from
#: t = 12 s with 0.3 s edges (project default: twice the paper's amplitude, half its half
#: period, a third of its edge time, so the elevators' 37 deg/s rate and the remaining
#: surfaces' travel bind).
AGGRESSIVE_Q = Doublet(5.0 * _DEG, start_s=12.0, half_period_s=2.0, rise_s=0.3)
#: The roll-rate doublet of the constraint-binding scenarios: 10 deg/s for 2 s each way from
#: t = 12 s with 0.3 s edges (project default, meant as the 747's aileron-only roll-rate
#: capability at FC5; measured later it is well beyond it: on a 5 deg/s doublet the healthy
#: aircraft reached 3 deg/s (conventional) and 6 deg/s (ndi-mpc) within 2.5 s, see
#: scenario_combinations.ROLL_DOUBLET. Kept: the scenarios using it are in shipped cards).
AGGRESSIVE_P = Doublet(10.0 * _DEG, start_s=12.0, half_period_s=2.0, rise_s=0.3)
GRADED_ONSET_S = 5.0
"""Fault onset of the constraint-binding scenarios, s (project default: the fault is in place,
and reported, well before the aggressive doublet at 12 s)."""


def _combinations(faults: Callable[..., Callable[[], tuple[Any, ...]]],
                  sc: Callable[..., Callable[[], Scenario]]) -> dict[str, Callable[[], Any]]:
    from ftfc_gym.envs.scenario_combinations import combination_scenarios

    return combination_scenarios(faults, sc)


def _graded_scenarios(faults: Callable[..., Callable[[], tuple[Any, ...]]],
                      sc: Callable[..., Callable[[], Scenario]]
                      ) -> dict[str, Callable[[], Scenario]]:
    """The graded-severity and constraint-binding scenarios, built with the
    catalogue's own ``faults`` and ``sc`` helpers."""
    t0 = FAULT_ONSET_S
    ailerons = ("aileron_left_outboard", "aileron_left_inboard", "aileron_right_inboard",
                "aileron_right_outboard")
    elevators = ("elevator_left_outboard", "elevator_left_inboard", "elevator_right_inboard",
                 "elevator_right_outboard")
    left_elevators = elevators[:2]
    aggressive_q = BodyRateReference(p=Constant(0.0), q=AGGRESSIVE_Q, r=Constant(0.0))
    aggressive_pq = BodyRateReference(p=AGGRESSIVE_P, q=AGGRESSIVE_Q, r=Constant(0.0))

    def attitude_40s() -> AttitudeReference:
        return _default_attitude_reference()

    return {
        "stabiliser-runaway-full": sc(
            "stabiliser-runaway-full", "FC5, stabiliser runs away to its full nose-down travel "
            "(+3 deg) at t = 10 s (the paper's runaway taken to the travel limit); doublets at "
            "2 s and 22 s", task="rate", condition="FC5", duration_s=40.0,
            reference=runaway_reference(),
            fault_fn=faults(("StabiliserRunaway", (RUNAWAY_ONSET_S, "max")))),
        "stabiliser-runaway-nose-up": sc(
            "stabiliser-runaway-nose-up", "FC5, stabiliser runs away towards its full nose-up "
            "travel (-12 deg) at t = 10 s at its 0.2 deg/s rate; doublets at 2 s and 22 s, "
            "60 s flown (about 8 deg of runaway)", task="rate", condition="FC5",
            duration_s=60.0, reference=runaway_reference(),
            fault_fn=faults(("StabiliserRunaway", (RUNAWAY_ONSET_S, "min")))),
        "elevator-stuck-15": sc(
            "elevator-stuck-15", "FC5, both left elevators stuck at +15 deg (trailing edge "
            "down, near the inboard panel's +15 deg limit) at t = 10 s", task="rate",
            condition="FC5", duration_s=30.0,
            fault_fn=faults(*(("SurfaceStuck", (e, t0, 15 * _DEG)) for e in left_elevators))),
        "aileron-hardover": sc(
            "aileron-hardover", "FC5, left inboard aileron runs hard over to its +20 deg "
            "travel limit (trailing edge down) at t = 10 s (the inboard one: the outboard "
            "ailerons are locked out with the flaps up)", task="rate", condition="FC5",
            duration_s=30.0,
            fault_fn=faults(("SurfaceHardover", ("aileron_left_inboard", t0, 1)))),
        "aileron-loe-30": sc(
            "aileron-loe-30", "FC5, attitude task (40 s of the scaled Dally & van Kampen "
            "sequence), every aileron loses 30 % of its effectiveness at t = 10 s",
            task="attitude", condition="FC5", duration_s=40.0, reference=attitude_40s(),
            fault_fn=faults(*(("LossOfEffectiveness", (e, t0, 0.7)) for e in ailerons))),
        "aileron-loe-70": sc(
            "aileron-loe-70", "FC5, attitude task, every aileron loses 70 % of its "
            "effectiveness at t = 10 s (the aileron case of Dally & van Kampen 2022)",
            task="attitude", condition="FC5", duration_s=40.0, reference=attitude_40s(),
            fault_fn=faults(*(("LossOfEffectiveness", (e, t0, 0.3)) for e in ailerons))),
        "elevator-loe-70": sc(
            "elevator-loe-70", "FC5, every elevator loses 70 % of its effectiveness at "
            "t = 10 s (Dally & van Kampen's 70 % applied to the elevators); doublets at 2 s "
            "and 22 s", task="rate", condition="FC5", duration_s=40.0,
            reference=runaway_reference(),
            fault_fn=faults(*(("LossOfEffectiveness", (e, t0, 0.3)) for e in elevators))),
        "rudders-runaway-10": sc(
            "rudders-runaway-10", "FC5, both rudders run away to +10 deg (trailing edge left) "
            "at t = 10 s: the two-rudder hard-over at 40 % of travel", task="rate",
            condition="FC5", duration_s=30.0,
            fault_fn=faults(("RudderRunaway", (t0, 10 * _DEG)))),
        "rudders-jam-15": sc(
            "rudders-jam-15", "FC5, both rudders run to -15 deg and jam there at t = 10 s "
            "(the rudder jam of Dally & van Kampen 2022)", task="rate", condition="FC5",
            duration_s=30.0, fault_fn=faults(("RudderRunaway", (t0, -15 * _DEG)))),
        "engines-out-left": sc(
            "engines-out-left", "FC5, engines 1 and 2 (both on the left wing) fail at "
            "t = 10 s", task="rate", condition="FC5", duration_s=30.0,
            fault_fn=faults(("EngineFailure", (1, t0)), ("EngineFailure", (2, t0)))),
        "aggressive-pitch-elevators-stuck": sc(
            "aggressive-pitch-elevators-stuck", "FC5, both left elevators stuck at 0 deg at "
            "t = 5 s, then a fast 5 deg/s pitch-rate doublet (0.3 s edges) at 12 s: the two "
            "right elevators' 37 deg/s rate and travel bind", task="rate", condition="FC5",
            duration_s=25.0, reference=aggressive_q,
            fault_fn=faults(*(("SurfaceStuck", (e, GRADED_ONSET_S, 0.0))
                              for e in left_elevators))),
        "aggressive-roll-pitch-reduced": sc(
            "aggressive-roll-pitch-reduced", "FC5, the inboard ailerons (the outboard ones "
            "are locked out with the flaps up) and the left elevators stuck at 0 deg at "
            "t = 5 s, then simultaneous 10 deg/s roll-rate and "
            "5 deg/s pitch-rate doublets (0.3 s edges) at 12 s: travel and rate limits bind "
            "on every remaining surface", task="rate", condition="FC5", duration_s=25.0,
            reference=aggressive_pq,
            fault_fn=faults(*(("SurfaceStuck", (e, GRADED_ONSET_S, 0.0))
                              for e in (ailerons[1], ailerons[2], *left_elevators)))),
        "aggressive-pitch-elevators-stuck-fc6": sc(
            "aggressive-pitch-elevators-stuck-fc6", "FC6 (20,000 ft, Mach 0.65, trim angle of "
            "attack 2.5 deg), both left elevators stuck at 0 deg at t = 5 s, then the fast "
            "5 deg/s pitch-rate doublet at 12 s: the binding constraints without the "
            "stall-warning angle of attack that the doublet reaches at FC5", task="rate",
            condition="FC6", duration_s=25.0, reference=aggressive_q,
            fault_fn=faults(*(("SurfaceStuck", (e, GRADED_ONSET_S, 0.0))
                              for e in left_elevators))),
        "aggressive-roll-pitch-reduced-fc6": sc(
            "aggressive-roll-pitch-reduced-fc6", "FC6, the inboard ailerons and the left "
            "elevators stuck at 0 deg at t = 5 s, then the simultaneous fast roll-rate and "
            "pitch-rate doublets at 12 s", task="rate", condition="FC6", duration_s=25.0,
            reference=aggressive_pq,
            fault_fn=faults(*(("SurfaceStuck", (e, GRADED_ONSET_S, 0.0))
                              for e in (ailerons[1], ailerons[2], *left_elevators)))),
    }


_CATALOGUE = {**_catalogue(), **_uncertainty_catalogue()}
SCENARIO_NAMES: tuple[str, ...] = tuple(_CATALOGUE)
"""Names of the catalogue scenarios (``scenario="..."``; ``ftfc-gym list``)."""


def get_scenario(name: str | Scenario | ScenarioDistribution
                 ) -> Scenario | ScenarioDistribution:
    """A catalogue entry by name (or the object itself); unknown names list the valid ones."""
    if isinstance(name, Scenario | ScenarioDistribution):
        return name
    if not isinstance(name, str) or name not in _CATALOGUE:
        raise ValueError(f"unknown scenario {name!r}; valid scenarios: {list(SCENARIO_NAMES)} "
                         "(or pass a Scenario / ScenarioDistribution)")
    return _CATALOGUE[name]()


def list_scenarios() -> list[dict[str, Any]]:
    """Name, task and description of every catalogue scenario (for ``ftfc-gym list``)."""
    out = []
    for name in SCENARIO_NAMES:
        s = get_scenario(name)
        out.append({"name": name, "task": s.task, "randomised": isinstance(
            s, ScenarioDistribution), "description": s.description})
    return out


__all__ = ["EL_AL_APPROACH_ALTITUDE_FT", "EL_AL_APPROACH_FLAP_DEG", "EL_AL_APPROACH_VCAS_KTS",
           "FAULT_KINDS", "FDI_MODES", "SCENARIO_NAMES", "START_MODES", "Scenario",
           "ScenarioDistribution", "check_onsets", "default_reference",
           "el_al_approach_condition", "get_scenario", "list_scenarios", "make_fault"]
