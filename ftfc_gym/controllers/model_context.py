"""What a model-based controller knows at a sample (:class:`ModelContext`): the decoded
measurement, the FDI report in force, the effector limits and the onboard rate model. Shared by
``ndi-mpc``, ``ndi-pinv`` and the gain design of ``conventional``; the identified variant
(:mod:`ftfc_gym.controllers.adaptive.identified_policy`) wraps it.

The observation layout does not say which plant version flies, so what the controller knows of
the plant beyond it is configuration (:data:`PLANT_ASSUMPTIONS`, resolved by
:func:`resolve_plant_assumption`): with plant version v1 assumed, the onboard model takes v1's
aerodynamic build-up (Hanke's spoiler roll, the inboard ailerons' share) and the limits follow
v1's outboard-aileron lockout and rudder ratio changer (:class:`PlantV1Limits`).

Which onboard aerodynamic model the controller flies is configuration too
(:data:`ONBOARD_MODELS`, resolved by :func:`onboard_aero`): ``"fit"``, a low-order fit of the
plant's tables that is not the plant (:class:`~ftfc_gym.aircraft.onboard_fit.OnboardFit`), or
``"plant-tables"``, the plant's own tables (the oracle study), which also reads the true engine
thrust when the observation carries it (``docs/onboard-model.md``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ftfc_gym.aircraft.aero_model import AeroModel
from ftfc_gym.aircraft.effectors import (
    Effector,
    effector,
    outboard_aileron_unlocked,
    stabiliser_rate_limit,
)
from ftfc_gym.aircraft.fdi_report import FdiReport
from ftfc_gym.aircraft.geometry import KT, WING_AREA_M2
from ftfc_gym.aircraft.onboard_fit import OnboardFit
from ftfc_gym.aircraft.onboard_model import FrozenRateModel, OnboardModel
from ftfc_gym.aircraft.plant_model import PlantModel, resolve_plant_model
from ftfc_gym.controllers.base import EffectorPlumbing, controlled_groups
from ftfc_gym.controllers.effector_limits import EffectorLimits
from ftfc_gym.controllers.observation_reader import Measured, ObservationReader, estimate_weight_lb

__all__ = ["AILERON_UNLOCK_STEP", "ONBOARD_MODELS", "PLANT_ASSUMPTIONS", "RUDDER_FRACTION_STEP",
           "ModelContext", "PlantV1Limits", "QuantisedFraction", "actuator_lags",
           "check_onboard_model", "check_plant_options",
           "onboard_aero", "plant_for_env", "resolve_plant_assumption"]

ONBOARD_MODELS: tuple[str, ...] = ("fit", "plant-tables")
"""The onboard aerodynamic models a model-based controller can fly: ``"fit"`` (the default of
``ndi-mpc``, ``ndi-mpc-id``, ``ndi-pinv`` and ``indi``: a least-squares fit of the tables,
:class:`~ftfc_gym.aircraft.onboard_fit.OnboardFit`, with the thrust of the engine model on the
measured N1) or ``"plant-tables"`` (the plant's own tables,
:class:`~ftfc_gym.aircraft.aero_model.AeroModel`, and the true thrust where observed: the
privileged / oracle study)."""

PLANT_ASSUMPTIONS: tuple[str, ...] = ("v0", "v1", "env")
"""The plant a model-based controller assumes: plant version ``"v0"`` or ``"v1"``,
or ``"env"``: the environment's own :class:`~ftfc_gym.aircraft.plant_model.PlantModel` (its
public ``plant_model`` attribute, custom lags and rudder schedule included)."""

RUDDER_FRACTION_STEP = 0.01
"""Quantum of the rudder ratio changer's travel fraction the limits follow (project default,
1 % of the travel, 0.25 deg): the fraction is rounded down to it and rises again only by two
quanta, so the limits (and the MPC's plan, which a change of limits discards) do not change
at every sample with the measured airspeed's noise, and the limit never exceeds the plant's."""

AILERON_UNLOCK_STEP = 0.25
"""Quantum of the outboard ailerons' lockout fraction the limits follow (project default: a
quarter of their travel, 0.25 deg of outboard flap on v1, whose lockout opens linearly over the
first degree), rounded down and rising again only by two quanta, as the rudder's. Followed
unquantised, the flap transducer's noise (0.05 deg) opened the faired ailerons by up to a few
percent of their travel at random on most samples with the flaps up, and each change of limits
discarded the MPC's plan and restarted OSQP cold (on three of four samples in the campaigns'
sensor noise)."""


def resolve_plant_assumption(spec: Any, env: Any = None) -> PlantModel:
    """The :class:`~ftfc_gym.aircraft.plant_model.PlantModel` a controller assumes.

    Args:
        spec: one of :data:`PLANT_ASSUMPTIONS`, a mapping of ``PlantModel`` fields or a
            ``PlantModel``.
        env: the environment (a Gymnasium env, a wrapper or a VecEnv), read for ``"env"``.

    Raises:
        ValueError: an unknown name, or ``"env"`` without an environment that has a
            ``plant_model``.
    """
    if isinstance(spec, str) and spec not in PLANT_ASSUMPTIONS:
        raise ValueError(f"unknown plant_version {spec!r}; valid choices: "
                         f"{list(PLANT_ASSUMPTIONS)}, a mapping of PlantModel fields or a "
                         "PlantModel")
    if spec != "env":
        return resolve_plant_model(spec)
    model = None
    for candidate in (env, getattr(env, "unwrapped", None)):
        model = getattr(candidate, "plant_model", None)
        if model is not None:
            break
    get_attr = getattr(env, "get_attr", None)
    if model is None and callable(get_attr):
        try:
            model = get_attr("plant_model", indices=[0])[0]
        except AttributeError:
            model = None
    if not isinstance(model, PlantModel):
        raise ValueError(f"plant_version='env' reads the environment's plant_model, but "
                         f"{type(env).__name__} has none; give 'v0' or 'v1'")
    return model


def check_onboard_model(name: Any) -> None:
    """Check an ``onboard_model`` option (one of :data:`ONBOARD_MODELS`).

    Raises:
        ValueError: any other value, naming the valid choices.
    """
    if not isinstance(name, str) or name not in ONBOARD_MODELS:
        raise ValueError(f"unknown onboard_model {name!r}; valid choices: "
                         f"{list(ONBOARD_MODELS)}")


def onboard_aero(name: str, plant: PlantModel) -> AeroModel | OnboardFit | None:
    """The onboard aerodynamic model ``name`` (:data:`ONBOARD_MODELS`) for the assumed plant's
    version: an :class:`OnboardFit` fitted to that version's build-up, or its tables
    (``None``: :class:`OnboardModel`'s own v0 tables)."""
    check_onboard_model(name)
    if name == "fit":
        return OnboardFit(plant.version)
    return AeroModel(plant_version="v1") if plant.is_v1 else None


def check_plant_options(surfaces: Any, plant_version: Any) -> None:
    """Check a policy's ``surfaces`` (a key of
    :data:`~ftfc_gym.controllers.base.SURFACE_SETS`) and ``plant_version`` (see
    :func:`resolve_plant_assumption`; ``"env"`` is resolved when the policy is built)."""
    controlled_groups(surfaces)
    if plant_version != "env":
        resolve_plant_assumption(plant_version)


def plant_for_env(plant_version: Any, env: Any) -> Any:
    """``plant_version`` with ``"env"`` replaced by the environment's plant: its version name,
    or the mapping of its fields when it differs from that version's nominal model (so a
    configuration stays JSON-serialisable)."""
    if plant_version != "env":
        return plant_version
    model = resolve_plant_assumption("env", env)
    return model.version if model == PlantModel(version=model.version) else model.to_dict()


def actuator_lags(plant: PlantModel, effectors: Sequence[Effector]) -> tuple[float, ...]:
    """Nominal first-order actuator time constants (s) of ``effectors`` for an onboard
    actuator model: ``plant``'s lags when it is version v1 (its ``lag_s`` overrides
    included), else the effector table's nominal ``lag_s`` (v1's; v0's plant has none)."""
    if plant.is_v1:
        return tuple(plant.lag(e) for e in effectors)
    return tuple(float(e.lag_s) for e in effectors)


class QuantisedFraction:
    """A travel fraction in [0, 1] followed in quanta with hysteresis, so that limits built on
    it change only when the fraction really moves, not with its measurement's noise.

    The fraction is rounded down to a multiple of ``step`` (never above the true one); the
    value held falls at once when the rounded fraction falls, and rises only when it is two
    steps above, or when the fraction reaches 1 (full travel: a last step that could never be
    two above).

    Args:
        step: the quantum, a fraction in (0, 1].
        minimum_steps: the fewest steps held (the value never falls below ``minimum_steps *
            step``).
    """

    def __init__(self, step: float, minimum_steps: int = 0) -> None:
        if not (math.isfinite(step) and 0.0 < step <= 1.0):
            raise ValueError(f"step must be a fraction in (0, 1], got {step!r}")
        self.step = step
        self.minimum_steps = minimum_steps
        self._held: int | None = None

    def __call__(self, fraction: float) -> float:
        """The fraction the limits use for the measured ``fraction`` (in [0, 1])."""
        steps = max(self.minimum_steps, math.floor(fraction / self.step + 1e-9))
        held = self._held
        if held is None or steps < held or steps >= held + 2 or fraction >= 1.0:
            self._held = held = steps
        return held * self.step


class PlantV1Limits:
    """Plant version v1's travel limits on the controlled surfaces: the outboard ailerons'
    lockout at the measured outboard flap angle
    (:func:`~ftfc_gym.aircraft.effectors.outboard_aileron_unlocked`: faired with the flaps up;
    followed in steps of :data:`AILERON_UNLOCK_STEP`) and the rudder ratio changer's travel at
    the measured calibrated airspeed (:class:`~ftfc_gym.aircraft.rudder_ratio.RudderRatio`,
    followed in steps of :data:`RUDDER_FRACTION_STEP`, never above the plant's).

    Args:
        plant: a v1 plant model (its rudder schedule).
        effectors: the controlled effectors, in column order.
    """

    def __init__(self, plant: PlantModel, effectors: Sequence[Effector]) -> None:
        schedule = plant.rudder_schedule
        if schedule is None:
            raise ValueError(f"PlantV1Limits needs plant version 'v1', got {plant.version!r}")
        self.schedule = schedule
        self._rudder = np.array([e.group == "rudder" for e in effectors], dtype=bool)
        self._outboard = np.array([e.locked_out_flaps_up for e in effectors], dtype=bool)
        self._min = np.array([e.min_value for e in effectors])
        self._max = np.array([e.max_value for e in effectors])
        self._i_flap = effector("flap_outboard").index
        self.reset()

    def reset(self) -> None:
        """Forget the rudder fraction and the lockout fraction followed (call at an episode
        start)."""
        self._rudder_held = QuantisedFraction(RUDDER_FRACTION_STEP, minimum_steps=1)
        self._unlock_held = QuantisedFraction(AILERON_UNLOCK_STEP)

    def rudder_fraction(self, vcas: float) -> float:
        """The rudders' travel fraction the limits use at calibrated airspeed ``vcas`` (m/s):
        the schedule's, followed in steps of :data:`RUDDER_FRACTION_STEP`
        (:class:`QuantisedFraction`, at least one step)."""
        return self._rudder_held(
            self.schedule.fraction(vcas / KT) if math.isfinite(vcas) else 1.0)

    def aileron_unlock(self, flap_deg: float) -> float:
        """The outboard ailerons' freedom the limits use at the measured outboard flap angle
        ``flap_deg`` (deg): :func:`~ftfc_gym.aircraft.effectors.outboard_aileron_unlocked`,
        followed in steps of :data:`AILERON_UNLOCK_STEP` (:class:`QuantisedFraction`: 0 at
        flaps up whatever the transducer's noise)."""
        return self._unlock_held(outboard_aileron_unlocked(flap_deg))

    def key(self, vcas: float, positions_all: np.ndarray | None) -> tuple[float, float]:
        """``(rudder fraction, outboard-aileron freedom)`` at this sample (flaps up without
        ``positions_all``, rad in ``EFFECTOR_NAMES`` order)."""
        flap = 0.0
        if positions_all is not None:
            flap = math.degrees(float(positions_all[self._i_flap]))
            if not math.isfinite(flap):
                flap = 0.0
        return self.rudder_fraction(vcas), self.aileron_unlock(flap)

    def apply(self, lower: np.ndarray, upper: np.ndarray, key: tuple[float, float]
              ) -> tuple[np.ndarray, np.ndarray]:
        """``[lower, upper]`` (rad) intersected with v1's travel at ``key``; a surface the
        report pins (a jam outside that travel) keeps its pin."""
        rudder, unlock = key
        scale = np.where(self._rudder, rudder, np.where(self._outboard, unlock, 1.0))
        lo = np.minimum(np.maximum(lower, self._min * scale), upper)
        hi = np.maximum(np.minimum(upper, self._max * scale), lo)
        return lo, hi


class ModelContext:
    """What a model-based controller knows at a sample: the decoded measurement, the FDI report,
    the effector limits and the onboard rate model (shared by ``ndi-mpc``, ``ndi-pinv`` and the
    gain design of ``conventional``).

    Args:
        reader: the observation reader.
        plumbing: the action-effector plumbing (which effectors are controlled).
        use_fdi: apply the ``fdi`` key when the layout has it (else the nominal aircraft).
        weight_lb: gross weight of the nominal aircraft, lb; ``None``: at every episode start
            the mass the ``fdi`` key reports, or, without an ``fdi`` key, the weight estimated
            from the lift (:func:`~ftfc_gym.controllers.observation_reader.estimate_weight_lb`).
            With ``use_fdi`` and an ``fdi`` key the onboard model always takes the reported mass,
            c.g., inertia and wing damage (so it follows an engine separation).
        plant: the plant assumed (``None``: plant version v0, as before plant versions); v1
            gives the onboard model v1's aerodynamic build-up and the limits
            :class:`PlantV1Limits`.
        onboard_model: one of :data:`ONBOARD_MODELS` (see :func:`onboard_aero`); the
            default ``"plant-tables"`` is the conventional controller's gain design (made
            offline), the model-based policies pass their configuration's. With
            ``"plant-tables"`` the reader takes the true thrust when observed
            (:meth:`ObservationReader.prefer_true_thrust`).
    """

    def __init__(self, reader: ObservationReader, plumbing: EffectorPlumbing, use_fdi: bool,
                 weight_lb: float | None, plant: PlantModel | None = None,
                 onboard_model: str = "plant-tables") -> None:
        self.reader = reader
        self.plumbing = plumbing
        self.use_fdi = use_fdi
        self.names = tuple(e.name for e in plumbing.controlled_effectors)
        self.plant = plant if plant is not None else PlantModel()
        v1 = self.plant.is_v1
        self.onboard_model = onboard_model
        self.model = OnboardModel(None, effectors=self.names,
                                  aero=onboard_aero(onboard_model, self.plant))
        if onboard_model == "plant-tables":
            reader.prefer_true_thrust()
        self.v1_limits = PlantV1Limits(self.plant, plumbing.controlled_effectors) if v1 else None
        self._limits_v1: tuple[float, float] | None = None
        self._sel = np.array([e.index for e in plumbing.controlled_effectors])
        self._stab = np.array([e.group == "stabiliser" for e in plumbing.controlled_effectors],
                              dtype=bool)
        self._has_stab = bool(self._stab.any())
        self._fixed_weight = weight_lb
        self.weight_lb: float = weight_lb if weight_lb is not None else 0.0
        self._nominal: dict[float, FdiReport] = {}
        self._limits_report: FdiReport | None = None  # the report and the stabiliser rate
        self._limits_rate: float | None = None  # (rad/s) the cached limits were built for
        self._limits: EffectorLimits | None = None
        self.healthy_limits = _read_only(
            EffectorLimits.from_effectors(plumbing.controlled_effectors))
        self._ones = _read_only_array(np.ones(len(self.names)))

    def start_episode(self, m: Measured) -> None:
        """Re-read the trim positions and (unless fixed) the gross weight: the reported mass
        when the ``fdi`` key is present, else the estimate from the lift."""
        self.reader.reset()
        self.plumbing.start_episode(m.action_positions)
        if self.v1_limits is not None:
            self.v1_limits.reset()
        if self._fixed_weight is not None:
            return
        if m.fdi_vector is not None:
            self.weight_lb = self.reader.fdi_weight_lb(m.fdi_vector)
        else:
            ms = m.model_state
            cl = self.model.aero.coefficients(
                mach=float(ms[6]), altitude_m=float(ms[8]), qbar_pa=float(ms[7]),
                alpha=float(ms[3]), beta=float(ms[4]), alphadot=0.0, vtas=float(ms[5]),
                pqr=m.pqr, positions=m.positions_all).CL
            self.weight_lb = round(estimate_weight_lb(m, cl, WING_AREA_M2), -2)

    def report(self, m: Measured) -> FdiReport:
        """The FDI report in force: the observed one (effectors, engines, hydraulics, mass
        properties and wing damage), or the nominal aircraft at :attr:`weight_lb`."""
        if m.fdi_vector is not None and self.use_fdi:
            return self.reader.fdi_report(m.fdi_vector)
        rep = self._nominal.get(self.weight_lb)
        if rep is None:
            rep = self._nominal[self.weight_lb] = FdiReport.nominal(self.weight_lb)
        return rep

    def limits(self, report: FdiReport, vcas: float,
               positions_all: np.ndarray | None = None) -> EffectorLimits:
        """Limits of the controlled effectors: travel and availability from the report, rate
        limits from the table (the stabiliser's scheduled on calibrated airspeed ``vcas``, m/s).
        The effectiveness is 1: the onboard model already applies the reported one. With plant
        version v1 assumed the travel also follows :class:`PlantV1Limits` at ``vcas`` and the
        outboard flap angle of ``positions_all`` (rad, ``EFFECTOR_NAMES`` order; ``None``:
        flaps up).

        Built only when the report or the stabiliser's rate moves, else the last one is
        returned: its arrays are read-only, so a caller cannot change the limits that later
        samples (and the core's ``limits is last`` check) rely on."""
        stab_rate = stabiliser_rate_limit(vcas / KT)
        rate_key = round(stab_rate, 7) if self._has_stab else None
        v1_key = (self.v1_limits.key(vcas, positions_all) if self.v1_limits is not None
                  else None)
        cached = (self._limits if report is self._limits_report and v1_key == self._limits_v1
                  else None)
        if cached is not None and rate_key == self._limits_rate:
            return cached
        healthy = self.healthy_limits  # the table's rate limits, rad/s (read-only)
        if self._has_stab:  # new arrays: the limits handed out before keep their values
            incr = _read_only_array(np.where(self._stab, stab_rate, healthy.rate_incr))
            decr = _read_only_array(np.where(self._stab, stab_rate, healthy.rate_decr))
        else:
            incr, decr = healthy.rate_incr, healthy.rate_decr
        if cached is not None:  # the same report: only the scheduled stabiliser rate moved
            self._limits = cached.with_rates(incr, decr)
        else:
            sel = self._sel
            lower = report.lower[sel]  # indexing with an array: new arrays, not the report's
            upper = np.maximum(report.upper[sel], lower)
            if self.v1_limits is not None and v1_key is not None:
                lower, upper = self.v1_limits.apply(lower, upper, v1_key)
            self._limits = _read_only(EffectorLimits(lower, upper, incr, decr, self._ones,
                                                     report.available[sel]))
        self._limits_report, self._limits_rate, self._limits_v1 = report, rate_key, v1_key
        return self._limits

    def rate_model(self, m: Measured, report: FdiReport) -> FrozenRateModel:
        """The onboard model at the measured state with p, q, r free.

        With the thrust from the engine model (N1 observed), an engine the report gives as not
        running contributes none (a windmilling fan turns, but gives no thrust)."""
        thrust = m.thrust_n
        if self.reader.thrust_source == "n1" and not all(report.engines_running):
            thrust = np.where(report.engines_running, thrust, 0.0)
        # m.model_state is in REQUIRED_STATES order (MODEL_STATES), so no mapping is built
        return self.model.rate_model_at(m.model_state, m.positions_all, thrust, report)

    def u_measured(self, m: Measured) -> np.ndarray:
        """Measured positions of the controlled effectors, rad."""
        return m.action_positions[self.plumbing.controlled]


def _read_only_array(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _read_only(limits: EffectorLimits) -> EffectorLimits:
    """``limits`` with its arrays made read-only (they are shared between samples)."""
    for name in ("lower", "upper", "rate_incr", "rate_decr", "effectiveness", "available"):
        getattr(limits, name).flags.writeable = False
    return limits
