"""Incremental nonlinear dynamic inversion (``indi``): the sensor-based rate loop.

At every control step T the controller

1. passes the measured body rates ``w`` (rad/s) and the measured positions ``u_m`` (rad) of the
   controlled surfaces through the same second-order low-pass filter
   (:class:`~ftfc_gym.controllers.adaptive.indi_filter.SecondOrderFilter`, ``wn``, ``zeta``):
   the filtered angular acceleration ``w_dot_f`` (rad/s², the derivative output on the rates)
   and the filtered positions ``u_0`` (rad) carry the same lag (synchronisation: Sieberling,
   Chu & Mulder 2010);
2. takes the rate command of the shared rate loop
   (:class:`~ftfc_gym.controllers.rate_loop.command.NdiRateCommand`: the task's rate
   reference, its integral correction and the acceleration-limited command filter) and
   advances a first-order reference model ``w_rm`` towards it with time constants ``tau``:
   ``a_rm = (r_f - w_rm) / tau``;
3. asks for the pseudo-control ``nu = a_rm + (w_rm - w) / tau_e``, rad/s², with ``tau_e``
   shorter than ``tau`` (:data:`ERROR_TIME_CONSTANT_RATIO`);
4. allocates the increment ``g(x) du = nu - w_dot_f`` with the onboard model's
   control-effectiveness matrix ``g(x)`` (FDI report applied when ``use_fdi``: availability,
   locks, effectiveness, mass properties) and the weighted, saturated, redistributed
   pseudo-inverse of ``ndi-pinv``, inside this step's travel and rate box about the measured
   positions, shifted to ``u_0`` (:func:`~ftfc_gym.controllers.effector_limits.step_box`);
5. commands the target ``u_t = u_0 + du``: as it is where the surfaces have no lag (plant
   version v0), and behind the assumed plant's nominal first-order lags (v1, with
   ``actuator_model``) through the lead
   :class:`~ftfc_gym.controllers.actuator_compensation.ActuatorCompensation`,
   ``u = u_m + k (u_t - u_m)``, which makes the surfaces follow the targets with the shorter
   time constant ``compensated_lag_s``; the box of step 4 is then the targets whose command
   keeps each lag inside its rate limit;
6. hedges the reference model (pseudo-control hedging, Johnson & Calise 2003): the part of
   ``nu`` the allocation could not deliver, ``nu_h = g du - (nu - w_dot_f)`` (zero when the
   box is not reached, against the demand when it is), is added to its derivative,
   ``w_rm+ = w_rm + T (a_rm + nu_h)``, so that a saturated axis holds the reference where the
   aircraft can follow instead of winding it up.

Only ``g(x)`` comes from the model: ``f(x)`` (the onboard aerodynamic moments) is replaced by
the measured acceleration, which is why the law tolerates the model errors that hurt NDI
(Grondman et al. 2018; Sieberling et al. 2010); its price is the sensitivity to the filter's
and the actuators' delays (van 't Veld et al. 2018).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ftfc_gym._config import coerce_config
from ftfc_gym.controllers.actuator_compensation import (
    COMPENSATED_LAG_S,
    check_compensated_lag,
    plant_compensation,
)
from ftfc_gym.controllers.adaptive.indi_filter import SecondOrderFilter
from ftfc_gym.controllers.base import (
    DelegatingPolicy,
    EffectorPlumbing,
    PredictorPolicy,
    controlled_groups,
    env_inputs,
)
from ftfc_gym.controllers.config_fields import check_field_types
from ftfc_gym.controllers.effector_limits import travel_box
from ftfc_gym.controllers.model_context import (
    ModelContext,
    check_onboard_model,
    check_plant_options,
    plant_for_env,
    resolve_plant_assumption,
)
from ftfc_gym.controllers.ndi_mpc.config import CONTROL_DT_S, REFERENCE_TIME_CONSTANTS
from ftfc_gym.controllers.observation_reader import ObservationReader
from ftfc_gym.controllers.rate_loop.command import (
    ATTAINED_TOL,
    ATTITUDE_LOOP,
    ATTITUDE_TIME_CONSTANTS,
    INTEGRAL_GAIN,
    INTEGRAL_LIMIT_DEG_S,
    NdiRateCommand,
)
from ftfc_gym.controllers.rate_loop.settings import (
    POLICY_ACCEL_LIMIT,
    check_rate_loop_settings,
    positive_triple,
    rate_loop_config_from_dict,
)
from ftfc_gym.controllers.solvers.pseudo_inverse import pseudo_inverse_allocate
from ftfc_gym.guidance import AttitudeToRatesConfig

__all__ = ["ERROR_TIME_CONSTANT_RATIO", "FILTER_DAMPING", "FILTER_NATURAL_FREQUENCY_RAD_S",
           "IndiConfig", "IndiController", "IndiPolicy"]

FILTER_NATURAL_FREQUENCY_RAD_S = 20.0
"""Default ``wn`` of the acceleration and position filter, rad/s (project default, chosen on
seeds 0-4 against 12 and 30 rad/s): an eighth of the 50 Hz control rate's Nyquist frequency.
Its group delay at low frequency, ``2 zeta / wn`` = 0.07 s, costs 13 deg of phase at the
3.3 rad/s of the rate loop; on the default sensor noise (0.05 deg/s per sample on the rates)
the filtered acceleration's noise is about ``sigma sqrt(T wn³ / (4 zeta))`` = 0.4 deg/s², a
tenth of the command filter's roll-acceleration limit."""

FILTER_DAMPING = 0.7
"""Default ``zeta`` of that filter (project default: about Butterworth, no resonance peak)."""

ERROR_TIME_CONSTANT_RATIO = 0.5
"""Default ``tau_e / tau``: the feedback of the reference model's error is this much faster than
the reference model (project default, chosen on seeds 0-4). It must stay below 1: at
``tau_e = tau`` the reference model cancels out of ``nu = (r_f - w_rm) / tau + (w_rm - w) / tau_e
= (r_f - w) / tau``, and with it the hedging."""



@dataclass(frozen=True)
class IndiConfig:
    """Settings of :class:`IndiPolicy` (project defaults).

    Attributes:
        reference_time_constants: (3,) time constants ``tau`` (roll, pitch, yaw), s, of the
            first-order rate reference model on the rate and manoeuvre tasks (> 0), as
            ``ndi-mpc``'s.
        attitude_time_constants: (3,) ``tau`` on the attitude task, s (> 0), as ``ndi-mpc``'s
            (:data:`~ftfc_gym.controllers.rate_loop.command.ATTITUDE_TIME_CONSTANTS`).
        error_time_constants: (3,) ``tau_e``, s (> 0), of the feedback of the reference
            model's error ``(w_rm - w) / tau_e``; ``None``: the task's ``tau`` times
            :data:`ERROR_TIME_CONSTANT_RATIO`. On an axis where ``tau_e = tau`` the reference
            model, and so the hedging, has no effect on the command.
        accel_limit: (3,) angular-acceleration limit of the command filter, rad/s².
        integral_gain, integral_limit_deg_s: integral action on the rate error (1/s, deg/s),
            as ``ndi-mpc``'s (:class:`~ftfc_gym.controllers.rate_loop.command.RateIntegral`).
        filter_natural_frequency_rad_s: ``wn`` of the synchronised second-order filter on the
            rates and the surface positions, rad/s (> 0, below the Nyquist frequency).
        filter_damping: ``zeta`` of that filter (> 0).
        hedging: pseudo-control hedging of the reference model (``False``: the model runs
            free, for comparison).
        weights: allocation weight per controlled surface (scalar or one per surface, > 0):
            larger moves the surface less.
        use_fdi: apply the FDI report (the ``fdi`` key) to the effectiveness and the limits.
        attitude: gains of the attitude -> body-rate inversion (attitude task); default
            :data:`~ftfc_gym.controllers.rate_loop.command.ATTITUDE_LOOP`.
        weight_lb: gross weight of the onboard model, lb; ``None``: estimated per episode.
        surfaces: the surfaces allocated, a key of
            :data:`~ftfc_gym.controllers.base.SURFACE_SETS` (``"auto"`` default: the flight
            spoilers too when the env offers them), as ``ndi-mpc``'s.
        plant_version: the plant the control-effectiveness model and the limits assume
            (``"env"`` default: the environment's; ``"v0"``, ``"v1"`` or a mapping of
            ``PlantModel`` fields), as ``ndi-mpc``'s.
        onboard_model: the onboard aerodynamic model, one of
            :data:`~ftfc_gym.controllers.model_context.ONBOARD_MODELS`: ``"fit"`` (default, a
            low-order fit of the tables that is not the plant, with the engine model's thrust
            from N1) or ``"plant-tables"`` (the plant's own tables and the true thrust where
            observed: the oracle study); its control effectiveness; see ``docs/onboard-model.md``.
        actuator_model: compensate the assumed plant's nominal first-order actuator lags
            (:class:`~ftfc_gym.controllers.actuator_compensation.ActuatorCompensation`: a
            lead on the command that speeds the lag up to ``compensated_lag_s``, inside the
            rate box taken through the lag); ``False``: command the increment as if it
            appeared at once. No effect where the assumed plant has no lag (plant version
            v0).
        compensated_lag_s: with ``actuator_model``, the time constant ``tau_c`` the surfaces
            follow the law's targets with, s (>= 0, default :data:`COMPENSATED_LAG_S`). The
            lead gain, which multiplies the noise on the commands, is capped where a surface
            with the shortest lag of its bracket reaches the target in one sample (3.0 on
            v1), so values below that lag (0.0495 s on v1) give the same law.
    """

    reference_time_constants: tuple = REFERENCE_TIME_CONSTANTS
    attitude_time_constants: tuple = ATTITUDE_TIME_CONSTANTS
    error_time_constants: tuple | None = None
    accel_limit: tuple = POLICY_ACCEL_LIMIT
    integral_gain: float = INTEGRAL_GAIN
    integral_limit_deg_s: float = INTEGRAL_LIMIT_DEG_S
    filter_natural_frequency_rad_s: float = FILTER_NATURAL_FREQUENCY_RAD_S
    filter_damping: float = FILTER_DAMPING
    hedging: bool = True
    weights: float | tuple = 1.0
    use_fdi: bool = True
    attitude: AttitudeToRatesConfig = ATTITUDE_LOOP
    weight_lb: float | None = None
    surfaces: str = "auto"
    plant_version: Any = "env"
    onboard_model: str = "fit"
    actuator_model: bool = True
    compensated_lag_s: float = COMPENSATED_LAG_S

    def __post_init__(self) -> None:
        check_field_types(self)
        object.__setattr__(self, "reference_time_constants", positive_triple(
            "reference_time_constants", self.reference_time_constants))
        check_plant_options(self.surfaces, self.plant_version)
        if self.error_time_constants is not None:
            object.__setattr__(self, "error_time_constants", positive_triple(
                "error_time_constants", self.error_time_constants))
        check_rate_loop_settings(self)
        check_compensated_lag(self.compensated_lag_s)
        for name in ("filter_natural_frequency_rad_s", "filter_damping"):
            val = getattr(self, name)
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not (
                    math.isfinite(val) and val > 0.0):
                raise ValueError(f"{name} must be a positive number, got {val!r}")
        check_onboard_model(self.onboard_model)
        for name in ("hedging", "use_fdi", "actuator_model"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        w = np.atleast_1d(np.asarray(self.weights, dtype=float))
        if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
            raise ValueError(f"weights must be positive (scalar or per surface), got "
                             f"{self.weights!r}")
        if not isinstance(self.weights, (int, float)):
            object.__setattr__(self, "weights", tuple(float(x) for x in w))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> IndiConfig:
        """Build from a mapping; unknown keys raise ``ValueError`` naming the valid ones;
        ``attitude`` may be a mapping overriding some of ``ATTITUDE_LOOP``'s fields."""
        return rate_loop_config_from_dict(cls, data)


class IndiController:
    """One sub-environment's INDI rate loop (see the module's docstring for the law).

    Args:
        config: the settings.
        reader: the observation reader of the environment.
    """

    def __init__(self, config: IndiConfig, reader: ObservationReader) -> None:
        self.config = config
        self.reader = reader
        self.plumbing = EffectorPlumbing(reader.action_effectors,
                                         controlled_groups(config.surfaces,
                                                           reader.action_effectors))
        plant = resolve_plant_assumption(config.plant_version)
        self.ctx = ModelContext(reader, self.plumbing, config.use_fdi, config.weight_lb, plant,
                                onboard_model=config.onboard_model)
        m = len(self.ctx.names)
        w = np.atleast_1d(np.asarray(config.weights, dtype=float))
        self._w = np.full(m, float(w[0])) if w.size == 1 else w
        if self._w.shape != (m,):
            raise ValueError(f"weights has {w.size} values but {m} surfaces are controlled")
        self.dt = reader.dt
        self.command = NdiRateCommand(reader, config.attitude, np.asarray(config.accel_limit),
                                      config.integral_gain, config.integral_limit_deg_s,
                                      self.dt, (config.reference_time_constants,
                                                config.attitude_time_constants))
        self._tau = np.asarray(self.command.time_constants, dtype=float)
        tau_e = config.error_time_constants
        self._tau_e = (ERROR_TIME_CONSTANT_RATIO * self._tau if tau_e is None
                       else np.asarray(tau_e, dtype=float))
        wn, zeta = config.filter_natural_frequency_rad_s, config.filter_damping
        self.rate_filter = SecondOrderFilter(wn, zeta, self.dt, 3)
        self.position_filter = SecondOrderFilter(wn, zeta, self.dt, m)
        self.reference_model = np.zeros(3)
        """The hedged reference model's rates ``w_rm``, rad/s (after the last sample)."""
        self.hedge = np.zeros(3)
        """The last sample's hedging signal ``nu_h``, rad/s² (zero when not saturated)."""
        self.pseudo_control = np.zeros(3)
        """The last sample's pseudo-control ``nu``, rad/s²."""
        self.acceleration = np.zeros(3)
        """The last sample's filtered angular acceleration ``w_dot_f``, rad/s²."""
        self._zeros = np.zeros(m)
        self.actuators = plant_compensation(plant, self.plumbing.controlled_effectors, self.dt,
                                            config.actuator_model, config.compensated_lag_s)
        """The nominal lags compensated (all zero without ``actuator_model`` or a lag), the
        lead capped for the short end of each surface's lag bracket (``lag_bracket_s``)."""

    def act(self, obs: Mapping[str, np.ndarray], episode_start: bool) -> np.ndarray:
        """The normalised action for one observation (``episode_start``: a new episode)."""
        m = self.reader.read(obs)
        ctx = self.ctx
        if episode_start:
            ctx.start_episode(m)
            self.command.reset()
            self.rate_filter.reset()
            self.position_filter.reset()
            self.reference_model[:] = m.pqr
        report = ctx.report(m)
        limits = ctx.limits(report, m.vcas)
        _, g = ctx.rate_model(m, report).evaluate(m.pqr)
        u_meas = ctx.u_measured(m)
        _, wdot_f = self.rate_filter(m.pqr)
        u0, _ = self.position_filter(u_meas)
        _, r_f = self.command(obs, m)
        w_rm = self.reference_model
        a_rm = (r_f - w_rm) / self._tau
        nu = a_rm + (w_rm - m.pqr) / self._tau_e
        dnu = nu - wdot_f
        lo, hi = travel_box(limits, u_meas, self.config.use_fdi)
        act = self.actuators
        t_lo, t_hi = act.target_box(lo, hi, limits.rate_incr, limits.rate_decr, u_meas)
        du = pseudo_inverse_allocate(g, dnu, t_lo - u0, t_hi - u0, self._w, self._zeros)
        hedge = g.dot(du) - dnu
        self.command.attained = bool(np.all(np.abs(hedge) < ATTAINED_TOL))
        self.hedge[:] = hedge if self.config.hedging else 0.0
        self.reference_model[:] = w_rm + self.dt * (a_rm + self.hedge)
        self.pseudo_control[:] = nu
        self.acceleration[:] = wdot_f
        u_cmd = act.command(u0 + du, u_meas)
        return self.plumbing.action(u_cmd, self.reader.throttle_command(obs))


class IndiPolicy(DelegatingPolicy):
    """Incremental NDI (``indi``): filtered angular-acceleration feedback, synchronised
    surface-position feedback, the onboard control effectiveness only, pseudo-control hedging."""

    name = "indi"

    def __init__(self, config: IndiConfig, reader_factory: Callable[[], ObservationReader],
                 action_size: int) -> None:
        """Build from a configuration, a factory of observation readers (one per
        sub-environment) and the length of the action vector."""
        self.config = config
        self._predictor = PredictorPolicy(lambda: IndiController(config, reader_factory()),
                                          action_size, self.name)

    @classmethod
    def from_env(cls, env: Any, config: Any = None) -> IndiPolicy:
        """Build for an environment; ``config``: ``None``, :class:`IndiConfig` or mapping."""
        cfg = coerce_config(IndiConfig, config)
        if cfg.plant_version == "env":
            cfg = dataclasses.replace(cfg, plant_version=plant_for_env("env", env))
        layout, dt, n = env_inputs(env, CONTROL_DT_S)
        return cls(cfg, lambda: ObservationReader(layout, dt), n)
