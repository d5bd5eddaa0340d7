"""The first-order actuator model the rate loops command lagged surfaces through
(:class:`ActuatorCompensation`, used by ``indi`` and ``ndi-pinv``; ``ndi-mpc`` predicts the lag
inside its QP instead).

An inversion law assumes that the increment (``indi``) or the deflection (``ndi-pinv``) it
commands is the surface's position at the next sample. Behind a first-order lag
``1 / (tau s + 1)`` (plant version v1) a command held for one sample T moves the surface only by
the fraction ``a = 1 - exp(-T / tau)`` of its distance to the
command (0.125 at T = 0.02 s, tau = 0.15 s), so the increment appears over about tau and the lag
enters the loop the error dynamics were designed for, a loop sensitive to delay (van 't Veld,
van Kampen & Chu, "Stability and robustness analysis and improvements for incremental nonlinear
dynamic inversion control", AIAA SciTech 2018, AIAA 2018-1127). Smeur, Chu & de Croon ("Adaptive
incremental nonlinear dynamic inversion for attitude control of micro air vehicles", J.
Guidance, Control, and Dynamics 39(3), 2016) keep a known actuator model in the loop and
synchronise the feedback with it; Steffensen, Steinert & Smeur ("Nonlinear dynamic inversion
with actuator dynamics: an incremental control perspective", arXiv:2201.09805, 2022) show that
INDI behind a first-order actuator approximates the inversion that includes the actuator only
while the actuator is fast against the commanded dynamics. :class:`ActuatorCompensation`
replaces the nominal lag ``tau`` by a faster one ``tau_c`` (``0 <= tau_c <= tau``): to move a
surface measured at ``u_m`` towards the target ``u_t`` as a lag ``tau_c`` would, it commands
``u_c = u_m + k (u_t - u_m)`` with the lead gain ``k = a_c / a``, ``a_c = 1 - exp(-T / tau_c)``.
At ``tau_c = 0`` this would be the discrete inverse of the lag (``k = 1 / a``, 8 at the values
above): the surface at the target one sample later, where the law asked for it, as without a
lag. The lead gain multiplies the noise of the increment (the differentiated rates) on
the command by ``k``, which is why ``tau_c`` is a setting. The lag's uncertainty bounds it too: a
surface whose lag is shorter than the nominal one covers more than ``a`` of the way, and with it
more than the target's distance once ``k`` exceeds ``1 / (1 - exp(-T / tau_true))``, so the gain
is capped there for the shortest lag a surface may have (3.0 for the 0.0495 s short end of v1's
lag brackets). The lag's own state is the measured position (a first-order lag has no other) as
long as the actuator's rate limiter does not act: the command is kept within ``rate * max(tau,
T)`` of the measured position, where the lag's initial rate ``(u_c - u_m) / tau`` reaches the
rate limit, so the targets lie within ``rate * max(tau, T) / k`` of it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ftfc_gym.controllers.effector_limits import step_box

if TYPE_CHECKING:
    from ftfc_gym.aircraft.effectors import Effector
    from ftfc_gym.aircraft.plant_model import PlantModel

__all__ = ["COMPENSATED_LAG_S", "ActuatorCompensation", "check_compensated_lag",
           "plant_compensation"]

COMPENSATED_LAG_S = 0.05
"""Default ``tau_c``, s: the time constant the lag-compensated surfaces follow their targets
with (project default, chosen for ``indi`` on seeds 0-4 of nominal; lead gain 2.6 on v1's 0.15 s
lags; on its 0.30 s rudders the 3.0 of the lag bracket's short end, 0.0495 s, instead of 5.1)."""


class ActuatorCompensation:
    """A lead on first-order actuator lags (see the module's docstring).

    Args:
        lags_s: (m,) nominal time constants ``tau`` of the surfaces' lags, s (>= 0; 0: no lag).
        dt: sample time ``T``, s (> 0), the time a command is held.
        compensated_lag_s: ``tau_c``, s (>= 0): the time constant the surfaces follow their
            targets with (0: at the next sample); a surface whose ``tau`` is not longer keeps
            its own lag.
        shortest_lags_s: (m,) the shortest lag each surface may really have, s (0 < it <=
            ``tau``; ``None``: ``tau``): the lead gain is capped at ``1 / (1 - exp(-T / it))``,
            where a surface with that lag reaches its target in one sample, so that no lag in
            the bracket drives it past the target.
    """

    def __init__(self, lags_s: np.ndarray | tuple[float, ...], dt: float,
                 compensated_lag_s: float = 0.0,
                 shortest_lags_s: np.ndarray | tuple[float, ...] | None = None) -> None:
        tau = np.asarray(lags_s, dtype=float).reshape(-1)
        dt, tau_c = float(dt), float(compensated_lag_s)
        shortest = tau if shortest_lags_s is None else np.asarray(
            shortest_lags_s, dtype=float).reshape(-1)
        if shortest.shape != tau.shape or not np.all(np.isfinite(shortest)) or np.any(
                (shortest <= 0.0) & (tau > 0.0)) or np.any(shortest > tau):
            raise ValueError(f"shortest_lags_s must be (m,) = {tau.shape} time constants in "
                             f"(0, lags_s], got {shortest.tolist()}")
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive sample time in s, got {dt!r}")
        if not np.all(np.isfinite(tau)) or np.any(tau < 0.0):
            raise ValueError(f"lags_s must be time constants >= 0 s, got {tau.tolist()}")
        if not (math.isfinite(tau_c) and tau_c >= 0.0):
            raise ValueError(f"compensated_lag_s must be a time constant >= 0 s, got "
                             f"{compensated_lag_s!r}")
        self.lags_s = tau
        self.dt = dt
        self.compensated_lag_s = tau_c
        lagged = tau > tau_c
        self.fraction = _fraction(tau, dt)
        """(m,) ``a``: the part of the distance to a held command a surface covers in one
        sample (1 without a lag)."""
        cap = 1.0 / _fraction(np.where(tau > 0.0, shortest, 0.0), dt)
        self.gain = np.minimum(np.where(
            lagged, _fraction(np.full_like(tau, tau_c), dt) / self.fraction, 1.0), cap)
        """(m,) the lead gain ``k = a_c / a`` (1 where the lag is not longer than ``tau_c``),
        capped by ``shortest_lags_s``."""
        self.reach_s = np.maximum(tau, dt)
        """(m,) ``max(tau, T)``, s: the command stays within ``rate`` times this of the
        measured position."""
        self.active = bool(np.any(tau > 0.0))
        """Whether any surface has a lag (``False``: the compensation is the identity)."""

    def command_box(self, lower: np.ndarray, upper: np.ndarray, rate_incr: np.ndarray,
                    rate_decr: np.ndarray, u_measured: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """The commands (rad) that keep the lag's rate within the rate limits (rad/s) and the
        travel ``[lower, upper]`` (rad) from the measured positions ``u_measured`` (rad); a
        surface outside its travel by more than that reach is commanded to the nearest
        reachable point."""
        reach_hi = u_measured + rate_incr * self.reach_s
        reach_lo = u_measured - rate_decr * self.reach_s
        lo = np.maximum(lower, reach_lo)
        hi = np.minimum(upper, reach_hi)
        outside = lo > hi
        if outside.any():
            x = np.clip(np.clip(u_measured, lower, upper), reach_lo, reach_hi)
            lo = np.where(outside, x, lo)
            hi = np.where(outside, x, hi)
        return lo, hi

    def target_box(self, lower: np.ndarray, upper: np.ndarray, rate_incr: np.ndarray,
                   rate_decr: np.ndarray, u_measured: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """The box (rad) an inversion law's targets are allocated in, from the travel ``[lower,
        upper]`` (rad), the rate limits (rad/s) and the measured positions ``u_measured``
        (rad): with a lag, the targets of :meth:`command_box`'s commands; without one
        (:attr:`active` False), the travel a surface can reach in one sample (``step_box``)."""
        if self.active:
            c_lo, c_hi = self.command_box(lower, upper, rate_incr, rate_decr, u_measured)
            return self.targets(c_lo, u_measured), self.targets(c_hi, u_measured)
        box = step_box(lower, upper, rate_incr, rate_decr, u_measured, self.dt)
        return box.lower, box.upper

    def targets(self, command: np.ndarray, u_measured: np.ndarray) -> np.ndarray:
        """The targets (rad) whose :meth:`command` from ``u_measured`` (rad) is ``command``
        (rad): with ``tau_c = 0``, where the nominal lags put the surfaces one sample later."""
        return u_measured + (command - u_measured) / self.gain

    def command(self, target: np.ndarray, u_measured: np.ndarray) -> np.ndarray:
        """The command (rad) that moves surfaces measured at ``u_measured`` (rad) towards
        ``target`` (rad) with the time constant ``tau_c`` through the nominal lags; the target
        itself when no surface has a lag (:attr:`active` False)."""
        if not self.active:
            return target
        return u_measured + self.gain * (target - u_measured)


def _fraction(tau: np.ndarray, dt: float) -> np.ndarray:
    """``1 - exp(-dt / tau)`` per element, 1 where ``tau`` is 0."""
    safe = np.where(tau > 0.0, tau, 1.0)
    return np.where(tau > 0.0, -np.expm1(-dt / safe), 1.0)


def check_compensated_lag(value: object) -> None:
    """Refuse a ``compensated_lag_s`` setting that is not a time constant >= 0 s (a number, not
    a bool), naming the value."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and value >= 0.0):
        raise ValueError(f"compensated_lag_s must be a time constant >= 0 s, got {value!r}")


def plant_compensation(plant: PlantModel, effectors: Sequence[Effector], dt: float,
                       actuator_model: bool, compensated_lag_s: float) -> ActuatorCompensation:
    """The compensation of the assumed ``plant``'s nominal lags on ``effectors`` (the
    controlled surfaces), sample time ``dt`` (s): the identity when ``actuator_model`` is
    False or the plant has no actuator dynamics (version v0), the lead gain capped for the
    short end of each surface's lag bracket (``Effector.lag_bracket_s``)."""
    from ftfc_gym.controllers.model_context import actuator_lags

    m = len(effectors)
    lags = actuator_lags(plant, effectors) if actuator_model and plant.is_v1 else (0.0,) * m
    shortest = tuple(min(x, e.lag_bracket_s[0]) if e.lag_bracket_s[0] > 0.0 else x
                     for x, e in zip(lags, effectors, strict=True))
    return ActuatorCompensation(lags, dt, compensated_lag_s, shortest)
