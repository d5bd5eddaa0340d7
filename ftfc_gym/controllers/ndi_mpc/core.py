"""The numerical core of the NDI + MPC + control-allocation controller.

Joosten, van den Boom & Lombaerts, "Fault-tolerant control using dynamic inversion and
model-predictive control applied to an aerospace benchmark", IFAC World Congress 2008.

One :meth:`NdiMpcCore.step` per sample: evaluate the rate model along the horizon, solve the MPC
QP with the NDI embedded (:mod:`.mpc`), allocate (the ``two_stage`` form solves the allocation QP
of :mod:`.allocation`; the ``merged`` form has the allocation weights in the MPC cost), clip the
command into this sample's box and restore the moment with the redistributed pseudo-inverse
(:mod:`ftfc_gym.controllers.solvers.pseudo_inverse`), which only moves surfaces that are still free.

Fallbacks (a failed or infeasible solve never raises; the one used is in the diagnostics):

1. ``shifted_plan``: the MPC did not report solved: take the previous successful plan advanced
   one more sample (its deflection clipped into this sample's box, re-allocated towards the
   virtual input that plan predicted). Up to ``N - 1`` consecutive samples, and only while the
   limits and FDI information are those the plan was made under (a plan made before a surface
   jammed would keep moving it; ``docs/benchmarks.md`` has the moment errors measured). When
   the solver stopped on a limit (time, iterations, inaccurate) and the shifted plan misses its
   moment by more than 1e-4 rad/s², the step is re-planned as in 2 instead; a QP reported
   infeasible keeps the shifted plan.
2. ``short_horizon``: no valid plan: the one-step problem (``N = 1``, merged cost), which is
   always feasible and small (``m + 3`` variables).
3. ``pseudo_inverse``: that failed too: a first-order NDI law ``v = (r - x)/τ - f(x)``
   allocated by the saturated weighted pseudo-inverse.
4. In ``two_stage`` a failed equality allocation QP falls back to the always-feasible weighted
   form (``weighted_qp``), then to the pseudo-inverse.

With an actuator lag (``NdiMpcConfig.actuator_lag_s``) the QP, the clipping and the
re-allocation work on the positions the surfaces reach at the end of the sample (the step-0 box
also bounded by what the lag lets a command inside the travel reach, see :mod:`.mpc`), and the
command returned is the one that drives the lag to that position, ``c = p + (u - p) / a``.

When the limits or the FDI information change (a rate limit by more than
:data:`RATE_LIMIT_CHANGE_TOL`), OSQP's iterates are reset and the first solve starts cold: the
previous plan and dual belong to other constraints (``docs/benchmarks.md`` has the iteration
counts measured after a jam).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ftfc_gym.controllers.effector_limits import EffectorLimits, StepBox, step_box, travel_box
from ftfc_gym.controllers.ndi_mpc.allocation import AllocationQP
from ftfc_gym.controllers.ndi_mpc.config import NdiMpcConfig
from ftfc_gym.controllers.ndi_mpc.fallback import Fallback
from ftfc_gym.controllers.ndi_mpc.horizon import HorizonApproximation
from ftfc_gym.controllers.ndi_mpc.mpc import NdiMpcQP
from ftfc_gym.controllers.rate_loop.model import RateModel
from ftfc_gym.controllers.solvers.pseudo_inverse import pseudo_inverse_allocate, redistribute

__all__ = ["RATE_LIMIT_CHANGE_TOL", "Diagnostics", "NdiMpcCore"]

_REFINE_TOL = 1e-9  # rad/s², moment error below which no re-allocation is done
_SHIFT_MOMENT_TOL = 1e-4  # rad/s², a shifted plan missing its moment by more is replaced

RATE_LIMIT_CHANGE_TOL = 0.05
"""Relative change of a rate limit, since the limits the current plan was made under, that
counts as a change of the limits (plan forgotten, OSQP cold-started; project default). The
stabiliser's rate limit is scheduled on airspeed and moves a little every sample; the plan and
OSQP's iterates stay good starting points for such a change (the QP converges to the same
solution from any start), while a hydraulic derating (a factor of 2 and more) is a change."""


@dataclass(frozen=True, slots=True)
class Diagnostics:
    """What one controller step did (scalars only; cheap to create).

    Attributes:
        step_time_s: wall time of the whole step (model, QPs, bookkeeping), s.
        iterations: OSQP iterations summed over the QPs solved this step.
        status: OSQP status text of the MPC solve.
        fallback: the :class:`~.fallback.Fallback` used (a ``str`` enum: ``"none"``,
            ``"weighted_qp"``, ``"shifted_plan"``, ``"short_horizon"``, ``"pseudo_inverse"``).
        moment_residual: ``max |g u_cmd - v|``, rad/s², ``v`` the commanded virtual input
            (angular acceleration the NDI asks the surfaces for), final command.
        raw_moment_residual: the same for the solver's command before clipping and refinement.
        bound_violation: largest excursion of the final command outside its box, rad.
        raw_bound_violation: the same for the solver's command before clipping, rad.
        moment_attained: the re-allocation reached ``v`` inside the box (to 1e-9 rad/s²);
            False means ``v`` lay (slightly) outside the attainable set.
        refactorisations: KKT factorisations of the MPC QP this step (0 when the previous one
            was reused, see :mod:`.mpc`).
        limits_changed: the limits or FDI information differ from those the previous plan
            was made under (rate limits by more than :data:`RATE_LIMIT_CHANGE_TOL`).
    """

    step_time_s: float
    iterations: int
    status: str
    fallback: Fallback
    moment_residual: float
    raw_moment_residual: float
    bound_violation: float
    raw_bound_violation: float
    moment_attained: bool
    refactorisations: int = 0
    limits_changed: bool = False


def _violation(u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """``max(float((lo - u).max()), float((u - hi).max()), 0.0)`` on Python floats: four
    numpy reductions on 11 values cost about three times this loop. A NaN sticks as numpy's
    ``max`` propagates it."""
    below = above = -math.inf
    for x, a, b in zip(u.tolist(), lo.tolist(), hi.tolist(), strict=True):
        d = a - x
        if below == below and not d <= below:  # larger, or the first NaN
            below = d
        d = x - b
        if above == above and not d <= above:
            above = d
    return max(below, above, 0.0)


def _max_abs(e: np.ndarray) -> float:
    return max(abs(x) for x in e.tolist())


class NdiMpcCore:
    """NDI + MPC + allocation for ``n_effectors`` surfaces.

    Args:
        config: the settings.
        n_effectors: ``m``.
        g_nominal: (3, m) representative effectiveness (rad/s² per rad) for OSQP's setup
            scaling; the values are replaced every sample.
        limits: representative (healthy) limits for the setup.
    """

    def __init__(
        self, config: NdiMpcConfig, n_effectors: int, g_nominal: np.ndarray,
        limits: EffectorLimits,
    ) -> None:
        g_nominal = np.asarray(g_nominal, dtype=float)
        if g_nominal.shape != (3, n_effectors):
            raise ValueError(f"g_nominal has shape {g_nominal.shape}, expected (3, {n_effectors})")
        if limits.n_effectors != n_effectors:
            raise ValueError(
                f"limits describe {limits.n_effectors} surfaces, expected {n_effectors}"
            )
        self.config = config
        self.m = n_effectors
        self._n = config.horizon
        self._dt = config.sample_time
        self._qu, self._ru = config.weights(n_effectors)
        self._w = self._qu + self._ru
        self._tau = np.asarray(config.reference_time_constants, dtype=float)
        settings = config.osqp_settings
        two_stage = config.formulation == "two_stage"
        self._mpc = NdiMpcQP(
            config.horizon, config.sample_time, config.q_matrix, self._qu, self._ru,
            "tracking" if two_stage else "merged", config.approximation == "jacobian",
            g_nominal, limits.lower, limits.upper, limits.rate_incr, limits.rate_decr, settings,
            reuse_tol=config.matrix_reuse_tol, lag_factor=config.lag_factors(n_effectors),
        )
        self._short = (
            NdiMpcQP(
                1, config.sample_time, config.q_matrix, self._qu, self._ru, "merged", False,
                g_nominal, limits.lower, limits.upper, limits.rate_incr, limits.rate_decr,
                settings,
            )
            if config.short_horizon_fallback and config.horizon > 1 else None
        )
        self._alloc = (
            AllocationQP(g_nominal, limits.lower, limits.upper, self._qu, self._ru, settings)
            if two_stage else None
        )
        self._lag = config.lag_factors(n_effectors)
        self._lag_inv = None if self._lag is None else 1.0 / self._lag
        self._lag_on = None if self._lag is None else self._lag < 1.0
        self.predicted_position: np.ndarray | None = None
        """With an actuator lag: the (m,) positions, rad, the last step's command is predicted
        to reach one sample later (``None`` without a lag or before the first step)."""
        self._approx = HorizonApproximation(
            config.approximation, config.horizon, n_effectors, config.sample_time, self._tau
        )
        self.reset()

    def reset(self) -> None:
        """Forget the previous plan and OSQP's iterates (call at the start of every episode)."""
        self._forget_plan()
        self._mpc.cold_start()
        if self._short is not None:
            self._short.cold_start()
        if self._alloc is not None:
            self._alloc.cold_start()
        self._last_limits: EffectorLimits | None = None
        self._last_key: bytes | None = None  # travel, effectiveness, availability of the plan
        # the plan's rate limits (rate_incr then rate_decr) and RATE_LIMIT_CHANGE_TOL times them
        self._rate_ref: tuple[list[float], list[float]] = ([], [])
        self._unit_effectiveness = False

    def _forget_plan(self) -> None:
        self._plan_x: np.ndarray | None = None
        self._plan_u: np.ndarray | None = None
        self._plan_nu: np.ndarray | None = None
        self._shift = 0

    def _limits_changed(self, limits: EffectorLimits) -> bool:
        """True when ``limits`` differ from those the current plan was made under (first
        step: False): any change of travel, effectiveness or availability, or a rate limit
        moved by more than :data:`RATE_LIMIT_CHANGE_TOL` of its value then."""
        if limits is self._last_limits:
            return False
        self._last_limits = limits
        key = b"".join(a.tobytes() for a in (limits.lower, limits.upper, limits.effectiveness,
                                             limits.available))
        prev = self._last_key
        if prev is None:
            changed = False
        elif key != prev:
            changed = True
        else:
            # |a - b| > tol |b| per surface, on Python floats (the same IEEE operations as on
            # arrays; a scheduled stabiliser rate brings new limits every sample)
            rates = limits.rate_incr.tolist() + limits.rate_decr.tolist()
            ref, bound = self._rate_ref
            if len(rates) != len(ref):
                raise ValueError(f"expected {len(ref)} rate limits, got {len(rates)}")
            for x, y, t in zip(rates, ref, bound):  # noqa: B905 (lengths checked above)
                if abs(x - y) > t:
                    changed = True
                    break
            else:
                return False  # rates within the tolerance: keep the plan's reference
        self._last_key = key
        ref = limits.rate_incr.tolist() + limits.rate_decr.tolist()
        self._rate_ref = (ref, [RATE_LIMIT_CHANGE_TOL * abs(y) for y in ref])
        # effectiveness 1 everywhere (the policy's: its onboard model applies the report)
        # leaves g as it is, so the product is skipped (x * 1.0 == x exactly)
        self._unit_effectiveness = all(e == 1.0 for e in limits.effectiveness.tolist())
        return changed

    def _fallback(
        self, x0: np.ndarray, ref: np.ndarray, u_prev: np.ndarray, f0: np.ndarray,
        g0: np.ndarray, box: StepBox, lo: np.ndarray, hi: np.ndarray, limits: EffectorLimits,
    ) -> tuple[Fallback, np.ndarray, np.ndarray, int]:
        """No usable plan: the one-step QP, else the pseudo-inverse NDI law.

        Returns ``(fallback name, v, raw command, OSQP iterations spent)``."""
        iterations = 0
        if self._short is not None:
            short = self._short.solve(
                x0, g0[None], f0[None], None, ref[:1], u_prev, box, lo, hi,
                limits.rate_incr, limits.rate_decr,
            )
            iterations = short.iterations
            if short.solved:
                v = (short.nu_plan[0] - x0) / self._dt - f0
                return Fallback.SHORT_HORIZON, v, short.u_plan[0], iterations
        v = (ref[0] - x0) / self._tau - f0
        u = pseudo_inverse_allocate(g0, v, box.lower, box.upper, self._w, u_prev)
        return Fallback.PSEUDO_INVERSE, v, u, iterations

    @property
    def plan(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Copies of the last successful plan: deflections (N, m) rad and predicted rates
        ``ν`` (N, 3) rad/s (``ν_j`` is the rate predicted ``j + 1`` samples ahead); ``None``
        before the first successful solve or after the pseudo-inverse fallback."""
        if self._plan_u is None or self._plan_nu is None:
            return None
        return self._plan_u.copy(), self._plan_nu.copy()

    def _reference(self, pqr_ref: np.ndarray) -> np.ndarray:
        ref = np.asarray(pqr_ref, dtype=float)
        if ref.shape == (3,):
            return np.broadcast_to(ref, (self._n, 3))
        if ref.shape != (self._n, 3):
            raise ValueError(
                f"pqr_ref_horizon has shape {ref.shape}, expected (3,) or ({self._n}, 3)"
            )
        return ref

    def step(
        self,
        model: RateModel,
        pqr_measured: np.ndarray,
        pqr_ref_horizon: np.ndarray,
        u_prev: np.ndarray,
        limits: EffectorLimits,
    ) -> tuple[np.ndarray, Diagnostics]:
        """One control sample.

        Args:
            model: rate model at the current measured flight state.
            pqr_measured: (3,) measured body rates, rad/s.
            pqr_ref_horizon: body-rate reference, rad/s: (N, 3) with row ``j`` the reference
                for the rates ``j + 1`` samples ahead, or (3,) held over the horizon.
            u_prev: (m,) measured deflections, rad.
            limits: this sample's limits and FDI information.

        Returns:
            ``u_cmd`` (m,) rad, inside this sample's box, and the :class:`Diagnostics`.
        """
        t_start = time.perf_counter()
        cfg = self.config
        dt = self._dt
        x0 = np.asarray(pqr_measured, dtype=float)
        u_prev = np.asarray(u_prev, dtype=float)
        ref = self._reference(pqr_ref_horizon)
        if limits.n_effectors != self.m or u_prev.shape != (self.m,):
            raise ValueError(
                f"expected {self.m} surfaces, got limits for {limits.n_effectors} and u_prev "
                f"of shape {u_prev.shape}"
            )
        lo, hi = travel_box(limits, u_prev, cfg.use_fdi)
        lag_from = u_prev
        if self._lag is None:
            box = step_box(lo, hi, limits.rate_incr, limits.rate_decr, u_prev, dt)
        else:  # the positions a command inside the travel reaches through the lag
            # from the position taken inside the travel (and onto a pin): a surface cannot be
            # outside it, so a measured position there is sensor noise, and a lag reach from
            # it left the first sample's box off the pin of a locked or stuck surface, which
            # the later samples' lag rows made infeasible (half of all samples with noise)
            a = self._lag
            lag_from = np.clip(u_prev, lo, hi)
            reach_lo = lag_from + a * (lo - lag_from)
            reach_hi = lag_from + a * (hi - lag_from)
            box = step_box(np.clip(lo, reach_lo, reach_hi), np.clip(hi, reach_lo, reach_hi),
                           limits.rate_incr, limits.rate_decr, u_prev, dt)

        changed = self._limits_changed(limits)
        if changed:
            self._forget_plan()
            self._mpc.cold_start()

        approx = self._approx
        f0, g0 = approx.fill(model, x0, ref, u_prev, self._plan_nu)
        if cfg.use_fdi and not self._unit_effectiveness:
            eff = limits.effectiveness
            approx.g *= eff
            g0 = g0 * eff
        warm = None
        if cfg.shift_warm_start and self._plan_x is not None:
            warm = self._mpc.shifted(self._plan_x)
        sol = self._mpc.solve(
            x0, approx.g, approx.c, approx.a, ref, u_prev, box, lo, hi,
            limits.rate_incr, limits.rate_decr, warm,
        )
        iterations = sol.iterations
        fallback = Fallback.NONE
        if sol.solved:
            self._plan_x = sol.x
            self._plan_u = sol.u_plan
            self._plan_nu = sol.nu_plan
            self._shift = 0
            v = (sol.nu_plan[0] - x0) / dt - f0
            u_raw = sol.u_plan[0]
            if self._alloc is not None:
                res = self._alloc.solve(g0, v, box, u_prev)
                iterations += res.iterations
                u_raw = res.u
                if res.method != "equality_qp":
                    fallback = Fallback(res.method)
        elif (self._plan_u is not None and self._plan_nu is not None  # (set together)
              and self._shift < self._n - 1):
            self._shift += 1
            fallback = Fallback.SHIFTED_PLAN
            v = (self._plan_nu[self._shift] - x0) / dt - f0
            u_raw = self._plan_u[self._shift]
            u_try, ok = redistribute(g0, v, box.lower, box.upper, self._w, u_raw, _REFINE_TOL)
            if (not ok and "infeasible" not in sol.status
                    and _max_abs(g0 @ u_try - v) > _SHIFT_MOMENT_TOL):
                # the solver stopped on a limit and the old plan's moment is out of reach:
                # re-plan the step instead (an infeasible QP keeps the shifted plan)
                self._forget_plan()
                fallback, v, u_raw, extra = self._fallback(x0, ref, u_prev, f0, g0, box, lo, hi,
                                                           limits)
                iterations += extra
        else:
            self._forget_plan()
            fallback, v, u_raw, extra = self._fallback(x0, ref, u_prev, f0, g0, box, lo, hi,
                                                       limits)
            iterations += extra

        raw_violation = _violation(u_raw, box.lower, box.upper)
        raw_residual = _max_abs(g0 @ u_raw - v)
        u_cmd, attained = redistribute(g0, v, box.lower, box.upper, self._w, u_raw, _REFINE_TOL)
        residual = _max_abs(g0 @ u_cmd - v)
        diag = Diagnostics(
            time.perf_counter() - t_start, iterations, sol.status, fallback, residual,
            raw_residual, _violation(u_cmd, box.lower, box.upper), raw_violation, attained,
            sol.refactorisations, changed,
        )
        if self._lag_inv is not None and self._lag_on is not None:
            self.predicted_position = u_cmd
            command = np.clip(lag_from + (u_cmd - lag_from) * self._lag_inv, lo, hi)
            return np.where(self._lag_on, command, u_cmd), diag
        return u_cmd, diag
