"""Feasibility of a failure: can the damaged aircraft be trimmed, and with what margin?

For a flight condition and a set of faults taken at full onset, :func:`analyse` decides
whether the aircraft can be trimmed in steady straight flight (forces and moments balanced,
wings level or at a given bank) with the effectors the faults leave, and how much of the
remaining attainable moment per axis the trim leaves over. It uses the plant itself: the same
JSBSim FDM, the same initialisation as :mod:`~ftfc_gym.aircraft.trim`, the same effector
table, hydraulic map, rudder ratio changer, outboard-aileron lockout and damage model as the
fault layer, so no second model of the aircraft is involved.

How the faults act at full onset (as :class:`~ftfc_gym.aircraft.fault_layer.FaultLayer` leaves
them once every transient is over):

* a runaway, hard-over or a jam at a given position holds the surface at its target (a rudder
  no further than the ratio changer lets it at the condition's airspeed, plant version v1);
* a jam where it is (``SurfaceStuck`` without a position) and a surface whose hydraulic
  systems are all lost and that sticks hold it where it was at the onset: its position in the
  healthy trim at ``onset_condition`` (by default the analysed condition);
* a floating surface (disconnected, or unpowered elevators) sits at its zero-hinge-moment
  angle in steady flight (the fault layer's float angles with zero body rates);
* a loss of effectiveness scales the surface's effect; failed engines give no thrust (and, on
  v1, windmill); separated engines leave with their mass and damage the wing (the uniform or
  the reconstructed El Al damage, evaluated at the trim's angle of attack);
* flaps that are powered are at the condition's setting, unpowered ones where they were at
  the onset; the gear is at the condition's setting.

The trim's unknowns are the angle of attack, the sideslip, the throttle of every running engine
(so differential thrust is available) and the position of every free surface (each within its
travel, the lockout and the ratio changer). It is solved as a bounded least-squares problem
whose residuals are the six body accelerations, with a small penalty on deflections so that
the trim is the least-deflected one. The trim is feasible when every acceleration residual is
below :attr:`FeasibilityConfig.force_tolerance` and :attr:`~FeasibilityConfig.moment_tolerance`
with the angle of attack below the stall-warning angle and the sideslip within
:attr:`FeasibilityConfig.beta_max_rad`.

Margins (:class:`AxisMargin`): at the trim, the angular-acceleration Jacobian of the free
surfaces (finite differences on the plant) gives, per axis, the headroom up and down: the
largest angular acceleration (rad/s^2, body axes) the free surfaces add by moving from their
trim positions to either end of their travel, all in the same sense. The margin is the weaker
headroom over the mean of the two: 1 when the trim sits in the middle of the attainable set,
0 when it uses all of it one way. Engines count for the trim but not for the margins (their
spool-up is too slow for manoeuvring).

The damaged episode start (``Scenario.start="trimmed-damaged"``) uses the same problem through
:func:`trim_in_place`: on a plant whose faults the fault layer has already applied, with the
effectors the episode commands (and, under an autothrottle, one common throttle), leaving the
plant at the solution: the trim, or where none exists the least-residual state.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ftfc_gym.aircraft.conditions import FlightCondition, get_condition
from ftfc_gym.aircraft.effectors import (
    EFFECTORS,
    Effector,
    outboard_aileron_unlocked,
)
from ftfc_gym.aircraft.el_al_damage import EL_AL_DAMAGE, ElAlDamage, damage_increments
from ftfc_gym.aircraft.fault_layer import DOWNWASH_GRADIENT, FLOAT_RATIO
from ftfc_gym.aircraft.faults import (
    EngineFailure,
    EngineSeparation,
    Fault,
    FaultSchedule,
    HydraulicLoss,
    LossOfEffectiveness,
    RudderHardover,
    RudderRunaway,
    StabiliserRunaway,
    SurfaceFloat,
    SurfaceHardover,
    SurfaceStuck,
)
from ftfc_gym.aircraft.geometry import FT
from ftfc_gym.aircraft.hinge_float import float_ratio, float_surface
from ftfc_gym.aircraft.rudder_ratio import rudder_travel_limits
from ftfc_gym.aircraft.stall import stall_alpha_rad
from ftfc_gym.aircraft.trim import TrimResult, initialise

if TYPE_CHECKING:
    from ftfc_gym.aircraft.plant import Plant

__all__ = ["AXES", "AxisMargin", "EffectorPlan", "FeasibilityConfig", "FeasibilityResult",
           "analyse", "effector_plan", "lowest_trimmable_speed", "trim_in_place"]

AXES: tuple[str, ...] = ("roll", "pitch", "yaw")
_ACC = ("accelerations/udot-ft_sec2", "accelerations/vdot-ft_sec2",
        "accelerations/wdot-ft_sec2", "accelerations/pdot-rad_sec2",
        "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2")
_RESIDUAL_NAMES = ("udot", "vdot", "wdot", "pdot", "qdot", "rdot")
_ACC_SCALE = np.array([1.0, 1.0, 1.0, 0.01, 0.01, 0.01])  # m/s^2, rad/s^2 of a "large" error
_FLAP_IDX = [e.index for e in EFFECTORS if e.group == "flap"]
_DEG = math.pi / 180.0
_GAMMA_RANGE_DEG = (-10.0, 15.0)  # the flight conditions' range


@dataclass(frozen=True)
class FeasibilityConfig:
    """Limits and tolerances of the trim analysis.

    Attributes:
        beta_max_rad: largest sideslip a trim may use, rad (project default 10 deg: beyond it
            the linear lateral tables of the model are outside their data).
        force_tolerance: largest translational acceleration residual of a feasible trim, m/s^2.
        moment_tolerance: largest angular acceleration residual of a feasible trim, rad/s^2.
        deflection_weight: weight of the least-deflection penalty (per unit of half travel,
            against residuals scaled by 1 m/s^2 and 0.01 rad/s^2).
        jacobian_step_rad: surface step of the margin Jacobian, rad.
        max_evaluations: most residual evaluations of the least-squares solver (each one
            JSBSim initialisation).
    """

    beta_max_rad: float = 10.0 * _DEG
    force_tolerance: float = 1e-3
    moment_tolerance: float = 1e-4
    deflection_weight: float = 1e-4
    jacobian_step_rad: float = 0.5 * _DEG
    max_evaluations: int = 600

    def __post_init__(self) -> None:
        for name in ("beta_max_rad", "force_tolerance", "moment_tolerance",
                     "deflection_weight", "jacobian_step_rad", "max_evaluations"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (
                    math.isfinite(v) and v > 0.0):
                raise ValueError(f"FeasibilityConfig.{name}={v!r} is invalid; give a finite "
                                 "number > 0")


@dataclass(frozen=True)
class EffectorPlan:
    """What every effector does at full onset of a fault set.

    Attributes:
        mode: effector name -> ``"free"``, ``"fixed"``, ``"floating"`` or ``"dead"`` (an
            engine that gives no thrust).
        fixed: effector name -> position of a fixed effector (physical units).
        lower, upper: effector name -> travel of a free effector (physical units).
        effectiveness: effector name -> effectiveness factor (1 healthy).
        detached: engines (1-4) that left the aircraft.
        failed: engines (1-4) that are attached but give no thrust.
        lost_hydraulics: hydraulic systems (1-4) without pressure.
        damage: ``(severity, side)`` of each uniform wing damage, and of each reconstructed
            El Al damage in ``el_al``.
        el_al: ``(severity, side)`` of each reconstructed El Al damage (plant version v1).
        uniform: the constant ``(dCL, dCD, arm)`` damages.
    """

    mode: dict[str, str]
    fixed: dict[str, float]
    lower: dict[str, float]
    upper: dict[str, float]
    effectiveness: dict[str, float]
    detached: tuple[int, ...]
    failed: tuple[int, ...]
    lost_hydraulics: tuple[int, ...]
    el_al: tuple[tuple[float, int], ...] = ()
    uniform: tuple[tuple[float, float, float], ...] = ()

    def free(self) -> tuple[str, ...]:
        """Names of the free effectors, effector-table order."""
        return tuple(e.name for e in EFFECTORS if self.mode[e.name] == "free")

    def running_engines(self) -> tuple[bool, bool, bool, bool]:
        """Engines 1-4 that give thrust."""
        dead = set(self.detached) | set(self.failed)
        r = tuple(k not in dead for k in range(1, 5))
        return (r[0], r[1], r[2], r[3])


@dataclass(frozen=True)
class AxisMargin:
    """The remaining attainable moment of one body axis at a trim.

    Attributes:
        axis: ``"roll"``, ``"pitch"`` or ``"yaw"``.
        up, down: angular acceleration the free surfaces can still add in the positive and
            the negative sense, rad/s^2 (both >= 0).
        margin: ``min(up, down) / ((up + down) / 2)``: 1 centred, 0 saturated one way.
    """

    axis: str
    up: float
    down: float
    margin: float

    def to_dict(self) -> dict[str, float | str]:
        """JSON-serialisable form."""
        return {"axis": self.axis, "up_rad_s2": self.up, "down_rad_s2": self.down,
                "margin": self.margin}


@dataclass(frozen=True)
class FeasibilityResult:
    """Outcome of :func:`analyse`.

    Attributes:
        condition: the analysed flight condition.
        vcas_kts: its calibrated airspeed, kt.
        phi_rad: bank angle of the trim, rad.
        feasible: the trim balances forces and moments within the tolerances and limits.
        reason: why it is not feasible ("" when it is).
        residuals: the six body-acceleration residuals by name (m/s^2, rad/s^2).
        alpha, beta: trim angle of attack and sideslip, rad.
        gamma: trim flight-path angle, rad (the condition's unless it was free).
        throttles: throttle of engines 1-4 (0 for an engine without thrust).
        positions: effector name -> trim position (physical units).
        saturated: free surfaces at a travel limit, and ``alpha`` / ``beta`` at theirs.
        margins: per-axis margins at the trim.
        free: the free effectors.
    """

    condition: FlightCondition
    vcas_kts: float
    phi_rad: float
    feasible: bool
    reason: str
    residuals: dict[str, float]
    alpha: float
    beta: float
    gamma: float
    throttles: tuple[float, float, float, float]
    positions: dict[str, float] = field(repr=False)
    saturated: tuple[str, ...]
    margins: dict[str, AxisMargin]
    free: tuple[str, ...]

    def deflection_deg(self, names: Iterable[str]) -> float:
        """Largest absolute trim deflection among ``names``, deg."""
        return max(abs(math.degrees(self.positions[n])) for n in names)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary (angles also in degrees)."""
        return {
            "condition": self.condition.name, "vcas_kts": self.vcas_kts,
            "flap_deg": self.condition.flap_deg, "phi_deg": math.degrees(self.phi_rad),
            "feasible": self.feasible, "reason": self.reason, "residuals": self.residuals,
            "alpha_deg": math.degrees(self.alpha), "beta_deg": math.degrees(self.beta),
            "gamma_deg": math.degrees(self.gamma),
            "throttles": list(self.throttles),
            "positions_deg": {n: (math.degrees(v) if _effector(n).is_surface else v)
                              for n, v in self.positions.items()},
            "saturated": list(self.saturated),
            "margins": {a: m.to_dict() for a, m in self.margins.items()},
            "free": list(self.free),
        }


_BY_NAME = {e.name: e for e in EFFECTORS}


def _effector(name: str) -> Effector:
    return _BY_NAME[name]


def _fault_tuple(faults: FaultSchedule | Sequence[Fault] | Fault | None) -> tuple[Fault, ...]:
    if faults is None:
        return ()
    if isinstance(faults, FaultSchedule):
        return faults.faults
    if isinstance(faults, Sequence):
        return FaultSchedule(tuple(faults)).faults
    return FaultSchedule((faults,)).faults


def _explicit(faults: tuple[Fault, ...]) -> dict[str, tuple[Any, ...]]:
    """Effector name -> ("drive", target) | ("stuck", position or None) | ("float",)."""
    ex: dict[str, tuple[Any, ...]] = {}
    for f in faults:
        if isinstance(f, StabiliserRunaway):
            ex["stabiliser"] = ("drive", f.target_value)
        elif isinstance(f, SurfaceHardover):
            ex[f.effector] = ("drive", f.target_value)
        elif isinstance(f, RudderHardover | RudderRunaway):
            for name, target in f.targets().items():
                ex[name] = ("drive", target)
        elif isinstance(f, SurfaceStuck):
            ex[f.effector] = ("stuck", f.position_rad)
        elif isinstance(f, SurfaceFloat):
            ex[f.effector] = ("float",)
    return ex


def _travel(e: Effector, model: Any, vcas_kts: float, flap_out_deg: float
            ) -> tuple[float, float]:
    lo, hi = e.min_value, e.max_value
    schedule = model.rudder_schedule
    if e.group == "rudder" and schedule is not None:
        lo, hi = rudder_travel_limits(e, vcas_kts, schedule)
    if model.is_v1 and e.locked_out_flaps_up:
        u = outboard_aileron_unlocked(flap_out_deg)
        lo, hi = lo * u, hi * u
    return lo, hi


class _FaultEffects:
    """What a fault set does besides positions: systems, engines, effectiveness, damage."""

    def __init__(self, faults: tuple[Fault, ...], v1: bool):
        self.lost: set[int] = set()
        self.failed: set[int] = set()
        self.detached: set[int] = set()
        self.effectiveness = {e.name: 1.0 for e in EFFECTORS}
        self.el_al: list[tuple[float, int]] = []
        self.uniform: list[tuple[float, float, float]] = []
        for f in faults:
            if isinstance(f, HydraulicLoss):
                self.lost.update(f.systems)
            elif isinstance(f, EngineFailure):
                self.failed.add(f.engine)
            elif isinstance(f, LossOfEffectiveness):
                self.effectiveness[f.effector] = f.remaining
            elif isinstance(f, EngineSeparation):
                self.detached.update(f.engines)
                self.lost.update(f.hydraulic_systems_lost())
                for side in f.damaged_sides():
                    if f.damage_model == "el-al-1862" and v1:
                        self.el_al.append((f.severity, side))
                    else:
                        self.uniform.append(f.wing_damage(side))


def effector_plan(faults: FaultSchedule | Sequence[Fault] | Fault | None, model: Any,
                  condition: FlightCondition, vcas_kts: float, onset_positions: np.ndarray,
                  controlled: Sequence[str] | None = None) -> EffectorPlan:
    """What every effector does at full onset of ``faults`` on a plant of ``model`` (a
    :class:`~ftfc_gym.aircraft.plant_model.PlantModel`) at ``condition`` (calibrated airspeed
    ``vcas_kts``, kt), with the effectors at ``onset_positions`` (EFFECTORS order, physical
    units) when the faults struck. Precedence as in the fault layer. With ``controlled``
    (effector names), a free effector outside it stays at its onset position (what an env
    whose action space lacks it does)."""
    fl = _fault_tuple(faults)
    ex = _explicit(fl)
    effects = _FaultEffects(fl, model.is_v1)
    lost, failed, detached = effects.lost, effects.failed, effects.detached
    mode: dict[str, str] = {}
    fixed: dict[str, float] = {}
    lower: dict[str, float] = {}
    upper: dict[str, float] = {}
    flap_positions = {e.name: math.radians(condition.flap_deg) for e in EFFECTORS
                      if e.group == "flap"}
    for e in EFFECTORS:
        supply = model.hydraulic_supply(e)
        powered = not supply or any(s not in lost for s in supply)
        if e.group == "flap" and not powered:
            flap_positions[e.name] = float(onset_positions[e.index])
    flap_out_deg = math.degrees(flap_positions["flap_outboard"])
    for e in EFFECTORS:
        n = e.name
        supply = model.hydraulic_supply(e)
        powered = not supply or any(s not in lost for s in supply)
        x = ex.get(n)
        if e.group == "engine":
            mode[n] = "dead" if int(n[-1]) in (failed | detached) else "free"
        elif e.group == "flap":
            mode[n], fixed[n] = "fixed", flap_positions[n]
        elif e.group == "gear":
            mode[n], fixed[n] = "fixed", 1.0 if condition.gear_down else 0.0
        elif x is not None and x[0] == "stuck":
            mode[n] = "fixed"
            fixed[n] = float(onset_positions[e.index]) if x[1] is None else float(x[1])
        elif x is not None and x[0] == "float":
            mode[n] = "floating"
        elif not powered and e.on_hydraulic_loss == "stuck":
            mode[n], fixed[n] = "fixed", float(onset_positions[e.index])
        elif not powered and e.on_hydraulic_loss == "float":
            mode[n] = "floating"
        elif x is not None and x[0] == "drive":
            lo, hi = _travel(e, model, vcas_kts, flap_out_deg)
            mode[n], fixed[n] = "fixed", min(hi, max(lo, float(x[1])))
        else:
            mode[n] = "free"
        if mode[n] == "free" and controlled is not None and n not in controlled:
            mode[n], fixed[n] = "fixed", float(onset_positions[e.index])
        if mode[n] == "free":
            lo, hi = _travel(e, model, vcas_kts, flap_out_deg)
            if hi - lo < 1e-9:  # locked out (the outboard ailerons with the flaps up)
                mode[n], fixed[n] = "fixed", lo
            else:
                lower[n], upper[n] = lo, hi
    return EffectorPlan(mode, fixed, lower, upper, effects.effectiveness,
                        tuple(sorted(detached)), tuple(sorted(failed - detached)),
                        tuple(sorted(lost)), tuple(effects.el_al), tuple(effects.uniform))


class _Problem:
    """The trim residuals of one plan at one condition (a plant set up for it)."""

    def __init__(self, plant: Plant, fc: FlightCondition, plan: EffectorPlan, phi: float,
                 config: FeasibilityConfig, free_gamma: bool = False,
                 el_al_damage: ElAlDamage = EL_AL_DAMAGE, common_throttle: bool = False):
        self.plant, self.fc, self.plan, self.phi, self.config = plant, fc, plan, phi, config
        self.el_al_damage = el_al_damage
        self.running = plan.running_engines()
        self.surfaces = [n for n in plan.free() if _effector(n).is_surface]
        self.engines = [f"engine_{k}" for k in range(1, 5) if self.running[k - 1]]
        # one throttle unknown for every running engine (an autothrottle's), or one each
        self.common_throttle = bool(common_throttle) and bool(self.engines)
        throttles = ["throttle"] if self.common_throttle else self.engines
        self.free_gamma = free_gamma
        alpha_max = stall_alpha_rad(fc.flap_deg)
        if free_gamma:  # the flight path is an unknown, in the conditions' range
            self.names = ["alpha", "beta", "gamma", *throttles, *self.surfaces]
            lo = [-5.0 * _DEG, -config.beta_max_rad, _GAMMA_RANGE_DEG[0] * _DEG]
            hi = [alpha_max, config.beta_max_rad, _GAMMA_RANGE_DEG[1] * _DEG]
        else:
            self.names = ["alpha", "beta", *throttles, *self.surfaces]
            lo = [-5.0 * _DEG, -config.beta_max_rad]
            hi = [alpha_max, config.beta_max_rad]
        self.k_engines = len(lo)
        self.k_surfaces = self.k_engines + len(throttles)
        lo += [0.0] * len(throttles)
        hi += [1.0] * len(throttles)
        lo += [plan.lower[n] for n in self.surfaces]
        hi += [plan.upper[n] for n in self.surfaces]
        self.lo, self.hi = np.array(lo), np.array(hi)
        half = 0.5 * (self.hi - self.lo)
        self.half = np.where(half > 0.0, half, 1.0)
        self.mach = fc.mach_number
        self.floats = [e for e in EFFECTORS if plan.mode[e.name] == "floating"]
        self.calls = 0

    def positions(self, z: np.ndarray) -> np.ndarray:
        """Effector positions of the unknowns ``z`` (fixed and floating ones filled in)."""
        plan = self.plan
        pos = np.zeros(len(EFFECTORS))
        for n, v in plan.fixed.items():
            pos[_effector(n).index] = v
        k = self.k_engines
        for n in self.engines:
            pos[_effector(n).index] = z[k]
            k += 0 if self.common_throttle else 1
        k = self.k_surfaces
        for n in self.surfaces:
            pos[_effector(n).index] = z[k]
            k += 1
        alpha, beta = z[0], z[1]
        stab = pos[_effector("stabiliser").index]
        for e in self.floats:
            pos[e.index] = self._float_angle(e, alpha, beta, stab)
        return pos

    def _float_angle(self, e: Effector, alpha: float, beta: float, stab: float) -> float:
        if e.group == "spoiler":
            return 0.0
        model = self.plant.model
        k = (float_ratio(float_surface(e.name, e.group), self.mach, model.float_ratio)
             if model.is_v1 else FLOAT_RATIO)
        if e.group == "elevator":
            d = -k * (alpha * (1.0 - DOWNWASH_GRADIENT) + stab)
        elif e.group == "aileron":
            d = -k * alpha
        else:
            d = k * beta
        return min(e.max_value, max(e.min_value, d))

    def damage(self, alpha: float, positions: np.ndarray) -> tuple[float, float, float]:
        """The FDM's (dCL, dCD, arm) at ``alpha`` with the flaps at ``positions``."""
        parts = list(self.plan.uniform)
        flap_deg = math.degrees(float(np.mean(positions[_FLAP_IDX])))
        for severity, side in self.plan.el_al:
            dcl, dcd, arm = damage_increments(alpha, self.mach, flap_deg, severity,
                                              self.el_al_damage)
            parts.append((dcl, dcd, side * arm))
        dcl = sum(p[0] for p in parts)
        dcd = sum(p[1] for p in parts)
        if dcl != 0.0:
            arm = sum(p[0] * p[2] for p in parts) / dcl
        elif dcd != 0.0:
            arm = sum(p[1] * p[2] for p in parts) / dcd
        else:
            arm = 0.0
        return dcl, dcd, arm

    def accelerations(self, z: np.ndarray) -> np.ndarray:
        """The six body accelerations (m/s^2, rad/s^2) at the unknowns ``z``."""
        self.calls += 1
        pos = self.positions(z)
        self.plant.set_wing_damage(*self.damage(float(z[0]), pos))
        fc = self.fc
        if self.free_gamma:
            fc = dataclasses.replace(fc, gamma_deg=math.degrees(float(z[2])))
        initialise(self.plant, fc, float(z[0]), float(z[1]), self.phi, pos)
        acc = np.array([self.plant[a] for a in _ACC])
        acc[:3] *= FT
        return acc

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        """Forward-difference Jacobian of :meth:`residual` with absolute steps (1e-4 of each
        unknown's half range), stepping away from the nearer bound."""
        r0 = self.residual(z)
        jac = np.empty((r0.size, z.size))
        for i in range(z.size):
            h = 1e-4 * self.half[i]
            if z[i] + h > self.hi[i]:
                h = -h
            zp = z.copy()
            zp[i] += h
            jac[:, i] = (self.residual(zp) - r0) / h
        return jac

    def residual(self, z: np.ndarray) -> np.ndarray:
        """Scaled accelerations and the least-deflection penalty."""
        acc = self.accelerations(z) / _ACC_SCALE
        w = math.sqrt(self.config.deflection_weight)
        k = self.k_surfaces
        reg = w * z[k:] / self.half[k:]
        return np.concatenate([acc, reg])


def _setup_plant(plant: Plant, fc: FlightCondition, plan: EffectorPlan) -> None:
    plant.restore_engines()
    plant.set_gross_weight(fc.weight_lb)
    for e in EFFECTORS:
        plant.set_stuck(e.index, False)
        plant.set_effectiveness(e.index, plan.effectiveness[e.name])
    for k in range(1, 5):
        if k in plan.detached:
            plant.set_engine_attached(k, False)
            plant.set_engine_seized(k, True)
        if k in plan.detached or k in plan.failed:
            plant.set_engine_cutoff(k, True)


def _restore_plant(plant: Plant) -> None:
    for e in EFFECTORS:
        plant.set_effectiveness(e.index, 1.0)
    plant.set_wing_damage(0.0, 0.0, 0.0)
    for k in range(1, 5):
        plant.set_engine_seized(k, False)
        plant.set_engine_attached(k, True)
    plant.restore_engines()


def _margins(problem: _Problem, z: np.ndarray) -> dict[str, AxisMargin]:
    base = problem.accelerations(z)[3:]
    step = problem.config.jacobian_step_rad
    up = np.zeros(3)
    down = np.zeros(3)
    k0 = problem.k_surfaces
    for j, _name in enumerate(problem.surfaces):
        i = k0 + j
        zp = z.copy()
        h = step if z[i] + step <= problem.hi[i] else -step
        zp[i] += h
        b = (problem.accelerations(zp)[3:] - base) / h
        to_hi = b * (problem.hi[i] - z[i])
        to_lo = b * (problem.lo[i] - z[i])
        up += np.maximum(np.maximum(to_hi, to_lo), 0.0)
        down += np.maximum(np.maximum(-to_hi, -to_lo), 0.0)
    out = {}
    for a, axis in enumerate(AXES):
        mean = 0.5 * (up[a] + down[a])
        m = float(min(up[a], down[a]) / mean) if mean > 0.0 else 0.0
        out[axis] = AxisMargin(axis, float(up[a]), float(down[a]), m)
    return out


def analyse(condition: str | FlightCondition | Mapping[str, Any],
            faults: FaultSchedule | Sequence[Fault] | Fault | None = None, *,
            plant: Plant | None = None, plant_version: str = "v1", phi_rad: float = 0.0,
            onset_condition: str | FlightCondition | Mapping[str, Any] | None = None,
            free_flight_path: bool = False, config: FeasibilityConfig | None = None,
            el_al_damage: ElAlDamage = EL_AL_DAMAGE,
            controlled: Sequence[str] | None = None) -> FeasibilityResult:
    """Trim the aircraft with ``faults`` at full onset at ``condition`` and measure its margins.

    Args:
        condition: the flight condition (name, mapping or :class:`FlightCondition`).
        faults: the faults (onset times are ignored: every fault is at full onset).
        plant: the plant to use (left healthy afterwards, but not trimmed); a new one of
            ``plant_version`` if ``None``.
        plant_version: ``"v0"`` or ``"v1"`` when no plant is given.
        phi_rad: bank angle of the trim, rad.
        onset_condition: where the faults struck (the positions stuck surfaces keep): the
            healthy trim there; ``None``: ``condition``.
        free_flight_path: the flight-path angle is an unknown too (-10 to +15 deg): the
            aircraft may descend (or climb) as thrust and drag require, and the question is
            only whether it holds wings level and heading at that airspeed.
        config: limits and tolerances.
        el_al_damage: the proxy parameters of a reconstructed El Al damage (one end of their
            bracket, say); the fault layer always flies the nominal ones.
        controlled: the effectors a policy commands (names; ``None``: all of them); the others
            stay where they were at the onset (``[*PAPER_SURFACES, *ENGINE_NAMES]``, say, for
            the paper's surfaces and the throttles).

    Raises:
        ValueError: a bad condition, fault set or bank angle (the message names it).
    """
    from ftfc_gym.aircraft.plant import Plant  # (plant imports trim; keep this module light)

    cfg = config or FeasibilityConfig()
    if not (isinstance(phi_rad, int | float) and math.isfinite(phi_rad)
            and abs(phi_rad) <= math.radians(60.0)):
        raise ValueError(f"phi_rad={phi_rad!r} is invalid; give a bank angle within +-60 deg "
                         "(+-1.047 rad)")
    fc = get_condition(condition)
    fl = _fault_tuple(faults)
    p = plant if plant is not None else Plant(model=plant_version)
    healthy = p.trim(fc, raise_on_failure=False)
    vcas_kts = float(p["velocities/vc-kts"])
    onset = healthy
    if onset_condition is not None:
        onset = p.trim(get_condition(onset_condition), raise_on_failure=False)
    plan = effector_plan(fl, p.model, fc, vcas_kts, onset.positions, controlled)
    problem = _Problem(p, fc, plan, float(phi_rad), cfg, free_flight_path, el_al_damage)
    z0 = _initial_guess(problem, healthy.positions, healthy.alpha)
    _setup_plant(p, fc, plan)
    try:
        z, saturated = _solve(problem, z0)
        acc = problem.accelerations(z)
        margins = _margins(problem, z)
        positions = problem.positions(z)
    finally:
        _restore_plant(p)
    return _result(problem, z, acc, saturated, margins, positions, vcas_kts)


def _result(problem: _Problem, z: np.ndarray, acc: np.ndarray, saturated: tuple[str, ...],
            margins: dict[str, AxisMargin], positions: np.ndarray, vcas_kts: float
            ) -> FeasibilityResult:
    """The :class:`FeasibilityResult` of the solution ``z`` of ``problem`` (its accelerations
    ``acc``, m/s^2 and rad/s^2; ``positions``: every effector, EFFECTORS order)."""
    cfg, fc, plan = problem.config, problem.fc, problem.plan
    residuals = {n: float(v) for n, v in zip(_RESIDUAL_NAMES, acc, strict=True)}
    gamma = float(z[2]) if problem.free_gamma else math.radians(fc.gamma_deg)
    force = float(np.max(np.abs(acc[:3])))
    moment = float(np.max(np.abs(acc[3:])))
    reasons = []
    if force > cfg.force_tolerance or moment > cfg.moment_tolerance:
        worst = max(residuals, key=lambda n: abs(residuals[n]) / (
            cfg.force_tolerance if n in _RESIDUAL_NAMES[:3] else cfg.moment_tolerance))
        reasons.append(f"unbalanced {worst} {residuals[worst]:.3g}")
        if saturated:
            reasons.append(f"at its limit: {', '.join(saturated)}")
    throttles = tuple(float(positions[_effector(f"engine_{k}").index]) for k in range(1, 5))
    return FeasibilityResult(
        condition=fc, vcas_kts=vcas_kts, phi_rad=float(problem.phi), feasible=not reasons,
        reason="; ".join(reasons), residuals=residuals, alpha=float(z[0]), beta=float(z[1]),
        gamma=gamma,
        throttles=(throttles[0], throttles[1], throttles[2], throttles[3]),
        positions={e.name: float(positions[e.index]) for e in EFFECTORS},
        saturated=saturated, margins=margins, free=plan.free())


def _initial_guess(problem: _Problem, healthy: np.ndarray, alpha: float) -> np.ndarray:
    z0 = [min(max(alpha, problem.lo[0]), problem.hi[0]), 0.0]
    if problem.free_gamma:
        z0.append(math.radians(problem.fc.gamma_deg))
    share = 4.0 / max(1, len(problem.engines))  # the running engines make up the thrust
    throttles = [min(0.9, float(healthy[_effector(n).index]) * share) for n in problem.engines]
    z0 += [max(throttles)] if problem.common_throttle else throttles
    z0 += [float(healthy[_effector(n).index]) for n in problem.surfaces]
    return np.clip(np.array(z0), problem.lo, problem.hi)


def _solve(problem: _Problem, z0: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]]:
    from scipy.optimize import least_squares

    sol = least_squares(problem.residual, z0, jac=problem.jacobian,
                        bounds=(problem.lo, problem.hi), method="trf", x_scale="jac",
                        ftol=1e-6, xtol=1e-6, max_nfev=problem.config.max_evaluations)
    z = np.asarray(sol.x, dtype=float)
    tol = 1e-6 * problem.half
    saturated = []
    for i, n in enumerate(problem.names):
        at_lo = z[i] <= problem.lo[i] + tol[i]
        at_hi = z[i] >= problem.hi[i] - tol[i]
        if n.startswith("spoiler") and at_lo:
            continue  # a spoiler down is its normal position, not a saturation
        if (n.startswith("engine") or n == "throttle") and at_lo:
            continue
        if at_lo or at_hi:
            saturated.append(n)
    return z, tuple(saturated)


def trim_in_place(plant: Plant, faults: FaultSchedule | Sequence[Fault] | Fault | None,
                  healthy: TrimResult, *, controlled: Sequence[str] | None = None,
                  common_throttle: bool = False, free_flight_path_if_needed: bool = False,
                  config: FeasibilityConfig | None = None,
                  el_al_damage: ElAlDamage = EL_AL_DAMAGE
                  ) -> tuple[FeasibilityResult, TrimResult]:
    """Trim ``plant`` wings level with its ``faults`` already acting on it, and leave it there.

    The episode start of a damaged aircraft that has been flying with its failure for a while
    (``Scenario.start="trimmed-damaged"``). Unlike :func:`analyse` the plant is neither set
    up nor restored: the fault layer has applied ``faults`` to it (engines seized and their
    mass gone, actuators stuck, effectiveness, hydraulic systems), right after the plant was
    trimmed healthy at the condition (``healthy``: that trim, whose effector positions are
    where stuck surfaces stay and whose state is the first guess). The unknowns, the residuals,
    the bounds (angle of attack up to the stall warning, sideslip within
    :attr:`FeasibilityConfig.beta_max_rad`, every free effector within its travel, the ratio
    changer and the lockout) and the tolerances are those of :func:`analyse` at the
    condition's flight path and zero bank; with ``common_throttle`` the running engines share
    one throttle (what an autothrottle commands), otherwise each has its own. With
    ``free_flight_path_if_needed``, where that trim fails, the trim with the flight path free
    (-10 to +15 deg, as :func:`analyse`'s) is taken if it is feasible: the aircraft then
    descends (or climbs) as its thrust and drag leave it, wings level at the condition's
    airspeed.

    Where no trim balances the aircraft (below its lowest trimmable speed) the result is the
    solver's optimum all the same: the state with the least residual, the residuals weighted
    as :func:`analyse` weighs them (1 m/s^2 of force per 0.01 rad/s^2 of moment, so the
    moments are balanced first), with the effectors that bind at their limits in
    ``saturated``; ``feasible`` is then False and ``residuals`` are the accelerations the
    aircraft starts with, at the condition's flight path. The search starts from ``healthy``
    and is deterministic.

    Args:
        plant: the plant, trimmed healthy at ``healthy.condition`` and then given its faults.
        faults: the faults acting at the start (their onsets are ignored).
        healthy: the healthy trim of ``plant`` at the condition, just before the faults.
        controlled: the effectors commanded during the episode (``None``: all); the other
            surfaces stay at their positions in ``healthy`` (the running engines' throttles are
            unknowns whatever it says, as in :func:`analyse`).
        common_throttle: one throttle for every running engine.
        free_flight_path_if_needed: take the feasible trim with the flight path free where the
            condition's flight path has none.
        config: limits and tolerances.
        el_al_damage: the proxy parameters of a reconstructed El Al damage.

    Returns:
        The :class:`FeasibilityResult` (``margins`` empty: not computed) and the same trim as a
        :class:`~ftfc_gym.aircraft.trim.TrimResult` (residuals in ft/s^2 and rad/s^2 as
        :func:`~ftfc_gym.aircraft.trim.trim` gives them, ``converged`` = ``feasible``,
        ``throttle`` the mean of the running engines', ``iterations`` the residual
        evaluations). The plant is left initialised at that state: body rates zero, the
        effectors at its positions.
    """
    cfg = config or FeasibilityConfig()
    fc = healthy.condition
    vcas_kts = float(plant["velocities/vc-kts"])
    plan = effector_plan(_fault_tuple(faults), plant.model, fc, vcas_kts, healthy.positions,
                         controlled)
    tried: list[tuple[FeasibilityResult, _Problem, np.ndarray]] = []
    for free in (False, True) if free_flight_path_if_needed else (False,):
        problem = _Problem(plant, fc, plan, 0.0, cfg, free, el_al_damage, common_throttle)
        z, saturated = _solve(problem, _initial_guess(problem, healthy.positions, healthy.alpha))
        r = _result(problem, z, problem.accelerations(z), saturated, {}, problem.positions(z),
                    vcas_kts)
        tried.append((r, problem, z))
        if r.feasible:
            break
    result, problem, z = next((t for t in tried if t[0].feasible), tried[0])
    acc = problem.accelerations(z)  # the last evaluation: the plant stays initialised at z
    positions = problem.positions(z)
    calls = sum(t[1].calls for t in tried)
    names = [a.split("/")[1] for a in _ACC]
    raw = acc.copy()
    raw[:3] /= FT  # trim.py's units: ft/s^2 and rad/s^2
    running = plan.running_engines()
    thr = [t for t, on in zip(result.throttles, running, strict=True) if on]
    trim_result = TrimResult(
        condition=fc, converged=result.feasible, max_residual=float(np.max(np.abs(raw))),
        residuals={n: float(v) for n, v in zip(names, raw, strict=True)},
        alpha=result.alpha, beta=result.beta, theta=float(plant["attitude/theta-rad"]),
        phi=0.0, gamma=result.gamma, throttle=float(np.mean(thr)) if thr else 0.0,
        positions=positions, iterations=calls, engines_running=running)
    return result, trim_result


def lowest_trimmable_speed(condition: FlightCondition,
                           faults: FaultSchedule | Sequence[Fault] | Fault | None,
                           speeds_kts: Sequence[float], *, plant: Plant | None = None,
                           plant_version: str = "v1",
                           onset_condition: str | FlightCondition | None = None,
                           free_flight_path: bool = True,
                           config: FeasibilityConfig | None = None,
                           el_al_damage: ElAlDamage = EL_AL_DAMAGE,
                           controlled: Sequence[str] | None = None
                           ) -> tuple[float | None, list[FeasibilityResult]]:
    """The lowest of ``speeds_kts`` (calibrated, kt) from which every higher one is feasible.

    ``condition`` gives altitude, weight, flaps, gear and flight path; its airspeed is replaced
    by each of ``speeds_kts`` in turn (fastest first; the sweep stops at the first infeasible
    speed; by default with the flight path free, as for wings level and heading). Returns
    that speed (``None`` if even the fastest is infeasible) and the results.
    """
    from ftfc_gym.aircraft.plant import Plant

    p = plant if plant is not None else Plant(model=plant_version)
    lowest: float | None = None
    results = []
    for v in sorted((float(s) for s in speeds_kts), reverse=True):
        fc = condition.replace(name=f"{condition.name}-{v:g}kt", vcas_kts=v, mach=None)
        r = analyse(fc, faults, plant=p, onset_condition=onset_condition,
                    free_flight_path=free_flight_path, config=config,
                    el_al_damage=el_al_damage, controlled=controlled)
        results.append(r)
        if not r.feasible:
            break
        lowest = v
    return lowest, results
