"""The NDI + MPC + control-allocation controller as a Stable-Baselines3-style policy.

:class:`NdiMpcPolicy` implements SB3's predictor protocol
(``predict(observation, state=None, episode_start=None, deterministic=True) -> (action,
state)``) plus ``reset()``, so SB3's ``evaluate_policy``, a VecEnv (batched observations: one
controller per sub-environment) and the project's own runner all run it. It is built from an
environment with :meth:`NdiMpcPolicy.from_env` and reads observations only through the
documented layout (:mod:`ftfc_gym.envs.layout`, via :mod:`.observation`).

One control step (sample time ``T`` = the environment's control step):

1. decode the observation (:class:`~.observation.ObservationReader`);
2. the rate reference from the outer loop (:class:`~.rate_reference.RateReferenceSource`) and,
   over the horizon, a first-order reference model per axis from the measured rates towards it
   (time constants ``NdiMpcConfig.reference_time_constants``, on the attitude task
   ``NdiMpcPolicyConfig.attitude_time_constants``; the layout has no reference
   preview, so the reference itself is held over the horizon);
3. the onboard model ``f(x)``, ``g(x)`` of the body-rate dynamics at the measured state (with
   the measured alpha-dot, flaps and gear) with the FDI report applied, its effectors, mass,
   c.g., inertia and wing damage (:class:`ftfc_gym.aircraft.onboard_model.OnboardModel`);
   without an ``fdi`` key (FDI mode ``none``) or with ``use_fdi=False`` the nominal aircraft;
4. the MPC QP with the NDI embedded and the allocation (:class:`~.ndi_mpc_core.NdiMpcCore`);
5. the deflections (rad) mapped to the normalised action with ``Effector.normalise``.

The controlled effectors are the action effectors among the paper's surface groups (ailerons,
elevators, stabiliser, rudders). Other action effectors (``effectors="all"``: spoilers, flaps,
gear, engines) are held at their positions at the episode start (trim); engine throttles follow
the manoeuvre task's ``cmd/throttle`` target when the layout has it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, Protocol

import numpy as np

from ftfc_gym._config import check_keys, coerce_config
from ftfc_gym.aircraft.effectors import Effector, stabiliser_rate_limit
from ftfc_gym.aircraft.fdi_report import FdiReport
from ftfc_gym.aircraft.geometry import KT, WING_AREA_M2
from ftfc_gym.aircraft.onboard_model import FrozenRateModel, OnboardModel
from ftfc_gym.guidance import AttitudeToRatesConfig

from .effector_limits import EffectorLimits
from .fallback import Fallback
from .ndi_mpc_config import NdiMpcConfig
from .ndi_mpc_core import Diagnostics, NdiMpcCore
from .observation import Measured, ObservationReader, estimate_weight_lb, layout_of
from .rate_loop_settings import (
    POLICY_ACCEL_LIMIT,
    check_rate_loop_settings,
    rate_loop_config_from_dict,
)
from .rate_reference import (
    ATTITUDE_LOOP,
    ATTITUDE_TIME_CONSTANTS,
    INTEGRAL_GAIN,
    INTEGRAL_LIMIT_DEG_S,
    NdiRateCommand,
    first_order_horizon,
)

__all__ = [
    "CONTROLLED_GROUPS",
    "DiagnosticsLog",
    "EffectorPlumbing",
    "ModelContext",
    "NdiMpcPolicy",
    "NdiMpcPolicyConfig",
    "PredictorPolicy",
    "POLICY_ACCEL_LIMIT",
    "REFERENCE_SHAPING",
    "control_dt_of",
    "env_inputs",
]

CONTROLLED_GROUPS: tuple[str, ...] = ("aileron", "elevator", "stabiliser", "rudder")
"""Effector groups the model-based controllers allocate (the paper's 11 surfaces)."""

REFERENCE_SHAPING: tuple[str, ...] = ("first_order", "hold")
"""How the rate reference is laid over the MPC horizon (after the command filter): a
first-order reference model from the measured rates (``first_order``) or the filtered
reference itself (``hold``)."""


def control_dt_of(env: Any, default: float | None = None) -> float:
    """The control step (s) of an environment: ``control_dt`` or ``dt`` of the (unwrapped)
    env, ``metadata["control_dt"]``, or ``default``."""
    for candidate in (env, getattr(env, "unwrapped", None)):
        for name in ("control_dt", "dt"):
            val = getattr(candidate, name, None)
            if isinstance(val, (int, float)) and math.isfinite(val) and val > 0:
                return float(val)
        meta = getattr(candidate, "metadata", None) or {}
        if isinstance(meta, Mapping) and isinstance(meta.get("control_dt"), (int, float)):
            return float(meta["control_dt"])
    get_attr = getattr(env, "get_attr", None)
    if callable(get_attr):
        for name in ("control_dt", "dt"):
            try:
                val = get_attr(name, indices=[0])[0]
            except AttributeError:
                continue
            if isinstance(val, (int, float)) and val > 0:
                return float(val)
    if default is None:
        raise TypeError(f"cannot find the control step of {type(env).__name__} (no control_dt "
                        "or dt attribute); pass the sample time in the configuration")
    return float(default)


def env_inputs(env: Any, default_dt: float | None = None) -> tuple[Any, float, int]:
    """``(layout, control_dt, n_action)`` of an environment, checked against its action space."""
    layout = layout_of(env)
    dt = control_dt_of(env, default_dt)
    n_action = len(layout.keys["effectors"])
    shape = getattr(getattr(env, "action_space", None), "shape", None)
    if shape and int(np.prod(shape)) != n_action:
        raise ValueError(f"the action space has shape {shape} but the layout lists {n_action} "
                         "action effectors")
    return layout, dt, n_action


# ----------------------------------------------------------------------------------------------
# configuration
@dataclass(frozen=True)
class NdiMpcPolicyConfig:
    """Settings of :class:`NdiMpcPolicy` (project defaults that fly every task).

    Attributes:
        mpc: the NDI + MPC core settings (N, T, Q, Qu, Ru, approximation, solver, FDI use).
            ``sample_time`` is replaced by the environment's control step in ``from_env``.
        attitude: gains of the attitude -> body-rate inversion (attitude task); default
            :data:`~.rate_reference.ATTITUDE_LOOP` (a mapping in :meth:`from_dict` overrides some
            of its fields).
        reference_shaping: one of :data:`REFERENCE_SHAPING`.
        accel_limit: (3,) angular-acceleration limit of the reference model (roll, pitch, yaw),
            rad/s² (> 0): the command filter :class:`~.rate_reference.CommandFilter`.
        integral_gain: integral action on the rate error added to the reference, 1/s (>= 0;
            0 disables; see :class:`~.rate_reference.RateIntegral`).
        integral_limit_deg_s: bound of that correction per axis, deg/s (> 0).
        attitude_time_constants: (3,) time constants (roll, pitch, yaw) of the rate reference
            model on the attitude task, s (> 0), in place of ``mpc.reference_time_constants``
            (:data:`~.rate_reference.ATTITUDE_TIME_CONSTANTS`).
        weight_lb: gross weight of the nominal onboard model, lb; ``None``: the mass the
            ``fdi`` key reports at every episode start, or without that key the weight
            estimated from the lift (:func:`~.observation.estimate_weight_lb`). With FDI in
            use the reported mass properties always apply (see :class:`ModelContext`).
        flap_deg: flap angle assumed when the ``flap`` state channel is not observed, deg
            (project default 0).
        diagnostics_size: length of the diagnostics ring buffer (>= 1).
    """

    mpc: NdiMpcConfig = field(default_factory=NdiMpcConfig)
    attitude: AttitudeToRatesConfig = ATTITUDE_LOOP
    reference_shaping: str = "first_order"
    accel_limit: tuple = POLICY_ACCEL_LIMIT
    integral_gain: float = INTEGRAL_GAIN
    integral_limit_deg_s: float = INTEGRAL_LIMIT_DEG_S
    attitude_time_constants: tuple = ATTITUDE_TIME_CONSTANTS
    weight_lb: float | None = None
    flap_deg: float = 0.0
    diagnostics_size: int = 4096

    def __post_init__(self) -> None:
        if not isinstance(self.mpc, NdiMpcConfig):
            raise TypeError(f"mpc must be an NdiMpcConfig, got {type(self.mpc).__name__}")
        if not isinstance(self.attitude, AttitudeToRatesConfig):
            raise TypeError(f"attitude must be an AttitudeToRatesConfig, got "
                            f"{type(self.attitude).__name__}")
        if self.reference_shaping not in REFERENCE_SHAPING:
            raise ValueError(f"unknown reference_shaping {self.reference_shaping!r}; valid "
                             f"choices: {', '.join(REFERENCE_SHAPING)}")
        check_rate_loop_settings(self)
        if not math.isfinite(self.flap_deg) or not 0.0 <= self.flap_deg <= 30.0:
            raise ValueError(f"flap_deg must lie in [0, 30] deg, got {self.flap_deg!r}")
        if (isinstance(self.diagnostics_size, bool) or not isinstance(self.diagnostics_size, int)
                or self.diagnostics_size < 1):
            raise ValueError(f"diagnostics_size must be an integer >= 1, got "
                             f"{self.diagnostics_size!r}")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> NdiMpcPolicyConfig:
        """Build from a mapping. Keys of :class:`NdiMpcConfig` may be given at the top level
        or under ``mpc``; ``attitude`` is a mapping of :class:`AttitudeToRatesConfig` keys.
        Unknown keys raise ``ValueError`` naming the valid ones."""
        if not isinstance(data, Mapping):
            raise TypeError(f"NdiMpcPolicyConfig.from_dict expects a mapping, got "
                            f"{type(data).__name__}")
        own = [f.name for f in fields(cls)]
        core = [f.name for f in fields(NdiMpcConfig)]
        check_keys(data, own + core, "NdiMpcPolicyConfig")
        kwargs = {k: v for k, v in data.items() if k in own}
        mpc = data.get("mpc", {})
        if isinstance(mpc, NdiMpcConfig):
            mpc = mpc.to_dict()
        if isinstance(mpc, Mapping):  # the given keys over the defaults, top-level ones last
            kwargs["mpc"] = NdiMpcConfig.from_dict(
                {**mpc, **{k: v for k, v in data.items() if k in core}})
        return rate_loop_config_from_dict(cls, kwargs)

    @classmethod
    def coerce(cls, config: Any) -> NdiMpcPolicyConfig:
        """Accept ``None``, an :class:`NdiMpcPolicyConfig`, an :class:`NdiMpcConfig` or a
        mapping (see :meth:`from_dict`)."""
        if isinstance(config, NdiMpcConfig):
            return cls(mpc=config)
        return coerce_config(cls, config)


# ----------------------------------------------------------------------------------------------
# diagnostics
_FALLBACK_CODES: dict[str, int] = {kind: kind.code for kind in Fallback}
"""Fallback kind (or its ``str`` value: a ``StrEnum`` hashes as its value) -> log code."""

class DiagnosticsLog:
    """Ring buffer of per-step diagnostics (preallocated; scalars only).

    Arrays (length ``size``, oldest overwritten): ``step_time_s`` (s), ``iterations``,
    ``fallback`` (the :attr:`~.fallback.Fallback.code` of the step's fallback: 0 none,
    1 weighted_qp, 2 shifted_plan, 3 short_horizon, 4 pseudo_inverse), ``solved`` (the MPC
    reported solved), ``moment_residual`` (rad/s²). :meth:`arrays` returns them in time order;
    :meth:`fallback_counts` counts them by name.
    """

    def __init__(self, size: int) -> None:
        self.size = int(size)
        self.step_time_s = np.zeros(self.size)
        self.iterations = np.zeros(self.size, dtype=np.int64)
        self.fallback = np.zeros(self.size, dtype=np.int8)
        self.solved = np.zeros(self.size, dtype=bool)
        self.moment_residual = np.zeros(self.size)
        self.count = 0

    def clear(self) -> None:
        """Forget every entry."""
        self.count = 0

    def record(self, d: Diagnostics) -> None:
        """Store one step's diagnostics."""
        i = self.count % self.size
        self.step_time_s[i] = d.step_time_s
        self.iterations[i] = d.iterations
        code = _FALLBACK_CODES.get(d.fallback)
        self.fallback[i] = Fallback(d.fallback).code if code is None else code
        self.solved[i] = d.status == "solved"
        self.moment_residual[i] = d.moment_residual
        self.count += 1

    def arrays(self) -> dict[str, np.ndarray]:
        """The stored entries in time order (copies)."""
        n = min(self.count, self.size)
        start = self.count % self.size if self.count > self.size else 0
        order = (np.arange(n) + start) % self.size
        return {name: getattr(self, name)[order].copy()
                for name in ("step_time_s", "iterations", "fallback", "solved",
                             "moment_residual")}

    def fallback_counts(self) -> dict[Fallback, int]:
        """Steps per fallback kind among the stored entries (every kind, zeros included)."""
        codes = self.arrays()["fallback"]
        return {kind: int(np.count_nonzero(codes == kind.code)) for kind in Fallback}

    def summary(self) -> dict[str, float]:
        """Median / 99th percentile / max step time (s), iteration and fallback statistics."""
        a = self.arrays()
        if not a["step_time_s"].size:
            return {"steps": 0}
        t = a["step_time_s"]
        return {"steps": int(t.size), "step_time_median_s": float(np.median(t)),
                "step_time_p99_s": float(np.percentile(t, 99)), "step_time_max_s": float(t.max()),
                "iterations_median": float(np.median(a["iterations"])),
                "fallback_fraction": float(np.mean(a["fallback"] > 0)),
                "unsolved_fraction": float(np.mean(~a["solved"])),
                "moment_residual_max": float(a["moment_residual"].max())}


# ----------------------------------------------------------------------------------------------
# effector plumbing shared by the policies
class EffectorPlumbing:
    """Which action effectors a controller drives, and the physical -> normalised action map.

    Args:
        action_effectors: the action space's effectors, in action order.
        controlled_groups: groups the controller computes; the others are held.
    """

    def __init__(self, action_effectors: Sequence[Effector],
                 controlled_groups: Sequence[str] = CONTROLLED_GROUPS) -> None:
        self.action_effectors = tuple(action_effectors)
        self.controlled = np.array([i for i, e in enumerate(self.action_effectors)
                                    if e.group in controlled_groups], dtype=int)
        self.engines = np.array([i for i, e in enumerate(self.action_effectors)
                                 if e.group == "engine"], dtype=int)
        if self.controlled.size == 0:
            raise ValueError(f"the action space has none of the groups {list(controlled_groups)}"
                             f"; its effectors: {[e.name for e in self.action_effectors]}")
        self.controlled_effectors = tuple(self.action_effectors[i] for i in self.controlled)
        lo = np.array([e.min_value for e in self.action_effectors])
        hi = np.array([e.max_value for e in self.action_effectors])
        self._mid = 0.5 * (hi + lo)
        self._inv_half = 2.0 / (hi - lo)
        self.hold = np.zeros(len(self.action_effectors))
        self._action = np.zeros(len(self.action_effectors), dtype=np.float32)

    def start_episode(self, action_positions: np.ndarray) -> None:
        """Hold the non-controlled effectors at these (episode-start) positions."""
        self.hold[:] = action_positions

    def action(self, u_controlled: np.ndarray, throttle: float | None = None) -> np.ndarray:
        """Normalised action (float32, in [-1, 1]) for physical ``u_controlled`` (rad)."""
        phys = self.hold.copy()
        phys[self.controlled] = u_controlled
        if throttle is not None and self.engines.size:
            phys[self.engines] = throttle
        a = self._action
        np.clip((phys - self._mid) * self._inv_half, -1.0, 1.0, out=a)
        return a.copy()


class _Controller(Protocol):
    """One sub-environment's controller."""

    def act(self, obs: Mapping[str, np.ndarray], episode_start: bool) -> np.ndarray: ...


# ----------------------------------------------------------------------------------------------
class PredictorPolicy:
    """SB3's predictor protocol over one controller per sub-environment.

    Args:
        factory: builds a fresh controller (called once per sub-environment, lazily).
        action_size: length of the action vector.
        name: registry name, for messages.
    """

    def __init__(self, factory: Callable[[], _Controller], action_size: int, name: str) -> None:
        self._factory = factory
        self.action_size = int(action_size)
        self.name = name
        self._controllers: list[_Controller] = []
        self._pending_start: list[bool] = []

    def reset(self) -> None:
        """Start new episodes: the next ``predict`` re-initialises every controller."""
        self._pending_start = [True] * len(self._controllers)

    @property
    def controllers(self) -> list[_Controller]:
        """The per-sub-environment controllers created so far."""
        return self._controllers

    def _ensure(self, n: int) -> None:
        while len(self._controllers) < n:
            self._controllers.append(self._factory())
            self._pending_start.append(True)

    def predict(self, observation: Mapping[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True,
                ) -> tuple[np.ndarray, Any]:
        """Actions for an observation dict (unbatched, or batched with a leading env axis).

        Returns ``(action, state)``: float32 actions of shape (m,) or (n_envs, m), and the
        ``state`` passed in (these controllers keep their own state). ``episode_start`` (bool
        per env) re-initialises the controllers of the envs that have just been reset.
        """
        if not isinstance(observation, Mapping) or "state" not in observation:
            raise TypeError(f"{self.name} expects a dict observation of the ftfc-gym layout")
        batched = np.ndim(observation["state"]) == 2
        n = int(np.shape(observation["state"])[0]) if batched else 1
        self._ensure(n)
        starts = np.array(self._pending_start[:n], dtype=bool)
        if episode_start is not None:
            es = np.asarray(episode_start, dtype=bool).reshape(-1)
            starts |= np.repeat(es, n) if es.size == 1 else es[:n]
        if not batched:
            action = self._controllers[0].act(observation, bool(starts[0]))
            self._pending_start[0] = False
            return action, state
        out = np.empty((n, self.action_size), dtype=np.float32)
        for i in range(n):
            obs_i = {k: v[i] for k, v in observation.items()}
            out[i] = self._controllers[i].act(obs_i, bool(starts[i]))
            self._pending_start[i] = False
        return out, state


# ----------------------------------------------------------------------------------------------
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
            from the lift (:func:`~.observation.estimate_weight_lb`). With ``use_fdi`` and an
            ``fdi`` key the onboard model always takes the reported mass, c.g., inertia and
            wing damage (so it follows an engine separation).
    """

    def __init__(self, reader: ObservationReader, plumbing: EffectorPlumbing, use_fdi: bool,
                 weight_lb: float | None) -> None:
        self.reader = reader
        self.plumbing = plumbing
        self.use_fdi = use_fdi
        self.names = tuple(e.name for e in plumbing.controlled_effectors)
        self.model = OnboardModel(None, effectors=self.names)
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

    def limits(self, report: FdiReport, vcas: float) -> EffectorLimits:
        """Limits of the controlled effectors: travel and availability from the report, rate
        limits from the table (the stabiliser's scheduled on calibrated airspeed ``vcas``, m/s).
        The effectiveness is 1: the onboard model already applies the reported one.

        Built only when the report or the stabiliser's rate moves, else the last one is
        returned: its arrays are read-only, so a caller cannot change the limits that later
        samples (and the core's ``limits is last`` check) rely on."""
        stab_rate = stabiliser_rate_limit(vcas / KT)
        rate_key = round(stab_rate, 7) if self._has_stab else None
        cached = self._limits if report is self._limits_report else None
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
            self._limits = _read_only(EffectorLimits(lower, upper, incr, decr, self._ones,
                                                     report.available[sel]))
        self._limits_report, self._limits_rate = report, rate_key
        return self._limits

    def rate_model(self, m: Measured, report: FdiReport) -> FrozenRateModel:
        """The onboard model at the measured state with p, q, r free."""
        # m.model_state is in REQUIRED_STATES order (MODEL_STATES), so no mapping is built
        return self.model.rate_model_at(m.model_state, m.positions_all, m.thrust_n, report)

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


class _NdiMpcController:
    """NDI + MPC + allocation for one sub-environment."""

    def __init__(self, config: NdiMpcPolicyConfig, reader: ObservationReader,
                 log: DiagnosticsLog, on_diag: Callable[[Diagnostics], None]) -> None:
        self.config = config
        self.reader = reader
        self.plumbing = EffectorPlumbing(reader.action_effectors)
        self.ctx = ModelContext(reader, self.plumbing, config.mpc.use_fdi, config.weight_lb)
        self._command = NdiRateCommand(reader, config.attitude, np.asarray(config.accel_limit),
                                       config.integral_gain, config.integral_limit_deg_s,
                                       config.mpc.sample_time,
                                       (config.mpc.reference_time_constants,
                                        config.attitude_time_constants))
        self.mpc = mpc = dataclasses.replace(
            config.mpc, reference_time_constants=self._command.time_constants)
        """The core's settings: ``config.mpc`` with the time constants of the layout's task."""
        self._alpha = mpc.sample_time / np.asarray(mpc.reference_time_constants, dtype=float)
        self._horizon = np.zeros((mpc.horizon, 3))
        self._ref_rows = np.zeros((mpc.horizon, 3))
        self._log = log
        self._on_diag = on_diag
        self._core: NdiMpcCore | None = None

    @property
    def last_rate_reference(self) -> np.ndarray:
        """The rate reference of the last sample before the integral correction, rad/s."""
        return self._command.last_reference

    def act(self, obs: Mapping[str, np.ndarray], episode_start: bool) -> np.ndarray:
        m = self.reader.read(obs)
        ctx = self.ctx
        if episode_start:
            ctx.start_episode(m)
            self._command.reset()
            if self._core is not None:
                self._core.reset()
        report = ctx.report(m)
        limits = ctx.limits(report, m.vcas)
        rate_model = ctx.rate_model(m, report)
        if self._core is None:
            _, g0 = rate_model.evaluate(m.pqr)
            g_setup = np.where(np.abs(g0) > 0.0, g0, 1e-3)  # keep the full sparsity pattern
            self._core = NdiMpcCore(self.mpc, len(ctx.names), g_setup,
                                    ctx.healthy_limits)
        ref, _ = self._command(obs, m)
        rows = self._command.filter.preview(ref, self._ref_rows)
        if self.config.reference_shaping == "first_order":
            horizon = first_order_horizon(m.pqr, rows, self._alpha, self._horizon)
        else:
            horizon = rows
        u_cmd, diag = self._core.step(rate_model, m.pqr, horizon, ctx.u_measured(m), limits)
        self._command.attained = diag.moment_attained
        self._log.record(diag)
        self._on_diag(diag)
        return self.plumbing.action(u_cmd, self.reader.throttle_command(obs))


class DelegatingPolicy:
    """SB3's predictor protocol (``predict``, ``reset``) forwarded to a :class:`PredictorPolicy`;
    every built-in policy is one of these around its own per-episode controller."""

    _predictor: PredictorPolicy

    def reset(self) -> None:
        """Start new episodes at the next ``predict``."""
        self._predictor.reset()

    def predict(self, observation: Mapping[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True,
                ) -> tuple[np.ndarray, Any]:
        """SB3's predictor protocol (see :meth:`PredictorPolicy.predict`)."""
        return self._predictor.predict(observation, state, episode_start, deterministic)

    @property
    def controllers(self) -> list[Any]:
        """Per-sub-environment controllers created so far."""
        return self._predictor.controllers

    @property
    def sanitised(self) -> dict[str, int]:
        """Observation values the controllers' readers replaced since this policy was built
        (non-finite or implausible reads, see :attr:`.observation.ObservationReader.sanitised`):
        channel name -> number of reads, summed over sub-environments."""
        total: dict[str, int] = {}
        readers = {id(r): r for c in self.controllers
                   if (r := getattr(c, "reader", None)) is not None}
        for reader in readers.values():
            for name, n in reader.sanitised.items():
                total[name] = total.get(name, 0) + n
        return dict(sorted(total.items()))


class NdiMpcPolicy(DelegatingPolicy):
    """The NDI + MPC + allocation controller as an SB3-style predictor.

    Build with :meth:`from_env`. Attributes: ``config`` (:class:`NdiMpcPolicyConfig`),
    ``last_diagnostics`` (the :class:`~.ndi_mpc_core.Diagnostics` of the last step, ``None``
    before it), ``diagnostics`` (a :class:`DiagnosticsLog` ring buffer over all sub-envs).
    """

    name = "ndi-mpc"

    def __init__(self, config: NdiMpcPolicyConfig, reader_factory: Callable[[], ObservationReader],
                 action_size: int) -> None:
        self.config = config
        self.diagnostics = DiagnosticsLog(config.diagnostics_size)
        self.last_diagnostics: Diagnostics | None = None
        self._predictor = PredictorPolicy(
            lambda: _NdiMpcController(config, reader_factory(), self.diagnostics,
                                      self._set_diag),
            action_size, self.name)

    def _set_diag(self, d: Diagnostics) -> None:
        self.last_diagnostics = d

    @classmethod
    def from_env(cls, env: Any, config: Any = None) -> NdiMpcPolicy:
        """Build for an environment (a Gymnasium env, a wrapper or an SB3 VecEnv).

        ``config``: ``None``, :class:`NdiMpcPolicyConfig`, :class:`NdiMpcConfig` or a mapping.
        The MPC sample time is set to the environment's control step.
        """
        cfg = NdiMpcPolicyConfig.coerce(config)
        layout, dt, n_action = env_inputs(env, cfg.mpc.sample_time)
        if abs(dt - cfg.mpc.sample_time) > 1e-12:
            cfg = dataclasses.replace(cfg, mpc=dataclasses.replace(cfg.mpc, sample_time=dt))
        flap = math.radians(cfg.flap_deg)
        return cls(cfg, lambda: ObservationReader(layout, dt, flap_rad=flap), n_action)


