"""Per-scenario feasibility: can each failure scenario's damaged aircraft be trimmed, and with
what margin?

For every catalogue scenario with faults (and the fault-free scenarios that no controller
passes), :func:`ftfc_gym.aircraft.feasibility.analyse` trims the plant with the scenario's
faults at full onset at its flight condition, wings level; when that fails, with the flight
path free (the aircraft may descend) and then banked up to 30 deg. The margins are the
remaining attainable angular acceleration per axis; for a body-rate reference the table also
gives the reference's own peak angular acceleration. Writes JSON and the Markdown of
``docs/feasibility.md``::

    PYTHONPATH=. python benchmarks/feasibility.py --plant-version v1 --json feasibility.json \
        --table feasibility-table.md
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ftfc_gym.aircraft.feasibility import FeasibilityResult, analyse
from ftfc_gym.aircraft.plant import Plant
from ftfc_gym.aircraft.uncertainty import apply_perturbation, draw_and_apply
from ftfc_gym.envs.scenarios import SCENARIO_NAMES, Scenario, get_scenario
from ftfc_gym.guidance import BodyRateReference

NO_FAULT_BUT_UNPASSED = ("icing", "approach", "nominal-attitude-full")
"""Fault-free scenarios that no built-in controller passes (analysed too)."""
BANKS_DEG = (5.0, -5.0, 10.0, -10.0, 20.0, -20.0, 30.0, -30.0)

LABELS: dict[str, tuple[str, str]] = {
    "rudder-hardover-both": (
        "shown infeasible",
        "no wings-level or banked trim balances both rudders at +25 deg at FC5: keep it as a "
        "survival case (criteria it can meet: stay within the flight envelope, bounded "
        "sideslip)"),
    "rudders-jam-15": (
        "open challenge",
        "both rudders at -15 deg cannot be trimmed out wings level at FC5, but a steady "
        "sideslip in a 5 deg bank balances them (body rates zero, as the rate task asks)"),
    "stabiliser-runaway-nose-up": (
        "shown infeasible",
        "at full onset (-12 deg) no trim balances the pitch; trims exist down to -10 deg, with "
        "the pitch margin 0.38 at -6, 0.09 at -9 and 0 at -10 deg: at 0.2 deg/s from the "
        "trim's -1.6 deg that is the last 5 s of the 60 s episode, a survival case there"),
    "hydraulic-loss-1-4": (
        "open challenge",
        "trimmable with the floating elevators and the stabiliser; pitch margin below"),
    "icing": ("open challenge", "trimmable with the iced aerodynamics; margins below"),
    "approach": ("open challenge", "no fault: the healthy landing configuration trims"),
    "nominal-attitude-full": (
        "shown infeasible",
        "the reference's 20 deg pitch held for 16 s needs a steady climb near 13 deg at FC5, "
        "beyond the thrust (the trim at that climb fails on udot): keep it as a survival case "
        "or scale the reference (nominal-attitude does)"),
}
"""Labels of the scenarios that no controller passes: (label, why), from this analysis."""


def _reference_need(sc: Scenario) -> dict[str, float] | None:
    """Peak |d/dt| of a body-rate reference's p, q, r, rad/s^2 (``None`` for other tasks)."""
    ref = sc.resolved_reference()
    if not isinstance(ref, BodyRateReference):
        return None
    t = np.arange(0.0, sc.duration_s, 0.01)
    out = {}
    for axis, sig in (("roll", ref.p), ("pitch", ref.q), ("yaw", ref.r)):
        v = np.asarray(sig(t), dtype=float) * np.ones_like(t)
        out[axis] = float(np.max(np.abs(np.diff(v) / 0.01))) if v.size > 1 else 0.0
    return out


def _analyse(plant: Plant, sc: Scenario) -> tuple[FeasibilityResult, str]:
    """The trim (and how it was found: "wings level", "flight path free", "banked N deg")."""
    fc, faults = sc.flight_condition, sc.fault_list()
    if sc.name == "nominal-attitude-full":  # the reference's 20 deg pitch: a steady climb
        fc = fc.replace(name="FC5-climb-13", gamma_deg=13.0)
        r = analyse(fc, faults, plant=plant)
        return r, "climbing 13 deg" if r.feasible else "none"
    r = analyse(fc, faults, plant=plant)
    if r.feasible:
        return r, "wings level"
    r2 = analyse(fc, faults, plant=plant, free_flight_path=True)
    if r2.feasible:
        return r2, "wings level, flight path free"
    for bank in BANKS_DEG:
        r3 = analyse(fc, faults, plant=plant, free_flight_path=True,
                     phi_rad=math.radians(bank))
        if r3.feasible:
            return r3, f"banked {bank:g} deg, flight path free"
    return r, "none"


def run(plant_version: str = "v1", names: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Analyse every failure scenario (or ``names``) on a plant of ``plant_version``."""
    plant = Plant(model=plant_version)
    rng = np.random.default_rng(0)  # (the icing preset has fixed factors: nothing is drawn)
    rows = []
    for name in names or SCENARIO_NAMES:
        sc = get_scenario(name)
        if not isinstance(sc, Scenario):
            continue
        if not sc.fault_list() and name not in NO_FAULT_BUT_UNPASSED:
            continue
        draw_and_apply(plant, sc.aero_uncertainty, rng)
        try:
            r, how = _analyse(plant, sc)
        finally:
            apply_perturbation(plant, None)
        label = LABELS.get(name)
        rows.append({"scenario": name, "trim": how, "result": r.to_dict(),
                     "reference_need_rad_s2": _reference_need(sc),
                     "label": label[0] if label else None,
                     "label_reason": label[1] if label else None})
        print(f"{name}: {how} ({r.reason or 'feasible'})", file=sys.stderr)
    return {"plant_version": plant_version, "scenarios": rows}


def _cell(m: dict[str, Any]) -> str:
    return f"{m['margin']:.2f} (+{m['up_rad_s2']:.3f}/-{m['down_rad_s2']:.3f})"


def markdown(data: dict[str, Any]) -> str:
    """The table: trim found, margins per axis, the reference's need, the label."""
    lines = ["| scenario | trim | roll margin | pitch margin | yaw margin | reference need "
             "(rad/s^2) | label |", "|---|---|---|---|---|---|---|"]
    for row in data["scenarios"]:
        r = row["result"]
        trim = row["trim"] if row["trim"] != "none" else f"**infeasible**: {r['reason']}"
        need = row["reference_need_rad_s2"]
        need_s = "-" if need is None else ", ".join(f"{a} {v:.3f}" for a, v in need.items()
                                                     if v > 0) or "0"
        m = r["margins"]
        lines.append(f"| {row['scenario']} | {trim} | {_cell(m['roll'])} | "
                     f"{_cell(m['pitch'])} | {_cell(m['yaw'])} | {need_s} | "
                     f"{row['label'] or ''} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the analysis and write ``--json`` and/or ``--markdown`` (the table only)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plant-version", default="v1", choices=("v0", "v1"))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--table", type=Path, default=None, help="write the Markdown table here")
    ap.add_argument("--scenario", action="append", default=None,
                    help="only this scenario (repeatable)")
    args = ap.parse_args(argv)
    data = run(args.plant_version, tuple(args.scenario) if args.scenario else None)
    if args.json is not None:
        args.json.write_text(json.dumps(data, indent=1) + "\n")
    table = markdown(data)
    if args.table is not None:
        args.table.write_text(table + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
