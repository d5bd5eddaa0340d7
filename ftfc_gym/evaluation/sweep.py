"""Breaking points: a scenario parameter swept until the policy stops passing.

GTM-style resilience assessment (Matsutani et al. 2009) raises a failure's severity until the
controller breaks and reports that margin. :func:`sweep` does it for one policy and one
catalogue scenario over one parameter (:data:`SWEEP_PARAMETERS`):

* ``severity``: the scenario's failure magnitude in [0, 1], whatever its kind
  (:func:`graded_faults`): the lost share of effectiveness, the stuck or runaway angle as a
  share of the surface's travel in the fault's direction (a hard-over becomes a runaway to that
  share), the stabiliser runaway's extent as a share of its travel, an engine separation's
  damage severity. 0 is the healthy aircraft, 1 the largest failure of that kind; harder is up.
* ``airspeed``: the flight condition's calibrated airspeed, kt; harder is slower. By default
  from the condition's own speed down to the lowest the model takes
  (:data:`~ftfc_gym.aircraft.conditions.VCAS_RANGE_KTS`), except for the scenarios of
  :data:`AIRSPEED_RANGES_KTS`, which have their own bracket; ``value_range`` (``--range``)
  gives another. The reference is sized to each speed's condition again
  (:mod:`ftfc_gym.envs.reference_sizing`), and a scenario that starts trimmed with its damage
  (``Scenario.start="trimmed-damaged"``) is trimmed at each speed; below its lowest trimmable
  speed it starts from the least-residual state, and the point's ``start_feasible`` says so.

A value *passes* when every episode of it (seeds ``seed .. seed + episodes - 1``, flown as
``evaluate`` flies them: campaign turbulence and sensor noise) passes every criterion. An
episode that cannot start (the condition does not trim) does not pass.

The search does not assume the pass/fail line is monotone: it first flies a coarse grid of
:data:`GRID_POINTS` values from the easy end to the hard end, then bisects between the last
passing and the first failing grid value (from the easy end) until the bracket is narrower
than the parameter's tolerance or ``max_evaluations`` values have been flown. The breaking
point is the easiest failing value found; every passing value harder than it is listed in
``non_monotone``. Evaluated values are written to the JSON file after each one, so an
interrupted sweep keeps them and a rerun with the same settings flies only the rest.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["AIRSPEED_RANGES_KTS", "GRID_POINTS", "JUDGES", "SWEEP_PARAMETERS", "SweepError",
           "SweepPoint", "judged_passed", "lowest_passing_markdown",
           "bisect_breaking_point", "graded_faults", "graded_scenarios", "scenario_at",
           "scenario_severity", "sweep", "sweep_range"]

SWEEP_PARAMETERS: tuple[str, ...] = ("severity", "airspeed")
JUDGES: tuple[str, ...] = ("all", "control")
"""What makes an episode of a sweep pass: every criterion, or control kept (survival inside the
flight envelope), see :func:`judged_passed`."""
"""What :func:`sweep` can sweep."""
GRID_POINTS = 5
"""Values of the first, coarse pass (ends included)."""
TOLERANCE: Mapping[str, float] = {"severity": 0.02, "airspeed": 2.0}
"""Width of the final bracket per parameter (severity: -, airspeed: kt)."""
MAX_EVALUATIONS = 10
"""Default bound on the values flown by one sweep."""
AIRSPEED_RANGES_KTS: Mapping[str, tuple[float, float]] = {
    "el-al-1862-approach": (300.0, 180.0),
    "el-al-1862-approach-clean": (300.0, 170.0),
}
"""(easy end, hard end) of ``--over airspeed`` for these scenarios, kt CAS (project defaults).
The easy end, 300 kt, is a speed above the El Al approach's 260 kt that the damaged aircraft
trims at with margin (docs/el-al-1862.md) and that every controller should hold; the hard end
lies below the damaged aircraft's lowest trimmable speed of docs/el-al-1862.md (flaps 10:
220 kt; flaps up: 180 kt) and no lower than the undamaged one's (150 and 170 kt), so the
bracket holds the minimum controllable airspeed of any controller that holds the trimmable
speeds, and every value of it still trims healthy before the damage."""

_GRADED_KINDS = ("loss_of_effectiveness", "surface_stuck", "surface_hardover",
                 "rudder_hardover", "rudder_runaway", "stabiliser_runaway",
                 "engine_separation")


class SweepError(ValueError):
    """A sweep that cannot be made: the message names the bad value and the valid choices."""


@dataclass(frozen=True)
class SweepPoint:
    """One swept value.

    Attributes:
        value: the parameter's value (severity: -, airspeed: kt CAS).
        passed: every episode passed.
        passes: episodes that passed.
        episodes: episodes flown.
        nmae_mean: mean over the episodes of the mean nMAE of the tracked states (-), ``None``
            when no episode could start.
        error: why the episodes could not start (``None`` when they flew).
        start_feasible: every episode started from a trim within the tolerances (the reset's
            ``info["start_trim"]["feasible"]``): False for a damaged start below the lowest
            trimmable speed; ``None`` when no episode started or the env does not say.
    """

    value: float
    passed: bool
    passes: int
    episodes: int
    nmae_mean: float | None = None
    error: str | None = None
    start_feasible: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return dataclasses.asdict(self)


# --------------------------------------------------------------------------------------------
# the swept scenario
# --------------------------------------------------------------------------------------------

def _effector(name: str) -> Any:
    from ftfc_gym.aircraft.effectors import effector

    return effector(name)


def _share(position: float, name: str) -> float:
    """|position| as a share of the travel limit on its side."""
    e = _effector(name)
    limit = e.max_value if position >= 0.0 else e.min_value
    return abs(position / limit) if limit != 0.0 else 0.0


def _fault_severity(f: Any) -> float | None:
    kind = getattr(f, "kind", "")
    if kind == "loss_of_effectiveness":
        return 1.0 - float(f.remaining)
    if kind == "surface_stuck":
        return None if f.position_rad is None else _share(float(f.position_rad), f.effector)
    if kind in ("surface_hardover", "rudder_hardover"):
        return 1.0
    if kind == "rudder_runaway":
        return _share(float(next(iter(f.targets().values()))), f.rudders[0])
    if kind == "stabiliser_runaway":
        return _share(float(f.target_value), "stabiliser")
    if kind == "engine_separation":
        return float(f.severity)
    return None


def graded_faults(scenario: Any) -> tuple[Any, ...]:
    """The faults of ``scenario`` that have a magnitude the sweep can grade (the others, e.g.
    an engine failure or a hydraulic loss, stay as they are)."""
    return tuple(f for f in scenario.fault_list()
                 if getattr(f, "kind", "") in _GRADED_KINDS and _fault_severity(f) is not None)


def scenario_severity(scenario: Any) -> float | None:
    """The catalogue severity of ``scenario`` (its first graded fault's), ``None`` if none."""
    faults = graded_faults(scenario)
    return _fault_severity(faults[0]) if faults else None


def _limit_towards(name: str, sign: float) -> float:
    e = _effector(name)
    return float(e.max_value if sign >= 0.0 else e.min_value)


def _graded(f: Any, s: float) -> Any:
    """Fault ``f`` at severity ``s``."""
    from ftfc_gym.aircraft import faults as F

    kind = f.kind
    if kind == "loss_of_effectiveness":
        return dataclasses.replace(f, remaining=1.0 - s)
    if kind == "surface_stuck":
        pos = float(f.position_rad)
        return dataclasses.replace(f, position_rad=s * _limit_towards(f.effector, pos))
    if kind == "surface_hardover":
        return F.SurfaceStuck(f.effector, f.onset_s, s * _limit_towards(f.effector, f.direction))
    if kind == "rudder_hardover":
        limit = min(abs(_limit_towards(n, f.direction)) for n in f.rudders)
        return F.RudderRunaway(f.onset_s, math.copysign(s * limit, f.direction), f.rudders)
    if kind == "rudder_runaway":
        target = float(next(iter(f.targets().values())))
        limit = min(abs(_limit_towards(n, target)) for n in f.rudders)
        return dataclasses.replace(f, target_rad=math.copysign(s * limit, target))
    if kind == "stabiliser_runaway":
        target = float(f.target_value)
        return dataclasses.replace(f, target_rad=s * _limit_towards("stabiliser", target))
    return dataclasses.replace(f, severity=s)  # engine_separation


def graded_scenarios() -> tuple[str, ...]:
    """The fixed catalogue scenarios with a graded failure (what ``--over severity`` takes)."""
    from ftfc_gym.envs.scenarios import get_scenario
    from ftfc_gym.evaluation.compare import fixed_scenarios

    return tuple(n for n in fixed_scenarios() if graded_faults(get_scenario(n)))


def _check(parameter: str, scenario_name: str) -> Any:
    from ftfc_gym.envs.scenarios import Scenario, get_scenario
    from ftfc_gym.evaluation.compare import fixed_scenarios

    if parameter not in SWEEP_PARAMETERS:
        raise SweepError(f"--over {parameter!r}: unknown parameter; valid choices: "
                         f"{list(SWEEP_PARAMETERS)}")
    names = fixed_scenarios()
    if scenario_name not in names:
        raise SweepError(f"--scenario {scenario_name!r}: not a fixed catalogue scenario; "
                         f"valid choices: {names}")
    sc = get_scenario(scenario_name)
    assert isinstance(sc, Scenario), "fixed scenarios are Scenario objects"
    if parameter == "severity" and not graded_faults(sc):
        raise SweepError(f"--scenario {scenario_name!r} has no graded failure to sweep over "
                         f"severity; scenarios that have one: {list(graded_scenarios())}")
    return sc


def scenario_at(scenario: Any, parameter: str, value: float) -> Any:
    """``scenario`` with ``parameter`` set to ``value`` (severity in [0, 1]; airspeed in kt
    CAS, the condition's Mach dropped)."""
    if parameter == "severity":
        if not 0.0 <= value <= 1.0:
            raise SweepError(f"severity {value!r} outside [0, 1]")
        graded = {id(f) for f in graded_faults(scenario)}
        faults = tuple(_graded(f, value) if id(f) in graded else f
                       for f in scenario.fault_list())
        return scenario.replace(faults=faults)
    if parameter == "airspeed":
        fc = scenario.flight_condition.replace(mach=None, vcas_kts=float(value))
        return scenario.replace(condition=fc)
    raise SweepError(f"unknown parameter {parameter!r}; valid choices: {list(SWEEP_PARAMETERS)}")


def _own_airspeed(scenario: Any) -> float:
    """The calibrated airspeed of ``scenario``'s condition, kt (to 0.1 kt)."""
    from ftfc_gym.aircraft.atmosphere import vcas_from_mach
    from ftfc_gym.units import KT

    fc = scenario.flight_condition
    own = (fc.vcas_kts if fc.vcas_kts is not None
           else vcas_from_mach(fc.mach_number, fc.altitude_m) / KT)
    return round(float(own), 1)


def _range(scenario: Any, parameter: str) -> tuple[float, float]:
    """(easy end, hard end) of the sweep by default."""
    if parameter == "severity":
        return 0.0, 1.0
    from ftfc_gym.aircraft.conditions import VCAS_RANGE_KTS

    if scenario.name in AIRSPEED_RANGES_KTS:
        return AIRSPEED_RANGES_KTS[scenario.name]
    return _own_airspeed(scenario), float(VCAS_RANGE_KTS[0])


def sweep_range(scenario: str, parameter: str,
                value_range: Sequence[float] | None = None) -> tuple[float, float]:
    """(easy end, hard end) of a sweep of catalogue ``scenario`` over ``parameter``: the given
    ``value_range`` (checked: severity within [0, 1], airspeed within
    :data:`~ftfc_gym.aircraft.conditions.VCAS_RANGE_KTS`, two different values, the easy one
    first), else the default (module docstring).

    Raises:
        SweepError: an unknown parameter or scenario, or a bad ``value_range``.
    """
    sc = _check(parameter, scenario)
    if value_range is None:
        return _range(sc, parameter)
    from ftfc_gym.aircraft.conditions import VCAS_RANGE_KTS

    try:
        vals = [float(v) for v in value_range]
    except (TypeError, ValueError):
        vals = []  # refused below
    lo, hi = (0.0, 1.0) if parameter == "severity" else VCAS_RANGE_KTS
    # harder is up for severity, down (slower) for airspeed
    step = 1.0 if parameter == "severity" else -1.0
    if (len(vals) != 2 or not all(math.isfinite(v) and lo <= v <= hi for v in vals)
            or (vals[1] - vals[0]) * step <= 0.0):
        order = "lower then higher" if parameter == "severity" else "faster then slower"
        raise SweepError(f"--range {list(value_range)}: give two values EASY HARD within "
                         f"[{lo:g}, {hi:g}] for {parameter}, the easy end first ({order})")
    return vals[0], vals[1]


# --------------------------------------------------------------------------------------------
# the search
# --------------------------------------------------------------------------------------------

def bisect_breaking_point(passes: Callable[[float], bool], easy: float, hard: float, *,
                          tolerance: float, max_evaluations: int = MAX_EVALUATIONS,
                          grid: int = GRID_POINTS) -> dict[str, Any]:
    """Search ``[easy, hard]`` for the easiest value at which ``passes`` is False.

    A coarse grid of ``grid`` values (ends included) first, then bisection of the first
    pass-to-fail bracket from the easy end, within ``max_evaluations`` calls in all.

    Returns:
        ``{"breaking_point", "last_passing", "resolution", "non_monotone", "evaluated"}``:
        the easiest failing value (``None`` when every value passed), the hardest passing
        value easier than it (``None`` when the easy end fails), their distance, the passing
        values harder than the breaking point, and value -> passed in the order flown.
    """
    if max_evaluations < 2:
        raise ValueError(f"max_evaluations must be >= 2 (both ends), got {max_evaluations}")
    if not (math.isfinite(tolerance) and tolerance > 0.0):
        raise ValueError(f"tolerance must be > 0, got {tolerance!r}")
    seen: dict[float, bool] = {}

    def ask(v: float) -> bool:
        v = float(v)
        if v not in seen:
            seen[v] = bool(passes(v))
        return seen[v]

    n = max(2, min(grid, max_evaluations))
    for v in np.linspace(easy, hard, n):
        ask(round(float(v), 6))
    ordered = sorted(seen, key=lambda v: abs(v - easy))
    first_fail = next((v for v in ordered if not seen[v]), None)
    if first_fail is not None:
        easier = [v for v in ordered if abs(v - easy) < abs(first_fail - easy)]
        lo: float | None = easier[-1] if easier else None
        hi = first_fail
        while lo is not None and abs(hi - lo) > tolerance and len(seen) < max_evaluations:
            mid = round(0.5 * (lo + hi), 6)
            if mid in (lo, hi):
                break
            if ask(mid):
                lo = mid
            else:
                hi = mid
        ordered = sorted(seen, key=lambda v: abs(v - easy))
        first_fail = next(v for v in ordered if not seen[v])
    if first_fail is None:
        return {"breaking_point": None, "last_passing": ordered[-1], "resolution": None,
                "non_monotone": [], "evaluated": dict(seen)}
    easier = [v for v in ordered if abs(v - easy) < abs(first_fail - easy)]
    last = easier[-1] if easier else None
    harder_passing = [v for v in ordered if abs(v - easy) > abs(first_fail - easy) and seen[v]]
    return {"breaking_point": first_fail, "last_passing": last,
            "resolution": None if last is None else abs(first_fail - last),
            "non_monotone": harder_passing, "evaluated": dict(seen)}


# --------------------------------------------------------------------------------------------
# flying the values
# --------------------------------------------------------------------------------------------

def judged_passed(report: Any, judge: str) -> bool:
    """Whether an episode's assessment ``report`` passes under ``judge`` (one of
    :data:`JUDGES`): ``"all"`` every criterion; ``"control"`` the episode survived and kept
    every envelope criterion (load factor, angle of attack, airspeed, Mach, bank, pitch,
    ground), whatever its tracking: the aircraft stayed under control."""
    if judge == "all":
        return bool(report.passed)
    return bool(report.under_control)


def _fly(policy: str, env_id: str, scenario: Any, seed: int,
         env_kwargs: Mapping[str, Any], judge: str = "all") -> tuple[bool, float, bool | None]:
    """One episode of ``scenario`` flown by ``policy``: (passed under ``judge``, mean nMAE,
    whether it started from a trim: the reset's ``info["start_trim"]["feasible"]``, ``None``
    if not given)."""
    from ftfc_gym.assessment import assess
    from ftfc_gym.evaluation.episode import assessment_limits, assessment_task, make_env
    from ftfc_gym.evaluation.policies import make_policy

    env = make_env(env_id, scenario, env_kwargs)
    try:
        pol = make_policy(policy, env, None)
        obs, info = env.reset(seed=seed)
        start_trim = info.get("start_trim")
        feasible = None if not isinstance(start_trim, Mapping) else bool(
            start_trim.get("feasible"))
        reset = getattr(pol, "reset", None)
        if callable(reset):
            reset()
        state: Any = None
        start = np.ones((1,), dtype=bool)
        done = False
        while not done:
            action, state = pol.predict(obs, state=state, episode_start=start,
                                        deterministic=True)
            start = np.zeros((1,), dtype=bool)
            obs, _, terminated, truncated, _ = env.step(action)
            done = bool(terminated or truncated)
        report = assess(env.unwrapped.trajectory(), assessment_task(env),
                        limits=assessment_limits(env))
    finally:
        env.close()
    return (judged_passed(report, judge), float(report.metrics.get("nmae_mean", math.nan)),
            feasible)


def _evaluate_value(policy: str, env_id: str, scenario: Any, parameter: str, value: float,
                    seed: int, episodes: int, env_kwargs: Mapping[str, Any],
                    judge: str = "all") -> SweepPoint:
    try:
        sc = scenario_at(scenario, parameter, value)
        results = [_fly(policy, env_id, sc, seed + k, env_kwargs, judge)
                   for k in range(episodes)]
    except (ValueError, RuntimeError) as exc:  # no trim, or a condition outside the model
        return SweepPoint(value=value, passed=False, passes=0, episodes=episodes,
                          error=f"{type(exc).__name__}: {exc}")
    n_pass = sum(p for p, _, _ in results)
    nmae = [m for _, m, _ in results if math.isfinite(m)]
    starts = [f for _, _, f in results]
    return SweepPoint(value=value, passed=n_pass == episodes, passes=n_pass,
                      episodes=episodes, nmae_mean=float(np.mean(nmae)) if nmae else None,
                      start_feasible=None if None in starts else all(starts))


def _settings(policy: str, scenario: str, parameter: str, seed: int, episodes: int,
              env_kwargs: Mapping[str, Any], judge: str = "all") -> dict[str, Any]:
    out = {"policy": policy, "scenario": scenario, "over": parameter, "seed": seed,
           "episodes": episodes, "env_kwargs": dict(env_kwargs)}
    if judge != "all":  # the settings of an all-criteria sweep keep their old form
        out["judge"] = judge
    return out


def _resumed(path: Path | None, settings: Mapping[str, Any]) -> dict[float, SweepPoint]:
    if path is None or not path.is_file():
        return {}
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise SweepError(f"--json {str(path)!r} exists but is not a sweep's JSON ({exc}); "
                         "give another path or remove it") from None
    mine = {k: old.get(k) for k in settings}
    judged = old.get("judge", "all")  # a sweep of every criterion stores no judge
    if mine != dict(settings) or judged != settings.get("judge", "all"):
        raise SweepError(f"--json {str(path)!r} holds a sweep with other settings "
                         f"({mine}); give another path or remove it to sweep {dict(settings)}")
    return {float(p["value"]): SweepPoint(**p) for p in old.get("points", [])}


def _plant_version(env_kwargs: Mapping[str, Any]) -> str:
    from ftfc_gym.aircraft.plant_model import DEFAULT_PLANT_VERSION

    pv = env_kwargs.get("plant_version", DEFAULT_PLANT_VERSION)
    return str(pv if isinstance(pv, str) else getattr(pv, "version", pv))


def sweep(policy: str, scenario: str, over: str, json_path: str | Path | None = None, *,
          seed: int = 0, episodes: int = 1, env_kwargs: Mapping[str, Any] | None = None,
          env_id: str | None = None, max_evaluations: int = MAX_EVALUATIONS,
          disturbances: bool = True, progress: Callable[[SweepPoint], None] | None = None,
          value_range: Sequence[float] | None = None, judge: str = "all") -> dict[str, Any]:
    """Find the breaking point of ``policy`` on catalogue ``scenario`` over ``over``.

    Args:
        policy: policy spec (``ndi-mpc``, ``sac:PATH``, ...).
        scenario: a fixed catalogue scenario (with a graded failure for ``severity``).
        over: one of :data:`SWEEP_PARAMETERS`.
        json_path: where the result is written after every value (and read from to resume);
            ``None``: not written.
        seed: first episode seed; episodes use ``seed .. seed + episodes - 1``.
        episodes: episodes per value (>= 1); a value passes when all of them pass.
        env_kwargs: extra ``gym.make`` keywords (``plant_version``, ...), over the campaign
            turbulence and sensor noise when ``disturbances``.
        env_id: the env (default: the scenario's, as ``evaluate``).
        max_evaluations: bound on the values flown (>= 2).
        disturbances: fly in the campaign disturbances, as ``evaluate``.
        progress: called with every value flown.
        value_range: (easy end, hard end) of the search; ``None``: the default
            (:func:`sweep_range`).
        judge: what makes an episode pass, one of :data:`JUDGES` (:func:`judged_passed`):
            ``"all"`` every criterion, ``"control"`` survival inside the flight envelope (the
            lowest controllable airspeed of the El Al approach).

    Returns:
        the sweep's JSON: the settings, ``plant_version``, ``range`` (easy and hard end),
        ``scenario_value`` (the catalogue scenario's own value), ``points`` (each ``value``,
        ``passed``, ``passes``, ``episodes``, ``nmae_mean``, ``error``, ``start_feasible``),
        ``breaking_point``, ``last_passing``, ``resolution``, ``non_monotone``,
        ``passing_rule``.

    Raises:
        SweepError: an unknown parameter or scenario, a scenario without a graded failure,
            ``episodes`` < 1, a bad ``value_range``, or a ``json_path`` holding another
            sweep; before anything flies.
    """
    from ftfc_gym.controllers.registry import check_policy_spec
    from ftfc_gym.envs.factory import check_make_keywords
    from ftfc_gym.evaluation.compare import campaign_env_kwargs, default_env_id, write_json

    if isinstance(episodes, bool) or int(episodes) != episodes or episodes < 1:
        raise SweepError(f"--episodes {episodes!r}: give an integer >= 1")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise SweepError(f"--seed {seed!r}: give an integer >= 0")
    if judge not in JUDGES:
        raise SweepError(f"--judge {judge!r}: valid choices: {list(JUDGES)}")
    sc = _check(over, scenario)
    check_policy_spec(policy)
    kwargs = campaign_env_kwargs(env_kwargs, disturbances)
    try:
        check_make_keywords(kwargs)
    except TypeError as exc:
        raise SweepError(str(exc)) from None
    env = env_id or default_env_id(scenario)
    settings = _settings(policy, scenario, over, int(seed), int(episodes), env_kwargs or {},
                         judge)
    path = Path(json_path) if json_path is not None else None
    points = _resumed(path, settings)
    easy, hard = sweep_range(scenario, over, value_range)
    own = scenario_severity(sc) if over == "severity" else _own_airspeed(sc)
    own = None if own is None else round(float(own), 6)

    def document(search: Mapping[str, Any] | None) -> dict[str, Any]:
        doc: dict[str, Any] = {
            **settings, "env_id": env, "plant_version": _plant_version(kwargs),
            "unit": "-" if over == "severity" else "kt CAS", "range": [easy, hard],
            "scenario_value": own,
            "passing_rule": f"a value passes when all {episodes} episode(s) "
                            + ("pass every criterion" if judge == "all" else
                               "survive inside the flight envelope (every envelope "
                               "criterion and survived)"),
            "points": [points[v].to_dict() for v in sorted(points)]}
        doc.update({k: (search or {}).get(k) for k in
                    ("breaking_point", "last_passing", "resolution")})
        doc["non_monotone"] = list((search or {}).get("non_monotone", []))
        doc["complete"] = search is not None
        return doc

    def passes(v: float) -> bool:
        if v not in points:
            points[v] = _evaluate_value(policy, env, sc, over, v, int(seed), int(episodes),
                                        kwargs, judge)
            if path is not None:
                write_json(path, document(None))
            if progress is not None:
                progress(points[v])
        return points[v].passed

    search = bisect_breaking_point(passes, easy, hard, tolerance=TOLERANCE[over],
                                   max_evaluations=max_evaluations)
    out = document(search)
    if path is not None:
        write_json(path, out)
    return out


def breaking_point_table(sweeps: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The card's breaking-point table from sweep results: ``{"parameter", "policies",
    "scenarios", "cells": {scenario: {policy: {"breaking_point", "last_passing",
    "non_monotone", "scenario_value"}}}}`` (one parameter per table)."""
    params = sorted({str(s["over"]) for s in sweeps})
    if len(params) != 1:
        raise ValueError(f"one parameter per table, got {params}")
    policies = list(dict.fromkeys(str(s["policy"]) for s in sweeps))
    scenarios = list(dict.fromkeys(str(s["scenario"]) for s in sweeps))
    cells: dict[str, dict[str, Any]] = {sc: {} for sc in scenarios}
    for s in sweeps:
        cells[str(s["scenario"])][str(s["policy"])] = {
            k: s.get(k) for k in ("breaking_point", "last_passing", "non_monotone",
                                  "scenario_value", "complete")}
    return {"parameter": params[0], "policies": policies, "scenarios": scenarios,
            "cells": cells}


def _markdown(table: Mapping[str, Any], cell: Callable[[Mapping[str, Any]], str]) -> str:
    """``table`` as markdown, one row per scenario and one column per policy, each cell
    ``cell(c)`` of its entry (``–`` without one) and ``*`` when a harder value passed again."""
    pols = list(table["policies"])
    lines = ["| scenario | " + " | ".join(f"`{p}`" for p in pols) + " |",
             "|---|" + "---|" * len(pols)]
    for sc in table["scenarios"]:
        row = []
        for p in pols:
            c = table["cells"][sc].get(p)
            row.append("–" if c is None else
                       cell(c) + (" *" if c.get("non_monotone") else ""))
        lines.append(f"| {sc} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def breaking_point_markdown(table: Mapping[str, Any]) -> str:
    """The table as markdown: one row per scenario, one column per policy; a cell is the
    breaking point (``passes all`` when every value passed, ``0`` when the easiest failed),
    with ``*`` when a harder value passed again (non-monotone)."""
    def cell(c: Mapping[str, Any]) -> str:
        bp = c["breaking_point"]
        return "passes all" if bp is None else f"{bp:.2f}"

    return _markdown(table, cell)


def lowest_passing_markdown(table: Mapping[str, Any]) -> str:
    """An airspeed table (:func:`breaking_point_table` of ``over="airspeed"`` sweeps) as
    markdown: per scenario and policy the lowest airspeed that passed and the first that
    failed below it, kt CAS (``holds over the range`` when none failed, ``fails at the
    easiest`` when the fastest already failed), ``*`` when a slower value passed again."""
    def cell(c: Mapping[str, Any]) -> str:
        bp, last = c.get("breaking_point"), c.get("last_passing")
        if not c.get("complete", True):
            return "not finished"
        if bp is None:
            return "holds over the range"
        if last is None:
            return f"fails at the easiest ({bp:.0f} kt)"
        return f"{last:.0f} kt (fails at {bp:.0f})"

    return _markdown(table, cell)


def plot_breaking_points(table: Mapping[str, Any], path: str | Path) -> Path:
    """A grouped bar chart of ``table`` (breaking point per scenario and policy; a policy that
    never broke is drawn at the hardest value it passed, hatched) written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pols, scs = list(table["policies"]), list(table["scenarios"])
    width = 0.8 / max(1, len(pols))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(scs)), 4.0))
    for i, p in enumerate(pols):
        xs, hs, hatch = [], [], []
        for j, sc in enumerate(scs):
            c = table["cells"][sc].get(p)
            if c is None:
                continue
            bp = c["breaking_point"]
            xs.append(j + i * width)
            hs.append(float(c["last_passing"] if bp is None else bp))
            hatch.append(bp is None)
        bars = ax.bar(xs, hs, width, label=p)
        for b, h in zip(bars, hatch, strict=True):
            if h:
                b.set_hatch("//")
    ax.set_xticks([j + 0.4 - 0.5 * width for j in range(len(scs))], scs, rotation=30,
                  ha="right")
    ax.set_ylabel(f"breaking point ({table['parameter']})")
    ax.legend(fontsize="small")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
