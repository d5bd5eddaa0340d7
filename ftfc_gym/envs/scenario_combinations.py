"""Combined and manoeuvre-time failures of the catalogue (issue 12).

Scenarios in which a fixed-gain, ganged classical autopilot runs out of the one surface group it
uses for an axis while the other groups still have authority, which a controller that reads the
FDI report and allocates over every surface can use:

* a rudder hard-over combined with an engine failure on the same side, or flown during a roll
  manoeuvre: the yaw and roll moments exceed the remaining rudder and the ailerons, and the
  differential elevators (the split elevators' rolling moment) are the margin left;
* ailerons that keep 30 % of their effectiveness (Dally & van Kampen 2022) on a roll-rate
  doublet: fixed gains lose 70 % of their loop gain, a reconfiguring controller rescales and
  adds the elevators' rolling moment;
* a stuck surface together with the loss of a hydraulic system.

Every scenario is built with the catalogue's own ``faults`` and ``sc`` helpers
(:mod:`ftfc_gym.envs.scenarios`), so this module imports no scenario type and the catalogue can
import it. Rationale and sources per scenario: ``docs/benchmark-scenarios.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ftfc_gym.guidance import BodyRateReference, Constant, Doublet, Sum, joosten_2008_rate_reference

_DEG = math.pi / 180.0

COMBINATION_ONSET_S = 10.0
"""Fault onset of the combination scenarios, s (as the rest of the catalogue)."""

ROLL_DOUBLET = Doublet(5.0 * _DEG, start_s=14.0, half_period_s=3.0, rise_s=0.5)
"""The roll-rate doublet flown after the fault: 5 deg/s for 3 s each way from t = 14 s with
0.5 s edges (project default: a bank change of 15 deg and back, about half of the 747's
aileron-only roll rate at FC5 in this model, so a healthy aircraft flies it comfortably)."""


def roll_after_fault() -> BodyRateReference:
    """The paper's pitch-rate doublet at 2 s and :data:`ROLL_DOUBLET` after the fault."""
    paper = joosten_2008_rate_reference()
    return BodyRateReference(p=ROLL_DOUBLET, q=paper.q, r=Constant(0.0))


def pitch_and_roll_after_fault() -> BodyRateReference:
    """The paper's pitch-rate doublet at 2 s and again at 14 s, with :data:`ROLL_DOUBLET`."""
    d = joosten_2008_rate_reference().q
    again = Doublet(d.amplitude, start_s=ROLL_DOUBLET.start_s, half_period_s=d.half_period_s,
                    rise_s=d.rise_s)
    return BodyRateReference(p=ROLL_DOUBLET, q=Sum((d, again)), r=Constant(0.0))


def combination_scenarios(faults: Callable[..., Callable[[], tuple[Any, ...]]],
                          sc: Callable[..., Callable[[], Any]]
                          ) -> dict[str, Callable[[], Any]]:
    """The combination scenarios, built with the catalogue's ``faults`` and ``sc`` helpers."""
    t0 = COMBINATION_ONSET_S
    ailerons = ("aileron_left_outboard", "aileron_left_inboard", "aileron_right_inboard",
                "aileron_right_outboard")
    upper = ("rudder_upper",)
    return {
        "rudder-hardover-engine-out": sc(
            "rudder-hardover-engine-out", "FC5, the upper rudder hard over to +25 deg (nose "
            "left) and engine 1 (left outboard, also yawing left) failing at t = 10 s",
            task="rate", condition="FC5", duration_s=30.0,
            fault_fn=faults(("RudderHardover", (t0, 1, upper)), ("EngineFailure", (1, t0)))),
        "rudder-hardover-lower": sc(
            "rudder-hardover-lower", "FC5, the lower rudder hard over to -25 deg (nose right) "
            "at t = 10 s; the upper rudder still works", task="rate", condition="FC5",
            duration_s=30.0,
            fault_fn=faults(("RudderHardover", (t0, -1, ("rudder_lower",))))),
        "rudder-hardover-roll": sc(
            "rudder-hardover-roll", "FC5, the upper rudder hard over to +25 deg at t = 10 s, "
            "then a 5 deg/s roll-rate doublet at 14 s (a failure during a manoeuvre)",
            task="rate", condition="FC5", duration_s=30.0, reference=roll_after_fault(),
            fault_fn=faults(("RudderHardover", (t0, 1, upper)))),
        "aileron-loe-70-roll": sc(
            "aileron-loe-70-roll", "FC5, every aileron keeps 30 % of its effectiveness from "
            "t = 10 s (Dally & van Kampen 2022), then a 5 deg/s roll-rate doublet and the "
            "pitch-rate doublet at 14 s", task="rate", condition="FC5", duration_s=30.0,
            reference=pitch_and_roll_after_fault(),
            fault_fn=faults(*(("LossOfEffectiveness", (e, t0, 0.3)) for e in ailerons))),
        "aileron-hardover-hydraulic-loss": sc(
            "aileron-hardover-hydraulic-loss", "FC5, the left outboard aileron hard over to "
            "+15 deg and hydraulic systems 1 and 3 lost at t = 10 s (the left inboard aileron "
            "sticks where it is), then a 5 deg/s roll-rate doublet at 14 s", task="rate",
            condition="FC5", duration_s=30.0, reference=roll_after_fault(),
            fault_fn=faults(("SurfaceHardover", ("aileron_left_outboard", t0, 1)),
                            ("HydraulicLoss", ((1, 3), t0)))),
        "rudders-runaway-5": sc(
            "rudders-runaway-5", "FC5, both rudders run away to +5 deg at t = 10 s (the "
            "lightest grade of the two-rudder runaway)", task="rate", condition="FC5",
            duration_s=30.0, fault_fn=faults(("RudderRunaway", (t0, 5 * _DEG)))),
    }


__all__ = ["COMBINATION_ONSET_S", "ROLL_DOUBLET", "combination_scenarios",
           "pitch_and_roll_after_fault", "roll_after_fault"]
