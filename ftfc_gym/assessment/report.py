"""Assess one trajectory against the criteria of its task: metrics plus pass/fail results."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ftfc_gym.assessment.criteria import (
    COMPARISONS,
    TASK_TYPES,
    UNIT_SUFFIXES,
    Criterion,
    load_criteria,
)
from ftfc_gym.assessment.evaluators import CRITERION_METRICS, height
from ftfc_gym.assessment.limits import AssessmentLimits
from ftfc_gym.assessment.markdown import render_markdown_table
from ftfc_gym.assessment.metrics import summary_metrics, violation_steps
from ftfc_gym.assessment.qlc import assess_qlc
from ftfc_gym.assessment.trajectory import MissingChannelError, Trajectory

__all__ = ["AssessmentError", "CriterionResult", "Report", "assess", "render_markdown_table"]

_DISPLAY_FACTORS = {unit: factor for factor, unit in UNIT_SUFFIXES.values()}
"""Display unit -> its size in SI (``deg`` -> pi / 180)."""


class AssessmentError(ValueError):
    """A trajectory lacks what a criterion needs; the message names criterion and channel."""


def _json_number(value: Any) -> Any:
    if value is None or isinstance(value, (bool, np.bool_)):
        return None if value is None else bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (int, float, np.integer, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


@dataclass(frozen=True)
class CriterionResult:
    """The outcome of one criterion.

    Attributes:
        name: criterion name.
        value: metric value in SI units, ``None`` if the event never happened (e.g. never
            settled); such a value fails.
        limit: limit in SI units (resolved from the caller's limits for ``limit_from``).
        passed: whether ``value <comparison> limit`` holds.
        source: where the limit comes from.
        comparison: the comparison operator.
        category: the criterion's category.
        display_unit: unit for human-readable output (``""``: SI).
    """

    name: str
    value: float | None
    limit: float
    passed: bool
    source: str
    comparison: str = "<="
    category: str = "manoeuvre"
    display_unit: str = ""

    def to_dict(self) -> dict[str, Any]:
        """``{"name", "value", "limit", "passed", "source", "display_unit", "value_display",
        "limit_display"}``, JSON-serialisable (NaN -> null): ``value`` and ``limit`` in SI,
        the ``*_display`` pair in ``display_unit`` (deg, kt, ... as reports show them)."""
        factor = _DISPLAY_FACTORS.get(self.display_unit, 1.0)
        value, limit = _json_number(self.value), _json_number(self.limit)
        return {"name": self.name, "value": value, "limit": limit,
                "passed": bool(self.passed), "source": self.source,
                "display_unit": self.display_unit,
                "value_display": None if value is None else value / factor,
                "limit_display": None if limit is None else limit / factor}


@dataclass(frozen=True)
class Report:
    """Assessment of one trajectory.

    Attributes:
        task: task type assessed.
        metrics: flat metric dictionary (see
            :func:`~ftfc_gym.assessment.metrics.summary_metrics`) plus
            ``constraint_violation_steps``, the number of samples violating at least one
            envelope criterion, and the quantitative loss-of-control measure
            (:mod:`~ftfc_gym.assessment.qlc`: ``qlc/<envelope>_s``,
            ``qlc_envelopes_exceeded``, ``qlc_max_simultaneous``, ``qlc_loss_of_control``)
            when the trajectory records its channels.
        criteria: results of the applicable criteria, in criteria-file order.
        not_applicable: names of criteria that apply to the task but could not be evaluated on
            this trajectory (no fault for a recovery criterion; no sample below a gate height).
    """

    task: str
    metrics: Mapping[str, Any]
    criteria: tuple[CriterionResult, ...]
    not_applicable: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "metrics", MappingProxyType(dict(self.metrics)))
        object.__setattr__(self, "criteria", tuple(self.criteria))
        object.__setattr__(self, "not_applicable", tuple(self.not_applicable))

    @property
    def passed(self) -> bool:
        """True if every evaluated criterion passed."""
        return all(r.passed for r in self.criteria)

    @property
    def envelope_kept(self) -> bool:
        """True if every evaluated criterion of category ``envelope`` passed (load factor,
        angle of attack, airspeed, Mach, bank, pitch, ground contact in the shipped set)."""
        return all(r.passed for r in self.criteria if r.category == "envelope")

    @property
    def under_control(self) -> bool:
        """True if every evaluated criterion of category ``envelope`` or ``survival`` passed:
        the episode ended without a termination event and kept the envelope, whatever its
        tracking (the ``control`` judge of ``ftfc-gym sweep``)."""
        return all(r.passed for r in self.criteria if r.category in ("envelope", "survival"))

    @property
    def failed(self) -> tuple[str, ...]:
        """Names of the failed criteria."""
        return tuple(r.name for r in self.criteria if not r.passed)

    def result(self, name: str) -> CriterionResult:
        """The result of criterion ``name``; ``KeyError`` lists the evaluated ones."""
        for r in self.criteria:
            if r.name == name:
                return r
        raise KeyError(f"no result for criterion {name!r}; evaluated: "
                       f"{[r.name for r in self.criteria]}; not applicable: "
                       f"{list(self.not_applicable)}")

    def to_dict(self) -> dict[str, Any]:
        """``{"metrics", "criteria", "passed", "task", "not_applicable"}``, JSON-serialisable
        (non-finite numbers become null)."""
        return {
            "metrics": {k: _json_number(v) for k, v in self.metrics.items()},
            "criteria": [r.to_dict() for r in self.criteria],
            "passed": self.passed,
            "task": self.task,
            "not_applicable": list(self.not_applicable),
        }


def _subset(traj: Trajectory, mask: np.ndarray) -> Trajectory:
    return Trajectory(time=traj.time[mask],
                      channels={k: v[mask] for k, v in traj.channels.items()},
                      events=traj.events, meta=dict(traj.meta))


def assess(trajectory: Trajectory, task: str, criteria: Iterable[Criterion] | None = None,
           limits: AssessmentLimits | Mapping[str, Any] | None = None,
           floors: Mapping[str, float] | None = None,
           bands: Mapping[str, float] | None = None) -> Report:
    """Compute the metrics of ``trajectory`` and check the criteria that apply to ``task``.

    An episode that ended early is assessed over the samples that exist; its ``survived``
    criterion fails.

    Args:
        trajectory: the recorded episode (validated first: NaN/inf raise, naming the channel).
        task: one of :data:`~ftfc_gym.assessment.criteria.TASK_TYPES`.
        criteria: criteria to check; ``None`` loads the shipped ``criteria.yaml``.
        limits: aircraft-dependent limits (or a dict for
            :meth:`AssessmentLimits.from_dict`); ``None`` uses the documented defaults.
        floors: nMAE floor overrides per state (SI), for the summary metrics.
        bands: recovery-band overrides per state (SI), for the summary metrics.

    Raises:
        ValueError: unknown task.
        TrajectoryError: a channel holds NaN/inf.
        AssessmentError: a criterion needs a channel the trajectory does not have.
    """
    if task not in TASK_TYPES:
        raise ValueError(f"unknown task type {task!r}; valid: {list(TASK_TYPES)}")
    traj = trajectory.validate()
    if limits is None:
        limits = AssessmentLimits()
    elif isinstance(limits, Mapping):
        limits = AssessmentLimits.from_dict(limits)
    crits = tuple(load_criteria() if criteria is None else criteria)
    metrics: dict[str, Any] = summary_metrics(traj, limits.effector_limits, floors, bands)
    has_fault = bool(traj.events_of("fault_onset"))
    results: list[CriterionResult] = []
    not_applicable: list[str] = []
    violations: list[np.ndarray] = []
    for crit in crits:
        if not crit.applies(task):
            continue
        spec = CRITERION_METRICS[crit.metric]
        try:
            if spec.needs_fault and not has_fault:
                not_applicable.append(crit.name)
                continue
            mask = np.ones(traj.n_samples, dtype=bool)
            sub = traj
            if crit.gate_height is not None:
                mask = height(traj) <= crit.gate_height
                if not np.any(mask):
                    not_applicable.append(crit.name)
                    continue
                sub = _subset(traj, mask)
            value = spec.evaluate(sub, crit.params)
            limit = crit.resolve_limit(limits)
            if crit.category == "envelope" and spec.pointwise is not None:
                signal = spec.pointwise(traj, crit.params)
                ok = COMPARISONS[crit.comparison](signal, limit)
                violations.append(mask & ~np.asarray(ok, dtype=bool))
        except MissingChannelError as exc:
            raise AssessmentError(
                f"criterion {crit.name!r} (metric {crit.metric!r}, task {task!r}) needs channel "
                f"{exc.name!r}; available channels: {list(exc.available)}. Record it, or pass "
                f"criteria without {crit.name!r}."
            ) from None
        results.append(CriterionResult(
            name=crit.name, value=None if value is None else float(value), limit=limit,
            passed=crit.check(value, limit), source=crit.source, comparison=crit.comparison,
            category=crit.category, display_unit=crit.display_unit,
        ))
    metrics["constraint_violation_steps"] = violation_steps(violations)
    qlc = assess_qlc(traj, limits)
    if qlc is not None:
        metrics.update(qlc.metrics())
    return Report(task=task, metrics=metrics, criteria=tuple(results),
                  not_applicable=tuple(not_applicable))
