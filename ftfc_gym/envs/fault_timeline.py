"""The episode's timeline of failures: which faults are active when (the onset bookkeeping
beside the :class:`~ftfc_gym.aircraft.fault_layer.FaultLayer` that applies them to the
commands) and when the FDI report the controller sees changes.

A fault starts at the first control step whose start time reaches its onset, except in a
damaged start (``Scenario.start="trimmed-damaged"``): there the faults of t = 0 are started at
the reset, before the trim (:meth:`FaultTimeline.start_at_reset`), so the episode's first step
finds them already in place and nothing changes at t = 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ftfc_gym.assessment.trajectory import Event
from ftfc_gym.envs.fdi_codec import report_changed

__all__ = ["FaultTimeline", "FdiTracker", "fault_timeline", "fdi_tracker", "start_failures"]


class FaultTimeline:
    """The faults of an episode in onset order.

    Args:
        faults: the scenario's faults (objects with ``onset_s``, s).
        layer: the fault layer applying them (its ``truth(t)`` is the true failure state).
        events: the episode's event list; a ``fault_onset`` event is appended at each onset.

    Attributes:
        active: the faults whose onset has passed, in onset order.
        truth: the fault layer's true state at the last change (what the FDI model sees).
    """

    def __init__(self, faults: Sequence[Any], layer: Any, events: list[Event]) -> None:
        self.faults = tuple(faults)
        self.layer = layer
        self._events = events
        self._onsets = sorted((float(f.onset_s), i) for i, f in enumerate(self.faults))
        self._next = 0
        self.active: tuple[Any, ...] = ()
        self.truth: Any = layer.truth(0.0)

    @property
    def pending(self) -> bool:
        """Some fault has not started yet."""
        return self._next < len(self._onsets)

    def apply(self, t: float, commands: Any) -> Any:
        """The effector ``commands`` (``EFFECTORS`` order) after the faults at ``t`` (s); the
        faults whose onset has come are started."""
        out = self.layer.apply(t, commands)
        if self.pending:
            self.update(t)
        return out

    def start_at_reset(self, commands: Any) -> None:
        """Start the faults whose onset is t = 0 now, before the episode's first step (a
        damaged start): the fault layer performs their onsets on the plant as it stands, the
        effectors at ``commands`` (``EFFECTORS`` order, physical units, e.g. the healthy
        trim), a ``fault_onset`` event at t = 0 is recorded for each and :attr:`active` holds
        them. The first step's :meth:`apply` at t = 0 then starts nothing again."""
        self.layer.apply(0.0, commands)
        self.update(0.0)

    def refresh(self, commands: Any) -> None:
        """Let the fault layer see the plant's current state (after the re-trim of a damaged
        start) with the effectors at ``commands``: the effects that depend on the flow
        (float angles, the reconstructed damage) and :attr:`truth` are brought up to date;
        no fault starts."""
        self.layer.apply(0.0, commands)
        self.truth = self.layer.truth(0.0)

    def update(self, t: float) -> None:
        """Start every fault whose onset is at or before ``t`` (s)."""
        onsets = self._onsets
        changed = False
        while self._next < len(onsets) and onsets[self._next][0] <= t:
            onset, i = onsets[self._next]
            self._next += 1
            self._events.append(Event(onset, "fault_onset", repr(self.faults[i])))
            changed = True
        if changed:
            self.active = tuple(self.faults[i] for _, i in onsets[:self._next])
            self.truth = self.layer.truth(t)


class FdiTracker:
    """The FDI report the controller has, and when what the ``fdi`` key shows changes.

    Args:
        model: the FDI model (``report(t, truth)``), or ``None`` without faults or FDI.
        report: the report at the episode start.
        events: the episode's event list; an ``fdi_report`` event is appended at each change.
    """

    def __init__(self, model: Any, report: Any, events: list[Event]) -> None:
        self.model = model
        self.report = report
        self._events = events
        self.info: dict[str, Any] | None = None
        """The dict form of the report when it changed at the last update, else ``None``."""

    def update(self, t: float, truth: Any) -> bool:
        """Ask the model for its report at ``t`` (s); True if what it shows changed."""
        report, old = self.model.report(t, truth), self.report
        self.report = report
        if not report_changed(report, old):
            self.info = None
            return False
        self.info = report.to_dict()
        self._events.append(Event(t, "fdi_report", "the FDI report changed"))
        return True


def fault_timeline(plant: Any, scenario: Any, trim: Any, events: list[Event]
                   ) -> FaultTimeline | None:
    """The fault timeline of an episode of ``scenario`` on the trimmed ``plant`` (``trim``: its
    :class:`~ftfc_gym.aircraft.trim.TrimResult`, the healthy trim), ``None`` without faults;
    no fault has started yet."""
    from ftfc_gym.aircraft.fault_layer import FaultLayer
    from ftfc_gym.aircraft.faults import FaultSchedule

    faults = scenario.fault_list()
    if not faults:
        return None
    layer = FaultLayer(plant, FaultSchedule(faults=faults))
    layer.reset(trim.engines_running)
    return FaultTimeline(faults, layer, events)


def fdi_tracker(scenario: Any, timeline: FaultTimeline | None, events: list[Event],
                known_at_reset: bool = False) -> FdiTracker:
    """The FDI tracker of an episode of ``scenario`` with ``timeline``. In FDI mode ``none``
    the report is ``None``; without faults it stays the nominal one. With
    ``known_at_reset`` (a damaged start: the faults of t = 0 are old) a ``delayed`` FDI has
    already reported the truth at the reset, which is its baseline; otherwise the baseline is
    the nominal report."""
    from ftfc_gym.aircraft.fdi_model import FdiModel
    from ftfc_gym.aircraft.fdi_report import FdiReport

    observed = scenario.fdi_mode != "none"
    nominal = FdiReport.nominal(scenario.flight_condition.weight_lb)
    fdi = FdiTracker(None, nominal if observed else None, events)
    if timeline is None or not observed:
        return fdi
    fdi.model = FdiModel(mode=scenario.fdi_mode, latency_s=scenario.fdi_latency_s)
    fdi.model.reset(timeline.truth if known_at_reset else nominal)
    fdi.report = fdi.model.report(0.0, timeline.truth)
    return fdi


def start_failures(plant: Any, scenario: Any, trim: Any, events: list[Event]
                   ) -> tuple[FaultTimeline | None, FdiTracker]:
    """The fault timeline (``None`` without faults) and FDI tracker of an episode of
    ``scenario`` on the trimmed ``plant`` (``trim``: its
    :class:`~ftfc_gym.aircraft.trim.TrimResult`), every fault still to start at its onset
    (:func:`fault_timeline`, :func:`fdi_tracker`)."""
    timeline = fault_timeline(plant, scenario, trim, events)
    return timeline, fdi_tracker(scenario, timeline, events)
