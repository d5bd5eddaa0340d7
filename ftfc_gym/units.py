"""Unit conversion factors and physical constants, each typed once for the whole package.

A dependency-free utility of the package root (not one of its parts), so that ``aircraft``,
``guidance`` and ``assessment``, which import no other part of the package, share them too.
Factors convert to SI: ``x_m = x_ft * FT``.
"""

from __future__ import annotations

__all__ = ["FT", "G0", "ISA_SEA_LEVEL_DENSITY", "KT", "LB", "LBF", "SLUG_FT2"]

FT = 0.3048
"""Metres per foot (international foot)."""
LBF = 4.4482216152605
"""Newtons per pound-force."""
LB = 0.45359237
"""Kilograms per pound-mass (international pound)."""
SLUG_FT2 = 1.3558179483314
"""kg m^2 per slug ft^2."""
KT = 1852.0 / 3600.0
"""Metres per second per knot (international nautical mile, 1852 m)."""
G0 = 9.80665
"""Standard acceleration of gravity, m/s^2 (CGPM 1901 conventional value, ISO 80000-3)."""
ISA_SEA_LEVEL_DENSITY = 1.225
"""ISA sea-level air density, kg/m^3 (ICAO Doc 7488 standard atmosphere)."""
