"""Weighted, saturated, redistributed pseudo-inverse control allocation (numpy only).

Solves ``g u = v`` approximately inside a box: starting from a preferred deflection ``u_pref``
the moment error is distributed over the free surfaces by the weighted minimum-norm correction
``du = W^-1 gfᵀ (gf W^-1 gfᵀ)^-1 e``; the step stops at the first bound it meets, the surfaces
at that bound are frozen there, and the remaining error is redistributed over the others, until
the error is gone or no surface is left free. This is the allocator of the ``ndi-pinv``
baseline, the last-resort fallback of the NDI + MPC core, and (started from a QP solution) the
cheap refinement that restores the moment after a command is clipped into its bounds.
"""

from __future__ import annotations

import numpy as np

__all__ = ["pseudo_inverse_allocate", "redistribute"]

_RANK_TOL = 1e-9


def _max_abs(e: np.ndarray) -> float:
    """``max |e|`` of a short vector, computed on Python floats (docs/benchmarks.md: why)."""
    return max(abs(x) for x in e.tolist())


def _weighted_min_norm(gf: np.ndarray, winv: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Minimum weighted-norm ``du`` with ``gf du`` closest to ``e`` (rank-deficient safe)."""
    gw = gf * winv[None, :]
    mat = gw @ gf.T
    if mat.shape == (3, 3):
        # well-conditioned 3x3 (the usual case): closed-form inverse in Python floats, about a
        # tenth of the cost of ``eigh`` for so small a matrix
        (a, b, c), (_, d, f), (_, _, i) = mat.tolist()
        c00, c01, c02 = d * i - f * f, c * f - b * i, b * f - c * d
        det = a * c00 + b * c01 + c * c02
        trace = a + d + i
        if trace > 0.0 and det > _RANK_TOL * trace ** 3:
            c11, c12, c22 = a * i - c * c, b * c - a * f, a * d - b * b
            e0, e1, e2 = e.tolist()
            lam = np.array([c00 * e0 + c01 * e1 + c02 * e2, c01 * e0 + c11 * e1 + c12 * e2,
                            c02 * e0 + c12 * e1 + c22 * e2])
            return gw.T @ (lam / det)
    evals, evecs = np.linalg.eigh(mat)
    cutoff = _RANK_TOL * max(float(evals[-1]), 1e-300)
    inv = np.where(evals > cutoff, 1.0 / np.where(evals > cutoff, evals, 1.0), 0.0)
    lam = evecs @ (inv * (evecs.T @ e))
    return gw.T @ lam


def redistribute(
    g: np.ndarray,
    v: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    weights: np.ndarray,
    u_start: np.ndarray,
    tol: float = 1e-10,
) -> tuple[np.ndarray, bool]:
    """Move ``u_start`` (clipped into the box) towards ``g u = v``; report attainment.

    Each round takes the weighted minimum-norm correction over the free surfaces, scaled down
    to stop at the first bound it meets; the surfaces that reach a bound are frozen there and the
    remaining error is redistributed over the others. The moment error never grows, and at most
    ``m`` rounds are needed.

    Returns:
        ``(u, attained)``: ``u`` inside the box (a new array); ``attained`` is True when the
        largest moment error left is at most ``tol`` rad/s².
    """
    u = np.minimum(np.maximum(u_start, lower), upper)
    e = v - g @ u
    if _max_abs(e) <= tol:
        return u, True
    free = upper > lower
    winv_all = 1.0 / weights
    full_step_taken = False
    for _ in range(u.size + 1):
        if _max_abs(e) <= tol:
            return u, True
        if not free.any():
            break
        idx = np.flatnonzero(free)
        du = _weighted_min_norm(g[:, idx], winv_all[idx], e)
        ui, lo, hi = u[idx], lower[idx], upper[idx]
        # the step to each surface's bound along du (inf where du is 0), without a division
        # by zero and without an errstate context, which costs more than the division here
        room = np.divide(np.where(du > 0.0, hi - ui, lo - ui), du, out=np.full(du.shape, np.inf),
                         where=du != 0.0)
        alpha = min(1.0, float(room.min())) if room.size else 1.0
        alpha = max(alpha, 0.0)
        u[idx] = np.minimum(np.maximum(ui + alpha * du, lo), hi)
        e = v - g @ u
        if alpha >= 1.0:
            # A full step leaves the part of the error outside what the free surfaces can
            # produce, so a second round over the same surfaces only mops up rounding and a
            # third would find nothing: stop after the second (docs/benchmarks.md).
            if full_step_taken:
                break
            full_step_taken = True
            continue
        blocked = room <= alpha * (1.0 + 1e-12) + 1e-15
        if not blocked.any():
            break
        free[idx[blocked]] = False
    return u, _max_abs(e) <= tol


def pseudo_inverse_allocate(
    g: np.ndarray,
    v: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    weights: np.ndarray | None = None,
    u_pref: np.ndarray | None = None,
    tol: float = 1e-10,
) -> np.ndarray:
    """Deflections (m,) rad with ``g u ≈ v`` and ``lower <= u <= upper``.

    Args:
        g: (k, m) effectiveness, rad/s² per rad (k = 3 for roll, pitch, yaw).
        v: (k,) commanded angular acceleration, rad/s².
        lower, upper: (m,) box, rad (``lower == upper`` pins a surface).
        weights: (m,) positive cost per surface (larger = moved less); default ones.
        u_pref: (m,) starting / preferred deflection, rad; default zero (clipped into the box).
        tol: stop when the largest moment error is below this, rad/s².

    Returns:
        A new array inside the box. The moment is exact when the redistribution reaches it,
        otherwise the error left is what saturation forced.
    """
    g = np.asarray(g, dtype=float)
    m = g.shape[1]
    w = np.ones(m) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != (m,) or np.any(w <= 0.0):
        raise ValueError(f"pseudo-inverse weights must be {m} positive values, got {w}")
    start = np.zeros(m) if u_pref is None else np.asarray(u_pref, dtype=float)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    return redistribute(g, np.asarray(v, dtype=float), lower, upper, w, start, tol)[0]
