"""Reference geometry and structural locations of the 747-100/200 model.

Reference geometry: NASA CR-2144 (Heffley & Jewell 1972), Table IX-3: S = 5500 ft^2,
b = 195.68 ft, mean aerodynamic chord 27.31 ft, c.g. at 0.25 MAC for every flight condition.

Structural frame (JSBSim's): x aft, y right, z up, inches. The origin is arbitrary (only
positions relative to the c.g. enter the dynamics); the aerodynamic reference point is placed
at the reference c.g., 0.25 MAC, so that the CR-2144 moment derivatives apply unchanged.

Engine positions relative to the c.g. are those of the thrusters in JSBSim's own B747 model
(inboard engines 460 in outboard of the centre line, 331 in ahead of the c.g. and 97 in below
it; outboard engines 820 in out, 29 in behind, 73 in below), a public model that ships with the
JSBSim wheel.
"""

from __future__ import annotations

from ftfc_gym.units import FT, KT, LB, LBF, SLUG_FT2  # noqa: F401  (re-exported: the unit factors)

WING_AREA_FT2 = 5500.0
WINGSPAN_FT = 195.68
CHORD_FT = 27.31

WING_AREA_M2 = WING_AREA_FT2 * FT**2
WINGSPAN_M = WINGSPAN_FT * FT
CHORD_M = CHORD_FT * FT

CG_REF_IN = (1421.0, 0.0, 0.0)
"""Reference c.g. (0.25 MAC) in the structural frame, inches; also the aero reference point."""

ENGINE_POSITIONS_IN: tuple[tuple[float, float, float], ...] = (
    (CG_REF_IN[0] + 29.0, -820.0, -73.0),   # engine 1: left outboard
    (CG_REF_IN[0] - 331.0, -460.0, -97.0),  # engine 2: left inboard
    (CG_REF_IN[0] - 331.0, 460.0, -97.0),   # engine 3: right inboard
    (CG_REF_IN[0] + 29.0, 820.0, -73.0),    # engine 4: right outboard
)
"""Engine (and thrust) locations, structural frame, inches; engines numbered left to right."""

HTAIL_PANEL_Y_FT = {"inboard": 9.0, "outboard": 25.0}
"""Spanwise centroid of the elevator panels, ft from the centre line (project default, from
the 747 horizontal-tail span of about 72.8 ft)."""

WING_PANEL_Y_FRACTION = {
    "aileron_inboard": 0.45,
    "aileron_outboard": 0.85,
    "damage": 0.55,
}
"""Spanwise centroid of wing items as a fraction of the semi-span (project default)."""

GEAR_POSITIONS_IN = {
    "nose": (CG_REF_IN[0] - 1000.0, 0.0, -200.0),
    "left_main": (CG_REF_IN[0] + 130.0, -216.5, -210.0),
    "right_main": (CG_REF_IN[0] + 130.0, 216.5, -210.0),
}
"""Landing-gear contact points, structural frame, inches (project default, scaled from the
747's 84 ft wheelbase and 36 ft main-gear track)."""
