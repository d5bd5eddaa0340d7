"""OSQP 1.x plumbing shared by the MPC and allocation QPs: fixed sparsity, in-place updates.

OSQP is set up once with representative data; afterwards only values change. A changed sparsity
pattern would need a new ``setup``, and scipy silently drops zeros from matrices built from dense
arrays, so patterns are built here from explicit (row, col) lists and every entry that can ever be
nonzero keeps a slot even while its value is zero.

The hot path talks to OSQP's compiled solver object directly (``osqp.OSQP._solver``, the pybind11
``OSQPSolver``: ``update_data_vec``, ``update_data_mat``, ``solve``, ``info``, ``solution``); the
Python wrapper's ``update``/``solve`` clip the bounds to ``OSQP_INFTY``, keep a derivative cache
and build a ``SimpleNamespace`` of twenty fields on every call, which this module skips (the
cost is measured in ``docs/benchmarks.md``). Our bounds are always finite, so nothing is lost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

__all__ = ["OsqpSettings", "QpResult", "SparsePattern", "FixedPatternQP"]

SOLVED = int(osqp.SolverStatus.OSQP_SOLVED)


OSQP_NO_TIME_LIMIT = 1e10
"""OSQP's default ``time_limit`` (s), i.e. none; used when a setting of 0 disables the limit."""


@dataclass(frozen=True)
class OsqpSettings:
    """The OSQP settings the controller exposes (project defaults, see ``NdiMpcConfig``).

    Attributes:
        eps_abs, eps_rel: absolute and relative termination tolerances.
        max_iter: iteration cap per solve.
        time_limit: wall-time cap per solve, s (0 disables).
        check_termination: check convergence every this many iterations.
        scaling: OSQP's Ruiz equilibration passes (0 disables). Project default 0: in OSQP 1.x
            every matrix update re-runs the equilibration, and on the closed-loop benchmark
            the unscaled problem needs about as many iterations (``benchmarks/bench_qp.py``;
            the figures are in ``docs/benchmarks.md``).
        check_dualgap: also require OSQP 1.x's duality-gap test before stopping (OSQP's own
            default is True). Project default False: termination on the primal and dual
            residuals alone, OSQP 0.x's criterion, at the same tolerances. In the campaigns'
            sensor noise the gap test cost the MPC 10-30 % more iterations (rudder-hardover
            112 against 79 per step) for tracking within 0.02 points of nMAE (the figures are
            in ``docs/benchmarks.md``).
    """

    eps_abs: float = 3e-5
    eps_rel: float = 3e-5
    max_iter: int = 1000
    time_limit: float = 0.0
    check_termination: int = 5
    scaling: int = 0
    check_dualgap: bool = False

    def as_kwargs(self) -> dict[str, object]:
        """Keyword arguments for ``osqp.OSQP.setup``."""
        return dict(
            verbose=False,
            eps_abs=self.eps_abs,
            eps_rel=self.eps_rel,
            max_iter=self.max_iter,
            # OSQP 1.x rejects 0; its own "no limit" is 1e10 s
            time_limit=self.time_limit if self.time_limit > 0.0 else OSQP_NO_TIME_LIMIT,
            check_termination=self.check_termination,
            scaling=self.scaling,
            check_dualgap=self.check_dualgap,
            polishing=False,
            warm_starting=True,
        )


class SparsePattern:
    """A CSC matrix whose pattern is fixed by explicit (row, col) slots.

    ``index(rows, cols)`` gives the positions of entries in the CSC data array, so values can be
    scattered into a data vector without scipy ever seeing (and dropping) a zero.
    """

    def __init__(self, shape: tuple[int, int], rows: np.ndarray, cols: np.ndarray) -> None:
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        order = np.lexsort((rows, cols))  # column-major, rows ascending within a column
        keys = cols[order] * shape[0] + rows[order]
        if np.any(np.diff(keys) == 0):
            raise ValueError("sparsity pattern has duplicate (row, col) slots")
        self.shape = shape
        self._keys = keys
        self._rows = rows[order]
        indptr = np.zeros(shape[1] + 1, dtype=np.int64)
        np.add.at(indptr, cols[order] + 1, 1)
        self._indptr = np.cumsum(indptr)
        self.nnz = rows.size

    def index(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Positions in the data array of the slots (rows, cols) (same shape as the inputs)."""
        keys = np.asarray(cols, dtype=np.int64) * self.shape[0] + np.asarray(rows, np.int64)
        pos = np.searchsorted(self._keys, keys)
        if np.any(pos >= self.nnz) or np.any(self._keys[np.minimum(pos, self.nnz - 1)] != keys):
            raise KeyError("requested entries are not part of the sparsity pattern")
        return pos

    def matrix(self, data: np.ndarray) -> sp.csc_matrix:
        """The CSC matrix with these values (explicit zeros kept)."""
        mat = sp.csc_matrix((np.asarray(data, float), self._rows.copy(), self._indptr.copy()),
                            shape=self.shape)
        return mat


@dataclass(frozen=True, slots=True)
class QpResult:
    """One OSQP solve: ``x`` primal solution, ``solved`` status flag, ``status`` text."""

    x: np.ndarray
    solved: bool
    status: str
    iterations: int


class FixedPatternQP:
    """An OSQP problem set up once; values of q, l, u, P and A updated in place."""

    def __init__(
        self,
        p_pattern: SparsePattern,
        p_data: np.ndarray,
        q: np.ndarray,
        a_pattern: SparsePattern,
        a_data: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        settings: OsqpSettings,
    ) -> None:
        self._solver = osqp.OSQP()
        self._solver.setup(
            p_pattern.matrix(p_data), np.asarray(q, float), a_pattern.matrix(a_data),
            np.asarray(lower, float), np.asarray(upper, float), **settings.as_kwargs(),
        )
        self._ext = self._solver._solver  # compiled OSQPSolver (see the module docstring)
        self.n = p_pattern.shape[0]
        self.n_con = a_pattern.shape[0]
        self._rho0 = float(self._solver.settings.rho)
        self._zero_x = np.zeros(self.n)
        self._zero_y = np.zeros(self.n_con)

    def update(self, **kwargs: np.ndarray) -> None:
        """Forward to ``osqp.OSQP.update`` (q, l, u, Px, Ax; same pattern as at setup)."""
        self._solver.update(**kwargs)

    def update_vectors(
        self, q: np.ndarray | None, lower: np.ndarray | None, upper: np.ndarray | None
    ) -> None:
        """Replace q, l, u (finite float arrays; ``None`` keeps one). Cheap: no factorisation
        unless a constraint row changes between equality and inequality."""
        self._ext.update_data_vec(q, lower, upper)  # positional: cheaper in pybind11

    def update_matrices(self, p_data: np.ndarray | None, a_data: np.ndarray | None) -> None:
        """Replace the values of P and/or A (CSC order of the patterns); refactors the KKT."""
        self._ext.update_data_mat(p_data, None, a_data, None)  # P_x, P_i, A_x, A_i

    def warm_start(self, x: np.ndarray) -> None:
        """Start the next solve from primal ``x`` (the dual iterate is kept)."""
        self._ext.warm_start(x, None)

    def cold_start(self) -> None:
        """Reset the iterates to zero and the step size ``rho`` to its initial value."""
        self._ext.update_rho(self._rho0)
        self._ext.warm_start(self._zero_x, self._zero_y)

    def solve(self) -> QpResult:
        """Solve; never raises on a non-solved status (check ``solved``)."""
        ext = self._ext
        ext.solve()
        info = ext.info
        x = ext.solution.x  # a new array on every access
        # a finite sum has finite terms; only an infinite or NaN sum needs the full check
        solved = info.status_val == SOLVED and (math.isfinite(x.sum())
                                                or bool(np.isfinite(x).all()))
        return QpResult(x, solved, info.status, info.iter)
