"""Recursive least squares with stabilised forgetting, an excitation gate and bounds.

One estimator fits ``y = theta . phi + e`` for one coefficient (step 2 of the two-step
identification, :mod:`.identification`). Three safeguards keep it honest in closed loop, where
the paper (Joosten et al. 2008, section 4) reports that its identification "suffers from lack of
excitation" in steady flight:

* **Stabilised forgetting** (Kulhavy & Zarrop 1993): the information matrix forgets towards
  the prior, ``R <- lambda R + (1 - lambda) R0 + phi phi^T / sigma^2``, so the covariance
  ``P = R^-1`` never exceeds the prior ``P0`` (no wind-up as ``lambda^-k``) and a direction
  the data stop exciting relaxes towards the prior mean, not to wherever noise pushes it.
* **Excitation gate** (conditional updating): the running standard deviation of each regressor
  over ``excitation_s``, times the prior standard deviation of its parameter, is the
  coefficient change that regressor could explain; when none exceeds ``dead_zone`` the sample
  carries too little information and is neither learnt nor forgotten: the estimate is
  **held**. Only the bias (the first regressor, 1) keeps following the residual of the
  current fit then, with time constant ``bias_time_s`` (a trim integrator).
* **Bounds**: every parameter is clipped to ``[lower, upper]`` after each update (the
  information stays; the estimate handed out is inside the bounds).

Units: those of ``y`` and ``phi``; times in s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["GatedRls"]


class GatedRls:
    """RLS for one output with stabilised forgetting, an excitation gate and bounds.

    Args:
        prior_mean: (n,) prior parameter values (the offline model).
        prior_std: (n,) prior standard deviations (> 0).
        noise_std: assumed standard deviation of the equation error ``e`` (> 0).
        forgetting: ``lambda`` per sample (0.9 <= lambda <= 1).
        dt: sample time, s (> 0).
        dead_zone: excitation threshold in units of ``y`` (> 0).
        excitation_s: time constant of the excitation monitor, s (> 0).
        bias_time_s: time constant of the bias tracking while held, s (> 0); the first
            regressor must be the constant 1 for it (``bias_index=0``), ``None`` disables it.
        lower, upper: (n,) bounds (``-inf``/``inf`` allowed; lower <= prior <= upper).
        active: (n,) which parameters are estimated (the others stay at the prior mean).
    """

    def __init__(self, prior_mean: Sequence[float] | np.ndarray,
                 prior_std: Sequence[float] | np.ndarray, noise_std: float,
                 forgetting: float, dt: float, dead_zone: float, excitation_s: float,
                 bias_time_s: float | None = None, lower: Sequence[float] | None = None,
                 upper: Sequence[float] | None = None,
                 active: Sequence[bool] | None = None) -> None:
        mean = np.asarray(prior_mean, dtype=float)
        std = np.asarray(prior_std, dtype=float)
        n = mean.size
        if std.shape != (n,) or not np.all(np.isfinite(std)) or np.any(std <= 0.0):
            raise ValueError(f"prior_std must be {n} numbers > 0, got {prior_std!r}")
        for name, v in (("noise_std", noise_std), ("dt", dt), ("dead_zone", dead_zone),
                        ("excitation_s", excitation_s)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be a number > 0, got {v!r}")
        if not 0.9 <= forgetting <= 1.0:
            raise ValueError(f"forgetting must lie in [0.9, 1], got {forgetting!r}")
        if bias_time_s is not None and not (math.isfinite(bias_time_s) and bias_time_s > 0.0):
            raise ValueError(f"bias_time_s must be > 0 s or None, got {bias_time_s!r}")
        self.lower = np.full(n, -np.inf) if lower is None else np.asarray(lower, dtype=float)
        self.upper = np.full(n, np.inf) if upper is None else np.asarray(upper, dtype=float)
        if np.any(self.lower > mean) or np.any(self.upper < mean):
            raise ValueError(f"the prior mean {mean.tolist()} lies outside the bounds "
                             f"[{self.lower.tolist()}, {self.upper.tolist()}]")
        act = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        self._idx = np.flatnonzero(act)
        self.prior_mean, self.prior_std = mean, std
        self.weight = 1.0 / noise_std ** 2
        self.forgetting = float(forgetting)
        self.dead_zone = float(dead_zone)
        self._lam_exc = math.exp(-dt / excitation_s)
        self._bias_gain = None if bias_time_s is None else 1.0 - math.exp(-dt / bias_time_s)
        self._r0 = np.diag(1.0 / std[self._idx] ** 2)
        self._prior_mean_active = mean[self._idx]
        self._prior_std_active = std[self._idx]
        self._bias = 0 if self._idx.size and self._idx[0] == 0 else None
        self.reset()

    def reset(self) -> None:
        """Back to the prior (mean and covariance) and an empty excitation monitor."""
        self.theta = self.prior_mean.copy()
        self._R = self._r0.copy()
        self._std: np.ndarray | None = None  # std() of the current R (None: not computed)
        self._mean = np.zeros(self._idx.size)
        self._var = np.zeros(self._idx.size)
        self.samples = 0
        self.updates = 0
        self.held = 0
        self.residual = 0.0
        self.gate_ratio = 0.0

    #: The last sample's largest excitation (:meth:`excitation`, the bias excluded) over
    #: ``dead_zone``: below 1 the sample was held (0 before the first sample).
    gate_ratio: float

    def excitation(self) -> np.ndarray:
        """(n_active,) running standard deviation of each active regressor times its prior
        standard deviation (units of ``y``)."""
        return np.sqrt(self._var) * self._prior_std_active

    def update(self, phi: np.ndarray, y: float) -> bool:
        """One sample; returns True if it was learnt (False: held by the excitation gate)."""
        x = np.asarray(phi, dtype=float)[self._idx]
        if self.samples == 0:
            self._mean[:] = x
        d = x - self._mean
        le = self._lam_exc
        self._mean += (1.0 - le) * d
        self._var = le * (self._var + (1.0 - le) * d * d)
        self.samples += 1
        th = self.theta[self._idx]
        self.residual = float(y - x @ th)
        exc = self.excitation()
        bias = self._bias
        if bias is not None:
            exc = exc[1:]  # the constant regressor carries no excitation
        largest = float(np.max(exc)) if exc.size else 0.0
        self.gate_ratio = largest / self.dead_zone if exc.size else 0.0
        if exc.size == 0 or largest < self.dead_zone:
            self.held += 1
            if bias is not None and self._bias_gain is not None:
                gain = 1.0 if self.updates == 0 and self.held == 1 else self._bias_gain
                self.theta[self._idx[bias]] += gain * self.residual
                self._clip()
            return False
        lam = self.forgetting
        R = self._R
        self._std = None
        # information form: the prior mean enters through R0 theta0 (stabilised forgetting
        # towards the prior); b = R theta before the update
        mean0 = self._prior_mean_active
        b = R @ (th - mean0)
        R *= lam
        R += (1.0 - lam) * self._r0 + self.weight * np.outer(x, x)
        yb = y - x @ mean0
        b = lam * b + self.weight * x * yb
        self.theta[self._idx] = mean0 + np.linalg.solve(R, b)
        self._clip()
        self.updates += 1
        return True

    def bias_gate_index(self) -> int | None:
        """Index (among the active parameters) of the bias, if the first parameter is active."""
        return self._bias

    def _clip(self) -> None:
        np.clip(self.theta, self.lower, self.upper, out=self.theta)

    def covariance(self) -> np.ndarray:
        """(n, n) parameter covariance (the prior's for parameters not estimated)."""
        out = np.diag(self.prior_std ** 2)
        ix = np.ix_(self._idx, self._idx)
        out[ix] = np.linalg.inv(self._R)
        return out

    def std(self) -> np.ndarray:
        """(n,) parameter standard deviations (computed once per learnt sample: a held sample
        leaves the information matrix, and with it the covariance, as it was)."""
        if self._std is None:
            self._std = np.sqrt(np.diag(self.covariance()))
        return self._std.copy()

    def information_ratio(self) -> np.ndarray:
        """(n,) ``R_ii / R0_ii`` (1: nothing learnt beyond the prior; 1 for inactive ones)."""
        out = np.ones(self.prior_mean.size)
        out[self._idx] = np.diag(self._R) / np.diag(self._r0)
        return out
