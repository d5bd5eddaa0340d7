"""Combined and manoeuvre-time failures of the catalogue.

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

from ftfc_gym.guidance import BodyRateReference, Constant, Doublet, joosten_2008_rate_reference

_DEG = math.pi / 180.0

COMBINATION_ONSET_S = 10.0
"""Fault onset of the combination scenarios, s (as the rest of the catalogue)."""

ROLL_DOUBLET = Doublet(2.5 * _DEG, start_s=14.0, half_period_s=4.0, rise_s=1.0)
"""The roll-rate doublet flown after the fault: the pitch-rate doublet of Joosten et al. (2008)
(2.5 deg/s, 4 s each way, 1 s cosine edges) on the roll axis, from t = 14 s (project default).
A faster 5 deg/s doublet with 0.5 s edges was tried first and rejected: the healthy aircraft
(``nominal-roll``) could not follow it (hold-error ratio 0.59 for ``conventional`` and 0.62
for ``ndi-mpc``: the roll response lags the 0.5 s edges by more than a second)."""


#: Flight conditions at which the single-rudder hard-over is flown besides FC5 (NASA CR-2144
#: Table IX-3): low speed with flaps, sea level clean, higher Mach, high altitude.
ENVELOPE_CONDITIONS = {"FC2": "power approach, flaps 20, sea level, Mach 0.25",
                       "FC3": "clean, sea level, Mach 0.45",
                       "FC6": "clean, 20,000 ft, Mach 0.65",
                       "FC8": "clean, 40,000 ft, Mach 0.7"}


def roll_after_fault() -> BodyRateReference:
    """The paper's pitch-rate doublet at 2 s and :data:`ROLL_DOUBLET` after the fault."""
    paper = joosten_2008_rate_reference()
    return BodyRateReference(p=ROLL_DOUBLET, q=paper.q, r=Constant(0.0))


def combination_scenarios(faults: Callable[..., Callable[[], tuple[Any, ...]]],
                          sc: Callable[..., Callable[[], Any]]
                          ) -> dict[str, Callable[[], Any]]:
    """The combination scenarios, built with the catalogue's ``faults`` and ``sc`` helpers."""
    t0 = COMBINATION_ONSET_S
    ailerons = ("aileron_left_outboard", "aileron_left_inboard", "aileron_right_inboard",
                "aileron_right_outboard")
    upper = ("rudder_upper",)
    return {
        "nominal-roll": sc(
            "nominal-roll", "FC5, no fault, the pitch-rate doublet at 2 s and the "
            "2.5 deg/s roll-rate doublet at 14 s: the manoeuvre of the roll scenarios flown "
            "healthy", task="rate", condition="FC5", duration_s=30.0,
            reference=roll_after_fault()),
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
            "then the 2.5 deg/s roll-rate doublet at 14 s (a failure during a manoeuvre)",
            task="rate", condition="FC5", duration_s=30.0, reference=roll_after_fault(),
            fault_fn=faults(("RudderHardover", (t0, 1, upper)))),
        "aileron-loe-70-roll": sc(
            "aileron-loe-70-roll", "FC5, every aileron keeps 30 % of its effectiveness from "
            "t = 10 s (Dally & van Kampen 2022), then the 2.5 deg/s roll-rate doublet at "
            "14 s", task="rate", condition="FC5", duration_s=30.0,
            reference=roll_after_fault(),
            fault_fn=faults(*(("LossOfEffectiveness", (e, t0, 0.3)) for e in ailerons))),
        "aileron-loe-30-roll": sc(
            "aileron-loe-30-roll", "FC5, every aileron keeps 70 % of its effectiveness from "
            "t = 10 s, then the 2.5 deg/s roll-rate doublet at 14 s (the lighter grade of "
            "aileron-loe-70-roll)", task="rate", condition="FC5", duration_s=30.0,
            reference=roll_after_fault(),
            fault_fn=faults(*(("LossOfEffectiveness", (e, t0, 0.7)) for e in ailerons))),
        "aileron-hardover-hydraulic-loss-2-4": sc(
            "aileron-hardover-hydraulic-loss-2-4", "FC5, the left inboard aileron hard over to "
            "+20 deg and hydraulic systems 2 and 4 lost at t = 10 s (the right inboard "
            "aileron, on 2 and 4, sticks where it is; the outboard ailerons are locked out with "
            "the flaps up), then the 2.5 deg/s roll-rate doublet at 14 s", task="rate",
            condition="FC5", duration_s=30.0, reference=roll_after_fault(),
            fault_fn=faults(("SurfaceHardover", ("aileron_left_inboard", t0, 1)),
                            ("HydraulicLoss", ((2, 4), t0)))),
        **{f"rudder-hardover-{fc.lower()}": sc(
            f"rudder-hardover-{fc.lower()}", f"{fc} ({what}), the upper rudder hard over to "
            "+25 deg at t = 10 s; the lower rudder still works (rudder-hardover across the "
            "envelope)", task="rate", condition=fc, duration_s=30.0,
            fault_fn=faults(("RudderHardover", (t0, 1, upper))))
           for fc, what in ENVELOPE_CONDITIONS.items()},
        "hydraulic-loss-1-4-fc6": sc(
            "hydraulic-loss-1-4-fc6", "FC6 (20,000 ft, Mach 0.65, trim angle of attack 2.5 deg), "
            "hydraulic systems 1 and 4 lost at t = 10 s: the elevators float and the "
            "stabiliser (systems 2 and 3) is the only pitch effector left", task="rate",
            condition="FC6", duration_s=30.0,
            fault_fn=faults(("HydraulicLoss", ((1, 4), t0)))),
        "rudders-jammed-engine-out": sc(
            "rudders-jammed-engine-out", "FC5, both rudders jam at 0 deg and engine 1 (left "
            "outboard) fails at t = 10 s: the asymmetric thrust must be held without a "
            "rudder", task="rate", condition="FC5", duration_s=30.0,
            fault_fn=faults(("RudderRunaway", (t0, 0.0)), ("EngineFailure", (1, t0)))),
        "rudders-runaway-5": sc(
            "rudders-runaway-5", "FC5, both rudders run away to +5 deg at t = 10 s (the "
            "lightest grade of the two-rudder runaway)", task="rate", condition="FC5",
            duration_s=30.0, fault_fn=faults(("RudderRunaway", (t0, 5 * _DEG)))),
    }


__all__ = ["COMBINATION_ONSET_S", "ROLL_DOUBLET", "combination_scenarios",
           "roll_after_fault"]
