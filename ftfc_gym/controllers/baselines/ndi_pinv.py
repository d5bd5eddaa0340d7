"""NDI with the weighted, saturated, redistributed pseudo-inverse allocation, no MPC
(``ndi-pinv``): ``v = (r - x) / tau - f(x)``, ``g(x) u = v`` inside this sample's travel and
rate box, with the same onboard model and FDI use as ``ndi-mpc``. Behind the assumed plant's
first-order actuator lags (plant version v1) the allocated deflections are targets that a lead
on the command makes the surfaces follow with a short time constant
(:class:`~ftfc_gym.controllers.actuator_compensation.ActuatorCompensation`, as ``indi``'s): the
inversion's ``u`` is where the surfaces are meant to be now, which a 0.15 s lag followed
uncompensated puts inside the attitude loop's bandwidth."""

from __future__ import annotations

import dataclasses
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

__all__ = ["NdiPinvConfig", "NdiPinvPolicy"]


@dataclass(frozen=True)
class NdiPinvConfig:
    """Settings of :class:`NdiPinvPolicy` (project defaults).

    Attributes:
        reference_time_constants: (3,) time constants of the commanded first-order rate
            response (roll, pitch, yaw), s: ``v = (x_1 - x) / T - f(x)`` with ``x_1`` the
            first step of the same reference model as ``ndi-mpc``'s (acceleration-limited).
        accel_limit: (3,) angular-acceleration limit of that reference model, rad/s².
        integral_gain, integral_limit_deg_s: integral action on the rate error, as
            ``ndi-mpc``'s (:class:`~ftfc_gym.controllers.rate_loop.command.RateIntegral`).
        attitude_time_constants: (3,) time constants of that response on the attitude task,
            s (> 0), in place of ``reference_time_constants``, as ``ndi-mpc``'s
            (:data:`~ftfc_gym.controllers.rate_loop.command.ATTITUDE_TIME_CONSTANTS`).
        weights: allocation weight per controlled surface (scalar or one per surface, > 0):
            larger moves the surface less.
        use_fdi: apply the FDI report (the ``fdi`` key) to the model and the limits.
        attitude: gains of the attitude -> body-rate inversion (attitude task); default
            :data:`~ftfc_gym.controllers.rate_loop.command.ATTITUDE_LOOP`.
        weight_lb: gross weight of the onboard model, lb; ``None``: estimated per episode.
        surfaces: the surfaces allocated, a key of
            :data:`~ftfc_gym.controllers.base.SURFACE_SETS` (``"auto"`` default: the flight
            spoilers too when the env offers them), as ``ndi-mpc``'s.
        plant_version: the plant the onboard model and the limits assume (``"env"`` default:
            the environment's; ``"v0"``, ``"v1"`` or a mapping of ``PlantModel`` fields), as
            ``ndi-mpc``'s.
        onboard_model: the onboard aerodynamic model, one of
            :data:`~ftfc_gym.controllers.model_context.ONBOARD_MODELS`: ``"fit"`` (default, a
            low-order fit of the tables that is not the plant, with the engine model's thrust
            from N1) or ``"plant-tables"`` (the plant's own tables and the true thrust where
            observed: the oracle study), as ``ndi-mpc``'s; see ``docs/onboard-model.md``.
        actuator_model: compensate the assumed plant's nominal first-order actuator lags
            (a lead on the command that speeds each lag up to ``compensated_lag_s``, inside the
            rate box taken through the lag), as ``indi``'s; ``False``: command the allocated
            deflections as if the surfaces followed at once. No effect where the assumed plant
            has no lag (plant version v0).
        compensated_lag_s: with ``actuator_model``, the time constant the surfaces follow the
            allocated deflections with, s (>= 0; default
            :data:`~ftfc_gym.controllers.actuator_compensation.COMPENSATED_LAG_S`, ``indi``'s).
    """

    reference_time_constants: tuple = REFERENCE_TIME_CONSTANTS
    accel_limit: tuple = POLICY_ACCEL_LIMIT
    integral_gain: float = INTEGRAL_GAIN
    integral_limit_deg_s: float = INTEGRAL_LIMIT_DEG_S
    attitude_time_constants: tuple = ATTITUDE_TIME_CONSTANTS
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
        if not isinstance(self.actuator_model, bool):
            raise TypeError(f"actuator_model must be True or False, got "
                            f"{self.actuator_model!r}")
        check_compensated_lag(self.compensated_lag_s)
        object.__setattr__(self, "reference_time_constants", positive_triple(
            "reference_time_constants", self.reference_time_constants))
        check_rate_loop_settings(self)
        w = np.atleast_1d(np.asarray(self.weights, dtype=float))
        if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
            raise ValueError(f"weights must be positive (scalar or per surface), got "
                             f"{self.weights!r}")
        check_plant_options(self.surfaces, self.plant_version)
        check_onboard_model(self.onboard_model)
        if not isinstance(self.weights, (int, float)):
            object.__setattr__(self, "weights", tuple(float(x) for x in w))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> NdiPinvConfig:
        """Build from a mapping; unknown keys raise ``ValueError`` naming the valid ones;
        ``attitude`` may be a mapping overriding some of ``ATTITUDE_LOOP``'s fields."""
        return rate_loop_config_from_dict(cls, data)


class _NdiPinvController:
    def __init__(self, config: NdiPinvConfig, reader: ObservationReader) -> None:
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
        self._command = NdiRateCommand(reader, config.attitude, np.asarray(config.accel_limit),
                                       config.integral_gain, config.integral_limit_deg_s, self.dt,
                                       (config.reference_time_constants,
                                        config.attitude_time_constants))
        self._alpha = self.dt / np.asarray(self._command.time_constants)
        self._decay = (1.0 - self._alpha).tolist()  # first_order_horizon's one-step decay
        self.actuators = plant_compensation(plant, self.plumbing.controlled_effectors, self.dt,
                                            config.actuator_model, config.compensated_lag_s)
        """The assumed plant's nominal lags compensated (the identity without
        ``actuator_model`` or on plant v0)."""

    def act(self, obs: Mapping[str, np.ndarray], episode_start: bool) -> np.ndarray:
        m = self.reader.read(obs)
        ctx = self.ctx
        if episode_start:
            ctx.start_episode(m)
            self._command.reset()
        report = ctx.report(m)
        limits = (ctx.limits(report, m.vcas) if getattr(ctx, "v1_limits", None) is None
                  else ctx.limits(report, m.vcas, m.positions_all))
        f, g = ctx.rate_model(m, report).evaluate(m.pqr)
        u_prev = ctx.u_measured(m)
        _, filtered = self._command(obs, m)
        # the first step of first_order_horizon(pqr, filtered, alpha) and the NDI law on
        # Python floats (the same operations: (1 - alpha)**1 is exact)
        dt = self.dt
        v = np.array([(r + d * (x - r) - x) / dt - fi for r, d, x, fi in zip(
            filtered.tolist(), self._decay, m.pqr.tolist(), f.tolist(), strict=True)])
        lo, hi = travel_box(limits, u_prev, self.config.use_fdi)
        act = self.actuators
        t_lo, t_hi = act.target_box(lo, hi, limits.rate_incr, limits.rate_decr, u_prev)
        u = pseudo_inverse_allocate(g, v, t_lo, t_hi, self._w, u_prev)
        # the same BLAS product as g @ u; a NaN error counts as not attained, as np.max's
        self._command.attained = all(abs(a - b) < ATTAINED_TOL for a, b in zip(
            g.dot(u).tolist(), v.tolist(), strict=True))
        u_cmd = act.command(u, u_prev)
        return self.plumbing.action(u_cmd, self.reader.throttle_command(obs))


class NdiPinvPolicy(DelegatingPolicy):
    """NDI with pseudo-inverse allocation (``ndi-pinv``), no MPC."""

    name = "ndi-pinv"

    def __init__(self, config: NdiPinvConfig, reader_factory: Callable[[], ObservationReader],
                 action_size: int,
                 controller_hook: Callable[[_NdiPinvController], _NdiPinvController] | None = None,
                 ) -> None:
        """``controller_hook``, if given, is applied to every per-sub-environment controller
        when it is built (the identified variant wraps the controller's model context)."""
        self.config = config

        def build() -> _NdiPinvController:
            controller = _NdiPinvController(config, reader_factory())
            return controller if controller_hook is None else controller_hook(controller)

        self._predictor = PredictorPolicy(build, action_size, self.name)

    @classmethod
    def from_env(cls, env: Any, config: Any = None) -> NdiPinvPolicy:
        """Build for an environment; ``config``: ``None``, :class:`NdiPinvConfig` or mapping."""
        return cls(*cls.env_parts(env, config))

    @staticmethod
    def env_parts(env: Any, config: Any = None,
                  ) -> tuple[NdiPinvConfig, Callable[[], ObservationReader], int]:
        """The constructor's ``(config, reader_factory, action_size)`` for an environment."""
        cfg = coerce_config(NdiPinvConfig, config)
        if cfg.plant_version == "env":
            cfg = dataclasses.replace(cfg, plant_version=plant_for_env("env", env))
        layout, dt, n = env_inputs(env, CONTROL_DT_S)
        return cfg, (lambda: ObservationReader(layout, dt)), n
