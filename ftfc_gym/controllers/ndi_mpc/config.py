"""Configuration of the NDI + MPC + control-allocation controller core."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ftfc_gym._config import FromDict
from ftfc_gym.controllers.config_fields import check_field_types
from ftfc_gym.controllers.solvers.qp import OsqpSettings
from ftfc_gym.envs.layout import CONTROL_DT_S

__all__ = ["APPROXIMATIONS", "CONTROL_DT_S", "FORMULATIONS", "MAX_HORIZON", "MAX_ITER",
           "MAX_OSQP_SCALING", "NdiMpcConfig", "Q_WEIGHT", "REFERENCE_TIME_CONSTANTS"]


REFERENCE_TIME_CONSTANTS: tuple[float, float, float] = (0.3, 0.3, 0.5)
"""Time constants (roll, pitch, yaw), s, of the first-order rate response the model-based
controllers ask for (project default; docs/benchmarks.md has the measurement behind it)."""

Q_WEIGHT: tuple[float, float, float] = (100.0, 100.0, 100.0)
"""Tracking weight of the MPC, (rad/s)^-2 (project default; docs/benchmarks.md has the
measurement behind it)."""

MAX_HORIZON = 100
"""Longest prediction horizon, samples (project bound, as ``bench controller``'s: 2 s at the
default control step; the QP's matrices grow with the horizon, and N = 10**6 asked for a
107 MiB allocation at the first solve)."""

MAX_ITER = 100_000
"""Largest OSQP iteration cap per solve and convergence-check interval (project bound: a
hundred times the default; more never fits in a control step)."""

MAX_OSQP_SCALING = 100
"""Most Ruiz equilibration passes (project bound: OSQP's default is 10)."""

APPROXIMATIONS = ("frozen", "previous", "reference_model", "jacobian")
"""How ``f(x)``, ``g(x)`` are approximated along the horizon (Joosten et al. 2008, sec. 4):
frozen at the measured state; evaluated on the previous solution's predicted rates; evaluated on
a stable first-order reference model of the rates; Jacobian linearisation at the measured state."""

FORMULATIONS = ("merged", "two_stage")
"""``two_stage``: the paper's MPC QP then allocation QP; ``merged``: one QP, allocation weights
inside the MPC cost (well posed: ``u`` is unique)."""


def _as_weight_matrix(value: Any, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3):
        raise ValueError(f"{name} must have shape (3,) or (3, 3), got {arr.shape}")
    if not np.allclose(arr, arr.T, rtol=1e-12, atol=1e-12):
        raise ValueError(f"{name} must be symmetric, got {arr.tolist()}")
    if not np.all(np.isfinite(arr)) or np.linalg.eigvalsh(arr).min() <= 0.0:
        raise ValueError(f"{name} must be positive definite, got {arr.tolist()}")
    return arr


def _is_integer(value: Any) -> bool:
    """``value`` is a Python or numpy integer (``bool`` is not)."""
    return not isinstance(value, bool) and isinstance(value, (int, np.integer))


def _freeze(value: Any) -> Any:
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(_freeze(v) for v in value)
    return value


@dataclass(frozen=True)
class NdiMpcConfig(FromDict):
    """Settings of :class:`~ftfc_gym.controllers.ndi_mpc.core.NdiMpcCore` (project defaults).

    These defaults are the controller ``ndi-mpc`` flies (one set: the policy adds none of its
    own), for a 747 at the default control step :data:`CONTROL_DT_S`. The OSQP tolerances and
    iteration cap default to :class:`~ftfc_gym.controllers.solvers.qp.OsqpSettings`'.

    Attributes:
        horizon: prediction horizon ``N`` in samples (1 to :data:`MAX_HORIZON`).
        sample_time: ``T``, s (> 0).
        q_weight: tracking weight on the body-rate error, (3,) diagonal or (3, 3) symmetric
            positive definite, (rad/s)^-2.
        qu_weight: allocation weight on deflection, scalar or (m,) per surface, > 0, rad^-2.
        ru_weight: allocation weight on the change of deflection per sample, scalar or (m,),
            >= 0, rad^-2.
        approximation: one of :data:`APPROXIMATIONS`.
        formulation: one of :data:`FORMULATIONS`.
        eps_abs, eps_rel: OSQP tolerances (> 0).
        max_iter: OSQP iteration cap per solve (>= 1); project default 1000, chosen so that a
            solve that hits it plus the ``short_horizon`` fallback fits in one control step
            (docs/benchmarks.md).
        time_limit: OSQP wall-time cap per solve, s (0 disables; project default 0). A wall-time
            cap makes results depend on machine load, so runs would not repeat bit for bit;
            set it (e.g. 5e-3, T/4) for hard real-time use.
        check_termination: OSQP convergence-check interval (>= 1).
        reference_time_constants: (3,) time constants of the first-order rate reference model
            (roll, pitch, yaw), s; also the gains of the pseudo-inverse fallback.
        use_fdi: apply the FDI report (effectiveness, availability) passed with the limits.
        shift_warm_start: warm-start each MPC solve from the previous plan advanced a step.
        matrix_reuse_tol: keep OSQP's KKT factorisation while no entry of ``g`` moved by more
            than this fraction of its largest magnitude since the last one, the difference
            carried in the right-hand side and checked after the solve (``mpc`` module
            docstring); 0 refactors whenever ``g`` changes. Project default 2e-3.
        osqp_scaling: OSQP's Ruiz equilibration passes (0 disables; project default, see
            :class:`~ftfc_gym.controllers.solvers.qp.OsqpSettings`).
        osqp_check_dualgap: also stop OSQP on its duality-gap test (project default False:
            the primal and dual residuals alone, see
            :class:`~ftfc_gym.controllers.solvers.qp.OsqpSettings`).
        short_horizon_fallback: when the MPC solve fails and no plan made under the current
            limits is left to shift, solve the one-step (``N = 1``) problem (always feasible)
            before resorting to the pseudo-inverse law.
        actuator_lag_s: time constant of each surface's first-order actuator lag in the
            prediction model, s (scalar or (m,) per surface, >= 0; 0: no lag, the project
            default, as the paper's MPC). With a lag the QP plans the surface positions, which
            the command reaches through the lag (``mpc`` module docstring).
    """

    horizon: int = 10
    sample_time: float = CONTROL_DT_S
    q_weight: tuple = Q_WEIGHT
    qu_weight: float | tuple = 1e-4
    ru_weight: float | tuple = 1e-3
    approximation: str = "frozen"
    formulation: str = "merged"
    eps_abs: float = OsqpSettings.eps_abs
    eps_rel: float = OsqpSettings.eps_rel
    max_iter: int = OsqpSettings.max_iter
    time_limit: float = OsqpSettings.time_limit
    check_termination: int = OsqpSettings.check_termination
    reference_time_constants: tuple = REFERENCE_TIME_CONSTANTS
    use_fdi: bool = True
    shift_warm_start: bool = True
    matrix_reuse_tol: float = 2e-3
    osqp_scaling: int = OsqpSettings.scaling
    osqp_check_dualgap: bool = OsqpSettings.check_dualgap
    short_horizon_fallback: bool = True
    actuator_lag_s: float | tuple = 0.0

    def __post_init__(self) -> None:
        check_field_types(self)
        for name in ("q_weight", "qu_weight", "ru_weight", "reference_time_constants",
                     "actuator_lag_s"):
            object.__setattr__(self, name, _freeze(getattr(self, name)))
        self._check_horizon()
        self._check_weights()
        self._check_choices()
        self._check_solver()
        lag = np.atleast_1d(np.asarray(self.actuator_lag_s, dtype=float))
        if lag.ndim != 1 or not np.all(np.isfinite(lag)) or np.any(lag < 0.0):
            raise ValueError(f"actuator_lag_s must be >= 0 s (scalar or per surface; 0: no "
                             f"lag), got {self.actuator_lag_s!r}")
        tau = np.asarray(self.reference_time_constants, dtype=float)
        if tau.shape != (3,) or not np.all(np.isfinite(tau)) or np.any(tau <= 0.0):
            raise ValueError(
                f"reference_time_constants must be 3 positive values (s), "
                f"got {self.reference_time_constants!r}"
            )

    def _check_horizon(self) -> None:
        """``horizon`` an integer >= 1, ``sample_time`` positive."""
        if not _is_integer(self.horizon):
            raise ValueError(f"horizon must be an integer >= 1, got {self.horizon!r}")
        if not 1 <= self.horizon <= MAX_HORIZON:
            raise ValueError(f"horizon must be from 1 to {MAX_HORIZON} samples, got "
                             f"{self.horizon!r}")
        if not (np.isfinite(self.sample_time) and self.sample_time > 0.0):
            raise ValueError(f"sample_time must be positive (s), got {self.sample_time!r}")

    def _check_weights(self) -> None:
        """``q_weight`` symmetric positive definite, ``qu_weight`` > 0, ``ru_weight`` >= 0."""
        _as_weight_matrix(self.q_weight, "q_weight")
        qu = np.atleast_1d(np.asarray(self.qu_weight, dtype=float))
        ru = np.atleast_1d(np.asarray(self.ru_weight, dtype=float))
        if qu.ndim != 1 or not np.all(np.isfinite(qu)) or np.any(qu <= 0.0):
            raise ValueError(
                f"qu_weight must be positive definite (scalar or per-surface values > 0), "
                f"got {self.qu_weight!r}"
            )
        if ru.ndim != 1 or not np.all(np.isfinite(ru)) or np.any(ru < 0.0):
            raise ValueError(
                f"ru_weight must be positive semidefinite (scalar or per-surface values >= 0), "
                f"got {self.ru_weight!r}"
            )

    def _check_choices(self) -> None:
        """``approximation`` and ``formulation`` among their valid choices."""
        if self.approximation not in APPROXIMATIONS:
            raise ValueError(
                f"unknown approximation {self.approximation!r}; valid choices: "
                f"{', '.join(APPROXIMATIONS)}"
            )
        if self.formulation not in FORMULATIONS:
            raise ValueError(
                f"unknown formulation {self.formulation!r}; valid choices: "
                f"{', '.join(FORMULATIONS)}"
            )

    def _check_solver(self) -> None:
        """The OSQP settings and ``matrix_reuse_tol`` in their ranges."""
        for name in ("eps_abs", "eps_rel"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val > 0.0):
                raise ValueError(f"{name} must be positive, got {val!r}")
        for name in ("max_iter", "check_termination"):
            val = getattr(self, name)
            if not _is_integer(val) or not 1 <= val <= MAX_ITER:
                raise ValueError(f"{name} must be an integer from 1 to {MAX_ITER}, got {val!r}")
        if not (np.isfinite(self.time_limit) and self.time_limit >= 0.0):
            raise ValueError(f"time_limit must be >= 0 s (0 disables), got {self.time_limit!r}")
        if not (np.isfinite(self.matrix_reuse_tol) and 0.0 <= self.matrix_reuse_tol < 1.0):
            raise ValueError(
                f"matrix_reuse_tol must be in [0, 1) (0 disables), got {self.matrix_reuse_tol!r}"
            )
        if not _is_integer(self.osqp_scaling) or not 0 <= self.osqp_scaling <= MAX_OSQP_SCALING:
            raise ValueError(f"osqp_scaling must be an integer from 0 to {MAX_OSQP_SCALING}, "
                             f"got {self.osqp_scaling!r}")

    @property
    def q_matrix(self) -> np.ndarray:
        """Tracking weight as a (3, 3) array, (rad/s)^-2."""
        return _as_weight_matrix(self.q_weight, "q_weight")

    def weights(self, n_effectors: int) -> tuple[np.ndarray, np.ndarray]:
        """``(qu, ru)`` as (m,) arrays; a per-surface length other than ``m`` raises."""
        out = []
        for name in ("qu_weight", "ru_weight"):
            arr = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if arr.size == 1:
                arr = np.full(n_effectors, float(arr[0]))
            if arr.shape != (n_effectors,):
                raise ValueError(
                    f"{name} has {arr.size} values but the effector set has {n_effectors}"
                )
            out.append(arr)
        return out[0], out[1]

    def lag_factors(self, n_effectors: int) -> np.ndarray | None:
        """Per-surface one-sample gain ``a = 1 - exp(-T / tau)`` of the actuator lag (the exact
        discretisation of the first-order lag over a held command; 1 where ``tau`` is 0), (m,);
        ``None`` when no surface has a lag. A per-surface length other than ``m`` raises."""
        lag = np.atleast_1d(np.asarray(self.actuator_lag_s, dtype=float))
        if lag.size == 1:
            lag = np.full(n_effectors, float(lag[0]))
        if lag.shape != (n_effectors,):
            raise ValueError(f"actuator_lag_s has {lag.size} values but the effector set has "
                             f"{n_effectors}")
        if not np.any(lag > 0.0):
            return None
        t = self.sample_time
        return np.array([1.0 - math.exp(-t / x) if x > 0.0 else 1.0 for x in lag.tolist()])

    @property
    def osqp_settings(self) -> OsqpSettings:
        """The OSQP part of the settings."""
        return OsqpSettings(self.eps_abs, self.eps_rel, int(self.max_iter), self.time_limit,
                            int(self.check_termination), int(self.osqp_scaling),
                            bool(self.osqp_check_dualgap))
