"""GARTEUR-style assessment of recorded flights: trajectories -> metrics -> criteria -> reports.

Pure numpy (plus PyYAML for the criteria file and, lazily, matplotlib for plots). This package
knows nothing of Gymnasium, JSBSim or controllers and imports no other ``ftfc_gym`` subpackage
(only the package root's dependency-free ``ftfc_gym._config`` and ``ftfc_gym.units``).

Typical use::

    from ftfc_gym.assessment import Trajectory, assess, render_markdown_table
    report = assess(trajectory, task="altitude_change")
    report.passed, report.to_dict()
    print(render_markdown_table([("NDI+MPC", report)]))

The criteria (limits, sources) are data: ``ftfc_gym/assessment/data/criteria.yaml``.
"""

from ftfc_gym.assessment.criteria import (
    CATEGORIES,
    TASK_TYPES,
    CriteriaError,
    Criterion,
    criteria_for_task,
    load_criteria,
)
from ftfc_gym.assessment.limits import AssessmentLimits
from ftfc_gym.assessment.markdown import render_markdown_table
from ftfc_gym.assessment.report import AssessmentError, CriterionResult, Report, assess
from ftfc_gym.assessment.trajectory import (
    EVENT_KINDS,
    Event,
    MissingChannelError,
    Trajectory,
    TrajectoryError,
)

__all__ = [
    "CATEGORIES",
    "EVENT_KINDS",
    "TASK_TYPES",
    "AssessmentError",
    "AssessmentLimits",
    "CriteriaError",
    "Criterion",
    "CriterionResult",
    "Event",
    "MissingChannelError",
    "Report",
    "Trajectory",
    "TrajectoryError",
    "assess",
    "criteria_for_task",
    "load_criteria",
    "render_markdown_table",
]
