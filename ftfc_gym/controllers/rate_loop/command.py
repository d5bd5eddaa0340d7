"""Outer loops that give the inner body-rate controllers a rate reference on every task.

* rate task: the environment's ``ref_rates`` (rad/s);
* manoeuvre task: the environment's ``ref_rates`` too (the environment runs the manoeuvre's
  guidance, :class:`ftfc_gym.guidance.Guidance`, and publishes its rate references);
* attitude task: ``ref_attitude`` (theta, phi, beta, rad) shaped by a rate- and
  acceleration-limited attitude reference model (:class:`AttitudeReferenceModel`) and turned
  into body-rate references by kinematic inversion (:class:`ftfc_gym.guidance.AttitudeToRates`)
  with the model's Euler rates fed forward.

The layout offers no preview of future references, so the policies hold the rate reference
over the MPC horizon, behind a :class:`CommandFilter`, shaped by :func:`first_order_horizon`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ftfc_gym.controllers.ndi_mpc.config import REFERENCE_TIME_CONSTANTS
from ftfc_gym.controllers.observation_reader import Measured, ObservationReader
from ftfc_gym.guidance import AttitudeToRates, AttitudeToRatesConfig
from ftfc_gym.guidance._common import wrap_pi

__all__ = ["ATTAINED_TOL", "ATTITUDE_LOOP", "ATTITUDE_MODEL", "ATTITUDE_TIME_CONSTANTS",
           "ATTITUDE_YAW_TIME_CONSTANT_S", "INTEGRAL_GAIN", "INTEGRAL_LIMIT_DEG_S",
           "SIDESLIP_FILTER_S", "AttitudeModelConfig", "AttitudeReferenceModel",
           "CommandFilter", "NdiRateCommand", "RateIntegral", "RateReferenceSource",
           "attitude_loop_config",
           "first_order_horizon"]

ATTAINED_TOL = 1e-6
"""rad/s²: an allocation attains the commanded angular acceleration when every axis's shortfall
is below this (:attr:`NdiRateCommand.attained`; a NaN shortfall does not attain). The
pseudo-inverse loops (``ndi-pinv``, ``indi``) test against it."""

ATTITUDE_LOOP = AttitudeToRatesConfig(k_theta=2.0, k_beta=2.0, p_max=math.radians(15.0),
                                      roll_about_velocity_vector=True)
"""Attitude -> body-rate gains of the model-based policies on the attitude task (project
defaults; the measurements behind them are in ``docs/controllers.md``). Against the guidance's
generic defaults:

* pitch bandwidth 2 rad/s (not 0.8): with the reference's own rate fed forward (see
  :class:`RateReferenceSource`) the pitch error is the inner loop's lag, which this shortens;
* sideslip gain 2 rad/s (not 0.5) with the roll about the velocity vector
  (``r += phi_dot tan(alpha)``), so that a bank reversal at a high angle of attack does not
  turn into sideslip; higher gains make the sideslip loop rate-limited by the yaw channel's
  acceleration limit, and oscillate in turbulence;
* roll-rate limit 15 deg/s (not 10): a bound on the bank loop's output; the bank reference
  itself is shaped by :data:`ATTITUDE_MODEL`, which keeps the bank reversals within the
  ailerons' authority.
"""


def attitude_loop_config(value: AttitudeToRatesConfig | Mapping[str, object] | None
                         ) -> AttitudeToRatesConfig:
    """The attitude gains: ``None`` gives :data:`ATTITUDE_LOOP`; a mapping overrides some of
    :data:`ATTITUDE_LOOP`'s fields (unknown keys raise naming the valid ones)."""
    if value is None:
        return ATTITUDE_LOOP
    if isinstance(value, AttitudeToRatesConfig):
        return value
    if isinstance(value, Mapping):
        return AttitudeToRatesConfig.from_dict({**dataclasses.asdict(ATTITUDE_LOOP),
                                                **dict(value)})
    raise TypeError(f"attitude must be an AttitudeToRatesConfig or a mapping, got "
                    f"{type(value).__name__}")

INTEGRAL_GAIN = 0.5
"""Default gain of :class:`RateIntegral` in ``ndi-mpc`` and ``ndi-pinv``, 1/s (project default:
removes a steady rate error in about 2 s, slower than the 0.3-0.5 s rate response)."""
INTEGRAL_LIMIT_DEG_S = 1.0
"""Default bound of the :class:`RateIntegral` correction per axis, deg/s (project default)."""

Mode = Literal["rates", "attitude"]


def first_order_horizon(x0: np.ndarray, ref: np.ndarray, alpha: np.ndarray,
                        out: np.ndarray) -> np.ndarray:
    """Fill ``out`` (N, 3) with a first-order reference model from ``x0`` towards ``ref``.

    Row ``j`` holds the rates (rad/s) the per-axis system ``x+ = x + alpha (r_j - x)``
    (``alpha = T / tau``, (3,)) reaches ``j + 1`` samples ahead; ``ref`` is (3,) held or
    (N, 3) per step (rad/s).
    """
    ref = np.asarray(ref, dtype=float)
    if ref.ndim == 1:
        n = out.shape[0]
        decay = (1.0 - alpha)[None, :] ** np.arange(1, n + 1)[:, None]
        out[:] = ref[None, :] + decay * (x0 - ref)[None, :]
        return out
    x = x0
    for j in range(out.shape[0]):
        x = x + alpha * (ref[j] - x)
        out[j] = x
    return out


class CommandFilter:
    """Limits how fast the rate reference may change (a command filter), per axis.

    The filtered reference ``r_f`` follows the outer loop's ``r`` with ``|dr_f/dt| <=
    accel_limit``: the angular acceleration a reference step asks for stays within what the
    surfaces of a large transport give, so a big step is not traded against the other axes,
    while disturbance rejection (the rate error's own dynamics) keeps its full bandwidth.
    :meth:`preview` extrapolates the filter over the MPC horizon.

    Args:
        accel_limit: (3,) rad/s² (> 0).
        dt: control step, s.
    """

    def __init__(self, accel_limit: np.ndarray, dt: float) -> None:
        self.step_max = np.asarray(accel_limit, dtype=float) * float(dt)
        self._rf: np.ndarray | None = None

    def reset(self) -> None:
        """Start again at the next reference."""
        self._rf = None

    def __call__(self, ref: np.ndarray) -> np.ndarray:
        """Advance one step towards ``ref`` (3,) rad/s; returns the filtered reference."""
        if self._rf is None:
            self._rf = np.array(ref, dtype=float)
            self._step = self.step_max.tolist()
        else:
            # np.clip of each axis on Python floats (the same values; NaN propagates)
            out = []
            for r, x, s in zip(np.asarray(ref, dtype=float).tolist(), self._rf.tolist(),
                               self._step, strict=True):
                d = r - x
                lo = -s
                d = d if (d > lo or d != d) else lo  # noqa: PLR0124
                out.append(x + (d if (d < s or d != d) else s))  # noqa: PLR0124
            self._rf[:] = out
        return self._rf

    def preview(self, ref: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Fill ``out`` (N, 3): the filtered reference 1..N steps ahead with ``ref`` held."""
        assert self._rf is not None
        k = np.arange(1, out.shape[0] + 1)[:, None]
        out[:] = self._rf[None, :] + np.clip(ref - self._rf, -k * self.step_max,
                                             k * self.step_max)
        return out


SIDESLIP_FILTER_S = 0.05
"""Time constant of the first-order low-pass on the measured sideslip the attitude loop feeds
back, s (project default). Sideslip is the noisiest attitude measurement (0.1 deg white noise
per 50 Hz sample in the default sensor model) and the sideslip gain multiplies it into yaw-rate
commands; 0.05 s leaves about 0.04 deg of it (0.2 s left 0.02 deg) and costs 6 deg of phase at
the sideslip loop's 2 rad/s, where 0.2 s cost 22 deg. In light turbulence the gusts, not the
noise, set the sideslip error, and the loop's phase margin sets how much of them it takes out
(``ndi-mpc``, ``nominal-attitude``: docs/controllers.md)."""

ATTITUDE_YAW_TIME_CONSTANT_S = 0.2
"""Time constant of the first-order yaw-rate reference model the NDI loops (``ndi-mpc``,
``ndi-pinv``) track on the attitude task, s, in place of the rate task's yaw entry of
``REFERENCE_TIME_CONSTANTS`` (project default, measured in docs/controllers.md). There the
yaw-rate reference is the inner loop of the sideslip loop (``r += k_beta beta``), and the rate
task's slower yaw lag left that loop so little phase margin that it amplified the gusts of
light turbulence near 1.5 rad/s instead of taking them out. At 0.2 s, with the 0.05 s
:data:`SIDESLIP_FILTER_S`, the sideslip error in light turbulence falls by a third. At 0.1 s,
or with a sideslip gain of 2.5 or more, gusts drive a limit cycle: the rudders swing between
their 25 deg stops at their rate limit, which the 0.2 s horizon cannot foresee."""

ATTITUDE_TIME_CONSTANTS: tuple[float, float, float] = (
    REFERENCE_TIME_CONSTANTS[0], REFERENCE_TIME_CONSTANTS[1], ATTITUDE_YAW_TIME_CONSTANT_S)
"""Time constants (roll, pitch, yaw), s, of the NDI loops' rate reference model on the attitude
task: the rate task's roll and pitch, :data:`ATTITUDE_YAW_TIME_CONSTANT_S` in yaw."""


@dataclass(frozen=True)
class AttitudeModelConfig:
    """Limits of the attitude reference model (:class:`AttitudeReferenceModel`).

    Attributes:
        accel: (roll, pitch) Euler-angle acceleration limit of the model, rad/s² (> 0).
        brake: (roll, pitch) deceleration the model plans its stop on the reference with,
            rad/s² (> 0; below ``accel``, the margin absorbs the reference's own
            deceleration, which the model cannot see coming).
        rate: (roll, pitch) Euler-rate limit of the model, rad/s (> 0).
        gain: (roll, pitch) bandwidth of the model's approach where it is not
            acceleration-limited, rad/s (> 0).
    """

    accel: tuple[float, float] = (math.radians(4.0), math.radians(3.0))
    brake: tuple[float, float] = (math.radians(1.5), math.radians(1.0))
    rate: tuple[float, float] = (math.radians(7.0), math.radians(5.0))
    gain: tuple[float, float] = (2.0, 2.0)

    def __post_init__(self) -> None:
        for name in ("accel", "brake", "rate", "gain"):
            val = tuple(float(v) for v in getattr(self, name))
            if len(val) != 2 or not all(math.isfinite(v) and v > 0.0 for v in val):
                raise ValueError(f"{name} must be 2 positive values (roll, pitch), got "
                                 f"{getattr(self, name)!r}")
            object.__setattr__(self, name, val)


ATTITUDE_MODEL = AttitudeModelConfig()
"""Limits of the attitude reference model of the model-based policies (project defaults;
the measurements behind them are in ``docs/controllers.md``):

* roll acceleration 4 deg/s²: below the command filter's roll limit
  (``POLICY_ACCEL_LIMIT``, 0.08 rad/s² = 4.6 deg/s²), so that the filter does not lag the model
  and the bank loop's corrections keep some margin;
* roll rate 7 deg/s: below what the ailerons alone hold at FC5, so that they keep some
  acceleration to stop the roll; braking planned at 1.5 deg/s², below the model's own limit,
  absorbs the reference's deceleration at the end of each reversal;
* pitch 3 deg/s², 5 deg/s and braking at 1 deg/s²: the 747's pitch steps are well within the
  elevators' authority.
"""


class AttitudeReferenceModel:
    """A rate- and acceleration-limited second-order model of the attitude reference.

    Per Euler angle (bank ``phi``, pitch ``theta``) the model state ``(x_m, v_m)`` (rad,
    rad/s) follows the raw reference ``r`` (its rate ``r_dot`` estimated by a backward
    difference) without overshoot: the model asks for the relative rate
    ``v_m - r_dot = sign(e) min(k |e|, sqrt(2 a |e|))``, ``e = r - x_m``, the largest rate
    from which it can still stop on the reference at its acceleration limit ``a`` (the
    switching curve of the time-optimal double integrator, with a linear law of bandwidth
    ``k`` near the reference), bounds it by the rate limit and reaches it at no more than
    ``a``. The outer loop then tracks ``(x_m, v_m)`` with ``v_m`` as feed-forward
    (the time-scale separation of dynamic inversion: Snell, Enns & Garrard, "Nonlinear
    inversion flight control for a supermaneuverable aircraft", J. Guidance, Control, and
    Dynamics 15(4), 1992; the switching curve: the minimum-time control of a double
    integrator, e.g. Kirk, "Optimal Control Theory", 1970), so the body-rate references it
    produces stay within what the surfaces can follow and an authority-limited reversal does
    not end in an overshoot.

    Args:
        config: the limits.
        dt: control step, s.
    """

    def __init__(self, config: AttitudeModelConfig, dt: float) -> None:
        self.config = config
        self.dt = float(dt)
        self._a = config.accel
        self._ab = config.brake
        self._k = config.gain
        self._vmax = config.rate
        self._x = [0.0, 0.0]
        self._v = [0.0, 0.0]
        self._prev: list[float] | None = None

    def reset(self) -> None:
        """Start again at the next reference (the model starts on it, at rest)."""
        self._prev = None

    def __call__(self, phi_ref: float, theta_ref: float) -> tuple[float, float, float, float]:
        """Advance one step; returns ``(phi_m, phi_dot_m, theta_m, theta_dot_m)`` rad, rad/s."""
        dt = self.dt
        refs = (phi_ref, theta_ref)
        if self._prev is None:
            self._x = [phi_ref, theta_ref]
            self._v = [0.0, 0.0]
            self._prev = [phi_ref, theta_ref]
            return phi_ref, 0.0, theta_ref, 0.0
        for i in (0, 1):
            r = refs[i]
            r_dot = (wrap_pi(r - self._prev[i]) if i == 0 else r - self._prev[i]) / dt
            e = wrap_pi(r - self._x[i]) if i == 0 else r - self._x[i]
            a, k, vmax = self._a[i], self._k[i], self._vmax[i]
            ae = abs(e)
            rel = min(k * ae, math.sqrt(2.0 * self._ab[i] * ae))
            v_des = r_dot + math.copysign(rel, e)
            v_des = min(max(v_des, -vmax), vmax)
            dv = min(max(v_des - self._v[i], -a * dt), a * dt)
            self._v[i] += dv
            self._x[i] += self._v[i] * dt
            self._prev[i] = r
        self._x[0] = wrap_pi(self._x[0])
        return self._x[0], self._v[0], self._x[1], self._v[1]


class RateReferenceSource:
    """The body-rate reference for the inner loop, from whatever the layout offers.

    On the attitude task the raw attitude reference first passes the
    :class:`AttitudeReferenceModel`; the inversion tracks the model's attitude with the
    model's Euler rates fed forward, and the sideslip it feeds back is low-pass filtered
    (:data:`SIDESLIP_FILTER_S`).

    Args:
        reader: the observation reader of the environment.
        attitude: gains of the attitude -> rate inversion (attitude task); ``None``:
            :data:`ATTITUDE_LOOP`.
        model: limits of the attitude reference model; ``None``: :data:`ATTITUDE_MODEL`.
    """

    def __init__(self, reader: ObservationReader,
                 attitude: AttitudeToRatesConfig | None = None,
                 model: AttitudeModelConfig | None = None) -> None:
        self.reader = reader
        if reader.has_rate_reference:
            self.mode: Mode = "rates"
        elif reader.has_attitude_reference:
            self.mode = "attitude"
        else:
            raise ValueError(f"the layout has neither 'ref_rates' nor 'ref_attitude' "
                             f"(keys: {list(reader.layout.keys)}); no reference to track")
        self._inversion = None
        self._model = None
        if self.mode == "attitude":
            cfg = attitude_loop_config(attitude)
            self._inversion = AttitudeToRates(cfg)
            self._model = AttitudeReferenceModel(model if model is not None else ATTITUDE_MODEL,
                                                 reader.dt)
        self._ref = np.zeros(3)
        self._beta_f: float | None = None
        self._k_beta = reader.dt / (SIDESLIP_FILTER_S + reader.dt)

    def reset(self) -> None:
        """Reset the outer loops (forget the previous attitude reference)."""
        if self._inversion is not None:
            self._inversion.reset()
        if self._model is not None:
            self._model.reset()
        self._beta_f = None

    def __call__(self, obs: Mapping[str, np.ndarray], measured: Measured) -> np.ndarray:
        """Body-rate reference (3,) rad/s for this sample (a reused buffer)."""
        if self._inversion is None or self._model is None:
            self._ref[:] = self.reader.rate_reference(obs)
            return self._ref
        theta_ref, phi_ref, beta_ref = self.reader.attitude_reference(obs).tolist()
        beta = measured.beta
        self._beta_f = beta if self._beta_f is None else (
            self._beta_f + self._k_beta * (beta - self._beta_f))
        state = {"phi": measured.phi, "theta": measured.theta, "beta": self._beta_f,
                 "vtas": measured.vtas, "alpha": float(measured.model_state[3])}
        phi_m, phi_dot_m, theta_m, theta_dot_m = self._model(phi_ref, theta_ref)
        rates = self._inversion(state, theta_m, phi_m, beta_ref, theta_dot_ff=theta_dot_m,
                                phi_dot_ff=phi_dot_m)
        self._ref[0], self._ref[1], self._ref[2] = rates.p, rates.q, rates.r
        return self._ref


class RateIntegral:
    """Integral action on the body-rate error, added to the rate reference.

    ``r_eff = r + clip(k_i ∫ (r - x) dt, ±limit)``: removes the steady-state rate error a
    model mismatch of ``f(x)`` leaves in an NDI loop (the onboard model is never exact:
    unobserved thrust, turbulence, an undetected fault). Integration stops while ``frozen`` is
    set (anti-windup: the allocation could not attain the commanded moment).

    Args:
        gain: ``k_i``, 1/s (>= 0; 0 disables).
        limit: bound of the correction per axis, rad/s (> 0).
        dt: control step, s.
    """

    def __init__(self, gain: float, limit: float, dt: float) -> None:
        self.gain = float(gain)
        self.limit = float(limit)
        self.dt = float(dt)
        self._integ = np.zeros(3)
        self._out = np.zeros(3)

    def reset(self) -> None:
        """Zero the integrators."""
        self._integ[:] = 0.0

    def __call__(self, ref: np.ndarray, pqr: np.ndarray, frozen: bool = False) -> np.ndarray:
        """The corrected reference (3,) rad/s (a reused buffer)."""
        if self.gain <= 0.0:
            self._out[:] = ref
            return self._out
        # on Python floats per axis: the same operations as the array form
        ref_l = np.asarray(ref, dtype=float).tolist()
        integ = self._integ.tolist()
        if not frozen:
            dt = self.dt
            bound = self.limit / self.gain
            lo = -bound
            for k, (r, x) in enumerate(zip(ref_l, np.asarray(pqr, dtype=float).tolist(),
                                           strict=True)):
                v = integ[k] + (r - x) * dt
                v = v if (v > lo or v != v) else lo  # np.clip; NaN stays  # noqa: PLR0124
                integ[k] = v if (v < bound or v != v) else bound  # noqa: PLR0124
            self._integ[:] = integ
        gain = self.gain
        self._out[:] = [r + gain * x for r, x in zip(ref_l, integ, strict=True)]
        return self._out


class NdiRateCommand:
    """The rate command both NDI loops (``ndi-pinv``, ``ndi-mpc``) track, and its episode state.

    The reference of :class:`RateReferenceSource`, plus :class:`RateIntegral`'s correction
    (frozen while the last allocation fell short of the commanded moment: :attr:`attained`),
    through the acceleration-limited :class:`CommandFilter`. One object, so both loops start an
    episode the same way (:meth:`reset`).

    Args:
        reader: the observation reader of the environment.
        attitude: gains of the attitude -> rate inversion (attitude task); ``None``:
            :data:`ATTITUDE_LOOP`.
        accel_limit: (3,) the filter's limit on the command's rate of change, rad/s².
        integral_gain: ``k_i``, 1/s.
        integral_limit_deg_s: bound of the integral correction per axis, deg/s.
        dt: control step, s.
        time_constants: (rate and manoeuvre tasks, attitude task): the (3,) time constants,
            s, of the first-order rate response the loop asks for; :attr:`time_constants`
            holds the one of this layout's task.
    """

    def __init__(self, reader: ObservationReader, attitude: AttitudeToRatesConfig | None,
                 accel_limit: np.ndarray, integral_gain: float, integral_limit_deg_s: float,
                 dt: float, time_constants: tuple[tuple[float, float, float],
                                                  tuple[float, float, float]]) -> None:
        self.source = RateReferenceSource(reader, attitude)
        tau_p, tau_q, tau_r = (
            time_constants[1] if self.source.mode == "attitude" else time_constants[0])
        self.time_constants: tuple[float, float, float] = (tau_p, tau_q, tau_r)
        """Time constants (roll, pitch, yaw) of the rate response for this layout's task, s."""
        self.filter = CommandFilter(np.asarray(accel_limit, dtype=float), dt)
        self.integral = RateIntegral(integral_gain, math.radians(integral_limit_deg_s), dt)
        self.attained = True
        self.last_reference = np.zeros(3)
        """The reference of the last sample before the integral correction, rad/s."""

    def reset(self) -> None:
        """Start an episode: outer loops, integrators and filter forgotten."""
        self.source.reset()
        self.integral.reset()
        self.filter.reset()
        self.attained = True

    def __call__(self, obs: Mapping[str, np.ndarray],
                 measured: Measured) -> tuple[np.ndarray, np.ndarray]:
        """Advance one sample: ``(corrected, filtered)``, each (3,) rad/s (reused buffers).

        ``corrected`` is the reference with the integral correction (what
        :meth:`CommandFilter.preview` extends over a horizon), ``filtered`` the filter's output
        for this sample."""
        ref = self.source(obs, measured)
        self.last_reference[:] = ref
        corrected = self.integral(ref, measured.pqr, frozen=not self.attained)
        return corrected, self.filter(corrected)
