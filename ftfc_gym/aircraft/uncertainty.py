"""Plant uncertainty: the aircraft flies aerodynamics the controllers do not know exactly.

The JSBSim FDM (:mod:`~ftfc_gym.aircraft.fdm_builder`) carries one multiplicative factor per
uncertain derivative, the property ``aero/ftfc/uncertainty/<name>`` (1 by default: the nominal
tables), plus the angle of attack of an iced lift-curve break. This module turns a
specification (a bound, a fixed dict, or an :class:`AeroUncertainty`) into concrete values for
one episode (:class:`AeroPerturbation`, drawn with the episode's generator) and writes them into
a plant. Only the **plant** changes: the numpy build-up of the onboard model
(:class:`~ftfc_gym.aircraft.aero_model.AeroModel`), the FDI report and every observation keep
the nominal tables.

What a factor multiplies (:data:`UNCERTAIN_DERIVATIVES`; each is the named table's value, so
every term of the build-up that uses it changes, and nothing else):

* longitudinal: ``CLa`` (lift-curve slope), ``Cma``, ``Cmq``, ``Cmde`` (pitching moment of
  the four elevators), ``Cmih`` (pitching moment of the stabiliser);
* lateral: ``Clb``, ``Clp``, ``Clr``, ``Cnb``, ``Cnp``, ``Cnr``; ``Clda`` (aileron roll
  effectiveness, with the lift that produces it), ``Cl_spoiler`` (spoiler roll effectiveness per
  panel), ``Cndr`` (rudder yaw effectiveness).

Two further cases, after the failure set of Dally & van Kampen (2022), who fly a c.g. shift and
icing on the Citation (the magnitudes below are **project defaults** for the 747, not theirs):

* **c.g. shift** (``cg_shift_mac``, fraction of the MAC, positive aft): JSBSim's aerodynamic
  reference point is moved forward by that distance, which is exactly the moment an aft c.g.
  sees from the aerodynamic forces (``dCm = -dx CZ``, ``dCn = dx (c/b) CY``). The mass
  distribution, inertia and the FDI report's c.g. stay nominal: a loading error nobody
  reported. :data:`CG_AFT` = 0.10 MAC: at FC5 it takes the static margin from about 0.25 to
  0.15 MAC (``-Cma/CLa``), still stable, a 40 % change of the effective ``Cm_alpha``.
* **icing** (:data:`ICING`): lift-curve slope -10 %, elevator, stabiliser, aileron and rudder
  effectiveness -20 %, and the lift curve breaks (flat beyond, ``dCL = -CLa (alpha -
  alpha_ice)``) at ``stall_alpha_deg`` = 9 deg body angle of attack, 4 deg below the clean
  stall-warning angle (``aero_data.STALL_ALPHA_DEG``, flaps up). Rationale: ice on the wing
  and tail lowers the lift slope and the maximum lift and its angle, and ice on the tail and
  hinge lines costs control power first; the numbers are round project defaults of that order.
  The nominal plant has no lift-curve break (the stall-warning termination ends episodes
  first); the iced one loses lift before the warning.

Units: factors dimensionless (> 0); ``cg_shift_mac`` fraction of the MAC; angles in degrees
where the name says so.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ftfc_gym._config import FromDict
from ftfc_gym.aircraft.geometry import CG_REF_IN, CHORD_FT

__all__ = [
    "CG_AFT",
    "ICING",
    "LATERAL_DERIVATIVES",
    "LONGITUDINAL_DERIVATIVES",
    "STALL_OFF_RAD",
    "UNCERTAIN_DERIVATIVES",
    "UNCERTAINTY_PRESETS",
    "AeroPerturbation",
    "AeroUncertainty",
    "apply_perturbation",
    "draw_and_apply",
    "factor_property",
    "resolve_uncertainty",
]

LONGITUDINAL_DERIVATIVES: tuple[str, ...] = ("CLa", "Cma", "Cmq", "Cmde", "Cmih")
LATERAL_DERIVATIVES: tuple[str, ...] = ("Clb", "Clp", "Clr", "Cnb", "Cnp", "Cnr", "Clda",
                                        "Cl_spoiler", "Cndr")
UNCERTAIN_DERIVATIVES: tuple[str, ...] = LONGITUDINAL_DERIVATIVES + LATERAL_DERIVATIVES
"""Names of the derivatives the plant can scale (one FDM property each)."""

TABLE_OF: dict[str, str] = {n: n for n in UNCERTAIN_DERIVATIVES}
TABLE_OF["Cl_spoiler"] = "spoiler-roll-per-panel"
"""The FDM function each factor multiplies (``aero/ftfc/<table>``)."""

STALL_PROPERTY = "aero/ftfc/uncertainty/stall-alpha-rad"
"""Body angle of attack (rad) of the iced lift-curve break in the FDM."""
STALL_OFF_RAD = 10.0
"""Default of :data:`STALL_PROPERTY`: an angle no flight reaches (no break)."""
AERO_RP_PROPERTY = "metrics/aero-rp-x-in"
"""JSBSim's aerodynamic reference point, structural x (in, positive aft)."""
MAX_CG_SHIFT_MAC = 0.3
"""Largest c.g. shift accepted, fraction of the MAC (either way)."""


def factor_property(name: str) -> str:
    """The FDM property of the factor on derivative ``name``."""
    return f"aero/ftfc/uncertainty/{name}"


def _check_names(names: Any, what: str) -> None:
    bad = sorted(set(names) - set(UNCERTAIN_DERIVATIVES))
    if bad:
        raise ValueError(f"unknown uncertain derivative(s) {bad} in {what}; valid: "
                         f"{', '.join(UNCERTAIN_DERIVATIVES)}")


def _check_factor(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"factor of {name!r} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"factor of {name!r} must be a finite number > 0, got {value!r}")
    return v


@dataclass(frozen=True)
class AeroUncertainty(FromDict):
    """How the plant's aerodynamics differ from the tables, per episode.

    Attributes:
        bound: relative bound of the random draw: every derivative in ``derivatives`` gets a
            factor drawn uniformly in ``[1 - bound, 1 + bound]`` from the episode's generator
            (0 <= bound < 1; 0: no draw).
        derivatives: the derivatives drawn (default all of :data:`UNCERTAIN_DERIVATIVES`).
        factors: fixed factors (> 0) by derivative name; they replace the drawn ones.
        cg_shift_mac: c.g. shift, fraction of the MAC, positive aft (see the module docstring).
        stall_alpha_deg: body angle of attack of an iced lift-curve break, deg (``None``: none).
        name: label for reports.
    """

    bound: float = 0.0
    derivatives: tuple[str, ...] = UNCERTAIN_DERIVATIVES
    factors: Mapping[str, float] = field(default_factory=dict)
    cg_shift_mac: float = 0.0
    stall_alpha_deg: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        b = self.bound
        if isinstance(b, bool) or not isinstance(b, int | float) or not math.isfinite(b):
            raise ValueError(f"uncertainty bound must be a number in [0, 1), got {b!r}")
        if not 0.0 <= b < 1.0:
            raise ValueError(f"uncertainty bound {b!r} is invalid: give 0 <= bound < 1 "
                             "(a relative bound: 0.25 draws factors in [0.75, 1.25])")
        if isinstance(self.derivatives, str):
            raise ValueError(f"derivatives must be a sequence of names, got the string "
                             f"{self.derivatives!r}; valid: {', '.join(UNCERTAIN_DERIVATIVES)}")
        object.__setattr__(self, "derivatives", tuple(self.derivatives))
        _check_names(self.derivatives, "derivatives")
        if not isinstance(self.factors, Mapping):
            raise ValueError(f"factors must be a mapping of derivative name -> factor, got "
                             f"{self.factors!r}")
        _check_names(self.factors, "factors")
        object.__setattr__(self, "factors", {k: _check_factor(k, v)
                                             for k, v in sorted(self.factors.items())})
        s = self.cg_shift_mac
        if not (math.isfinite(s) and abs(s) <= MAX_CG_SHIFT_MAC):
            raise ValueError(f"cg_shift_mac must lie in [-{MAX_CG_SHIFT_MAC}, "
                             f"{MAX_CG_SHIFT_MAC}] (fraction of the MAC, aft positive), got {s!r}")
        a = self.stall_alpha_deg
        if a is not None and not (math.isfinite(a) and 0.0 < a < 30.0):
            raise ValueError(f"stall_alpha_deg must lie in (0, 30) deg or be None, got {a!r}")

    @property
    def is_nominal(self) -> bool:
        """True when nothing differs from the tables."""
        return (self.bound == 0.0 and all(v == 1.0 for v in self.factors.values())
                and self.cg_shift_mac == 0.0 and self.stall_alpha_deg is None)

    def draw(self, rng: np.random.Generator) -> AeroPerturbation:
        """The concrete perturbation of one episode (no draw, no generator use, at bound 0)."""
        factors: dict[str, float] = {}
        if self.bound > 0.0 and self.derivatives:
            u = rng.uniform(1.0 - self.bound, 1.0 + self.bound, size=len(self.derivatives))
            factors.update(zip(self.derivatives, (float(x) for x in u), strict=True))
        factors.update(self.factors)
        return AeroPerturbation(factors=factors, cg_shift_mac=self.cg_shift_mac,
                                stall_alpha_deg=self.stall_alpha_deg)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable description."""
        return {"bound": self.bound, "derivatives": list(self.derivatives),
                "factors": dict(self.factors), "cg_shift_mac": self.cg_shift_mac,
                "stall_alpha_deg": self.stall_alpha_deg, "name": self.name}


@dataclass(frozen=True)
class AeroPerturbation:
    """The plant's aerodynamics in one episode (what :func:`apply_perturbation` writes).

    Attributes:
        factors: derivative name -> factor (missing names: 1).
        cg_shift_mac: c.g. shift, fraction of the MAC, aft positive.
        stall_alpha_deg: iced lift-curve break, deg body angle of attack (``None``: none).
    """

    factors: Mapping[str, float] = field(default_factory=dict)
    cg_shift_mac: float = 0.0
    stall_alpha_deg: float | None = None

    def factor(self, name: str) -> float:
        """The factor on derivative ``name`` (1 when not perturbed)."""
        _check_names((name,), "factor()")
        return float(self.factors.get(name, 1.0))

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return {"factors": dict(self.factors), "cg_shift_mac": self.cg_shift_mac,
                "stall_alpha_deg": self.stall_alpha_deg}


CG_AFT = AeroUncertainty(cg_shift_mac=0.10, name="cg-aft")
"""The aft c.g. case: 0.10 MAC aft of the nominal (project default, see the module docstring)."""
ICING = AeroUncertainty(
    factors={"CLa": 0.9, "Cmde": 0.8, "Cmih": 0.8, "Clda": 0.8, "Cl_spoiler": 0.8,
             "Cndr": 0.8},
    stall_alpha_deg=9.0, name="icing")
"""The icing case (project default, see the module docstring)."""
UNCERTAINTY_PRESETS: dict[str, AeroUncertainty] = {"cg-aft": CG_AFT, "icing": ICING}
"""Named cases accepted by :func:`resolve_uncertainty`."""


def resolve_uncertainty(spec: Any) -> AeroUncertainty | None:
    """An :class:`AeroUncertainty` from a specification.

    Accepted: ``None`` (no uncertainty); a number (the bound of a random draw on every
    derivative, 0 <= bound < 1); a preset name (:data:`UNCERTAINTY_PRESETS`); a mapping of
    derivative name -> fixed factor (``{"Cma": 0.8}``); a mapping of :class:`AeroUncertainty`
    keys (``{"bound": 0.25, "derivatives": [...]}``); an :class:`AeroUncertainty`.
    """
    if spec is None or isinstance(spec, AeroUncertainty):
        return spec
    if isinstance(spec, bool):
        raise ValueError(f"aero_uncertainty must be None, a bound, a preset name, a mapping or "
                         f"an AeroUncertainty, got {spec!r}")
    if isinstance(spec, int | float):
        return AeroUncertainty(bound=float(spec), name=f"+-{100 * float(spec):g}%")
    if isinstance(spec, str):
        if spec not in UNCERTAINTY_PRESETS:
            raise ValueError(f"unknown aero_uncertainty preset {spec!r}; valid presets: "
                             f"{list(UNCERTAINTY_PRESETS)} (or a bound, a mapping)")
        return UNCERTAINTY_PRESETS[spec]
    if isinstance(spec, Mapping):
        keys = set(spec)
        fields_ = {"bound", "derivatives", "factors", "cg_shift_mac", "stall_alpha_deg", "name"}
        if keys and keys <= set(UNCERTAIN_DERIVATIVES):
            return AeroUncertainty(factors=dict(spec), name="fixed")
        if keys <= fields_:
            return AeroUncertainty.from_dict(spec)
        bad = sorted(keys - fields_ - set(UNCERTAIN_DERIVATIVES))
        raise ValueError(f"aero_uncertainty mapping has unknown key(s) {bad or sorted(keys)}: "
                         f"give either derivative factors (valid names: "
                         f"{', '.join(UNCERTAIN_DERIVATIVES)}) or AeroUncertainty keys "
                         f"({', '.join(sorted(fields_))}), not both")
    raise ValueError(f"aero_uncertainty must be None, a bound, a preset name, a mapping or an "
                     f"AeroUncertainty, got {type(spec).__name__} {spec!r}")


def apply_perturbation(plant: Any, perturbation: AeroPerturbation | None) -> None:
    """Write ``perturbation`` into a plant's FDM properties (``None``: the nominal values).

    ``plant`` supports item assignment of JSBSim properties (``plant[prop] = value``, JSBSim
    units), as :class:`~ftfc_gym.aircraft.plant.Plant` does. Every factor is written (missing
    ones as 1), so a plant reused across episodes carries nothing over.
    """
    p = perturbation if perturbation is not None else AeroPerturbation()
    for name in UNCERTAIN_DERIVATIVES:
        plant[factor_property(name)] = p.factor(name)
    plant[STALL_PROPERTY] = (STALL_OFF_RAD if p.stall_alpha_deg is None
                             else math.radians(p.stall_alpha_deg))
    # an aft c.g. is the reference point moved forward (structural x is positive aft)
    plant[AERO_RP_PROPERTY] = CG_REF_IN[0] - p.cg_shift_mac * CHORD_FT * 12.0


def draw_and_apply(plant: Any, spec: Any, rng: np.random.Generator
                   ) -> AeroPerturbation | None:
    """Resolve ``spec``, draw one episode's perturbation with ``rng`` and write it into
    ``plant`` (nominal values when ``spec`` is ``None``). Returns the perturbation applied
    (``None`` when there is none). Uses ``rng`` only when a random draw is asked for."""
    unc = resolve_uncertainty(spec)
    pert = None if unc is None or unc.is_nominal else unc.draw(rng)
    apply_perturbation(plant, pert)
    return pert
