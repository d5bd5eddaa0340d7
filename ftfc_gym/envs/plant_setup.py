"""Episode set-up of the plant: seeds, the start trim, the failures, start heading, steady
wind, turbulence.

One function, :func:`start_episode`, composes the named set-up steps of
:class:`~ftfc_gym.aircraft.plant.Plant` from the episode's scenario: the env never writes a
JSBSim property itself. A steady wind is *trimmed in*
(:meth:`~ftfc_gym.aircraft.plant.Plant.trim_in_steady_wind`), so the air-relative state is the
calm-air trim and the aircraft drifts with the air mass.

How the episode starts follows the scenario's ``start``
(:data:`~ftfc_gym.envs.scenarios.START_MODES`):

* ``"trimmed-healthy"``: the healthy aircraft trimmed at the condition
  (:func:`~ftfc_gym.aircraft.trim.trim`); every fault starts at its onset during the episode.
* ``"trimmed-damaged"``: the healthy trim first (it gives the positions where surfaces that
  jam or lose their hydraulics stay), then the faults of t = 0 start at the reset
  (:meth:`~ftfc_gym.envs.fault_timeline.FaultTimeline.start_at_reset`) and the damaged
  aircraft is trimmed wings level at the condition's airspeed and flight path with what it has
  left (:func:`~ftfc_gym.aircraft.feasibility.trim_in_place`): the surfaces the episode
  commands (the action's; the others stay where the healthy trim left them) and the throttles
  of the running engines (one common throttle when the env's autothrottle commands them, each
  its own otherwise: the policy's, or held at the trim). Where the thrust does not
  hold the condition's flight path, the flight path is the one it holds (the aircraft descends
  or climbs, wings level). The episode starts from that state: surface positions, thrust,
  attitude, zero body rates and the trim's sideslip. Where no trim exists (below the lowest
  trimmable speed) it starts from the least-residual state at the condition's flight path,
  with the binding effectors at their limits, and diverges at the rate of what is missing.

Either way :attr:`EpisodeStart.info` (the env's ``info["start_trim"]`` at reset) says whether
the start is a trim and what it leaves unbalanced.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ftfc_gym.aircraft.effectors import ENGINE_NAMES
from ftfc_gym.aircraft.geometry import FT, KT
from ftfc_gym.aircraft.trim import TrimResult
from ftfc_gym.assessment.trajectory import Event
from ftfc_gym.envs.disturbances import TURBULENCE_PRESETS
from ftfc_gym.envs.fault_timeline import (
    FaultTimeline,
    FdiTracker,
    fault_timeline,
    fdi_tracker,
    start_failures,
)

__all__ = ["EpisodeStart", "start_episode"]

_FORCE_RESIDUALS = ("udot", "vdot", "wdot")


@dataclass(frozen=True)
class EpisodeStart:
    """What :func:`start_episode` leaves: the start trim, the local frame and the failures.

    Attributes:
        trim: the :class:`~ftfc_gym.aircraft.trim.TrimResult` the episode starts from (the
            damaged one in a ``"trimmed-damaged"`` start).
        geo: the local frame of :meth:`~ftfc_gym.aircraft.plant.Plant.geodetic_origin`.
        faults: the fault timeline (``None`` without faults).
        fdi: the FDI tracker.
        info: ``{"start", "feasible", "residual", "reason", "saturated", "gamma_deg"}``: the
            start mode, whether the start state is a trim within the tolerances, the six body
            accelerations it leaves (``udot``, ``vdot``, ``wdot`` in m/s^2, ``pdot``,
            ``qdot``, ``rdot`` in rad/s^2, body axes), why it is not a trim ("" when it is),
            the effectors at a travel limit in it and its flight-path angle, deg.
    """

    trim: TrimResult
    geo: tuple[float, float, float, float, float, float]
    faults: FaultTimeline | None
    fdi: FdiTracker
    info: dict[str, Any]


def start_episode(plant: Any, scenario: Any, reference: Any, seed: int, events: list[Event],
                  *, effectors: Sequence[Any] = (), autothrottle: bool = False
                  ) -> EpisodeStart:
    """Seed, trim and set up ``plant`` for an episode of ``scenario``: the start of its
    ``start`` mode (module docstring), the start heading and position of an approach
    ``reference``, the steady wind trimmed in, the turbulence of its disturbances (a preset of
    :data:`~ftfc_gym.envs.disturbances.TURBULENCE_PRESETS`), and its failures (``fault_onset``
    and ``fdi_report`` events go to ``events``). ``effectors`` are the action's
    (:class:`~ftfc_gym.aircraft.effectors.Effector` objects) and ``autothrottle`` says
    whether the env's autothrottle commands every engine: a damaged start trims with those."""
    from ftfc_gym.guidance import Approach

    condition, dist = scenario.flight_condition, scenario.disturbances
    plant.seed(seed)
    trim = plant.trim(condition)
    damaged = scenario.start == "trimmed-damaged"
    if damaged:
        controlled = (*(e.name for e in effectors), *(ENGINE_NAMES if autothrottle else ()))
        trim, timeline, fdi, info = _damaged_start(plant, scenario, trim, events, controlled,
                                                   autothrottle)
    offset = (0.0, 0.0)
    if isinstance(reference, Approach):
        init = reference.initial_position()
        offset = (init["north"], init["east"])
        plant.set_heading(init["psi"])
    plant.trim_in_steady_wind(dist.wind_north, dist.wind_east, dist.wind_down)
    if dist.turbulence != "none":
        wind_kt, severity = TURBULENCE_PRESETS[dist.turbulence]
        plant.set_turbulence(wind_kt * KT, severity)
    geo = plant.geodetic_origin(condition.altitude_m, offset)
    if not damaged:
        timeline, fdi = start_failures(plant, scenario, trim, events)
        info = _healthy_info(trim)
    return EpisodeStart(trim, geo, timeline, fdi, info)


def _damaged_start(plant: Any, scenario: Any, healthy: TrimResult, events: list[Event],
                   controlled: Sequence[str], common_throttle: bool
                   ) -> tuple[TrimResult, FaultTimeline | None, FdiTracker, dict[str, Any]]:
    """The faults of t = 0 started on the healthy trim, then the damaged trim in place."""
    from ftfc_gym.aircraft.feasibility import trim_in_place

    timeline = fault_timeline(plant, scenario, healthy, events)
    assert timeline is not None, "a damaged start has faults (Scenario checks it)"
    timeline.start_at_reset(healthy.positions)
    for f in scenario.start_faults():
        if getattr(f, "kind", "") == "engine_failure":  # long failed: spooled down, cut off
            plant.set_engine_cutoff(f.engine, True)
    result, trim = trim_in_place(plant, scenario.start_faults(), healthy,
                                 controlled=controlled, common_throttle=common_throttle,
                                 free_flight_path_if_needed=True)
    timeline.refresh(trim.positions)
    fdi = fdi_tracker(scenario, timeline, events, known_at_reset=True)
    info = {"start": scenario.start, "feasible": result.feasible,
            "residual": dict(result.residuals), "reason": result.reason,
            "saturated": list(result.saturated), "gamma_deg": math.degrees(result.gamma)}
    return trim, timeline, fdi, info


def _healthy_info(trim: TrimResult) -> dict[str, Any]:
    """The start information of a healthy trim (its residuals in SI)."""
    residual = {}
    for key, value in trim.residuals.items():
        name = key.split("-")[0]
        residual[name] = float(value) * (FT if name in _FORCE_RESIDUALS else 1.0)
    return {"start": "trimmed-healthy", "feasible": bool(trim.converged), "residual": residual,
            "reason": "", "saturated": [], "gamma_deg": math.degrees(trim.gamma)}
