"""Performance metrics over trajectories: pure functions with stated units.

Conventions:

* The tracking error of a state is ``e = ref - y`` in the state's unit (see
  :mod:`ftfc_gym.assessment.trajectory`); for the angles in :data:`WRAPPED_STATES` it is
  wrapped to [-pi, pi) so a heading error across north is small.
* Times are in seconds on the trajectory's clock.

nMAE (normalised mean absolute error) follows Dally & van Kampen (2022), "Soft actor-critic deep
reinforcement learning for fault tolerant flight control": for each tracked state,
``nMAE = mean|ref - y| / (max ref - min ref)``. A constant reference would divide by zero, so the
denominator is ``max(max ref - min ref, floor)`` with a per-state floor, :data:`NMAE_FLOORS`. The
floors are a **project default** (not from Dally & van Kampen): roughly a quarter to a tenth of
the amplitude of the manoeuvres the benchmark commands, so that a constant-reference channel
with an error of a tenth of its floor scores 10 %.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from types import MappingProxyType

import numpy as np

from ftfc_gym.assessment.trajectory import (
    CMD_PREFIX,
    POS_PREFIX,
    REF_PREFIX,
    Trajectory,
)

__all__ = [
    "relative_settling_time",
    "DVK_FLOOR_RAD",
    "DVK_STATES",
    "NMAE_FLOORS",
    "RECOVERY_BANDS",
    "SATURATION_TOLERANCE",
    "WRAPPED_STATES",
    "HOLD_RATIO_ACTIVE_FRACTION",
    "HOLD_RATIO_MIN_EXCURSION",
    "control_activity",
    "hold_error_ratio",
    "max_abs_error",
    "nmae",
    "nmae_floor",
    "recovery_band",
    "recovery_time",
    "rmse",
    "saturation_time",
    "saturation_times",
    "summary_metrics",
    "time_to_stay_within",
    "tracking_error",
    "violation_steps",
    "wrap_angle",
]

_DEG = math.pi / 180.0

#: States whose error is wrapped to [-pi, pi).
WRAPPED_STATES = frozenset({"phi", "psi", "heading"})

#: The attitude states of the like-for-like nMAE of Dally & van Kampen (2022).
DVK_STATES = ("theta", "phi", "beta")

#: Their nMAE floor: the reference's range, at least 10 deg (rad).
DVK_FLOOR_RAD = 10.0 * _DEG

#: nMAE denominator floor per state, in the state's SI unit (project default, see module doc).
NMAE_FLOORS: Mapping[str, float] = MappingProxyType(
    {
        "p": 5.0 * _DEG, "q": 5.0 * _DEG, "r": 5.0 * _DEG,  # rad/s
        "phi": 5.0 * _DEG, "theta": 5.0 * _DEG, "psi": 5.0 * _DEG,  # rad
        "heading": 5.0 * _DEG, "gamma": 5.0 * _DEG,  # rad
        "alpha": 2.0 * _DEG, "beta": 2.0 * _DEG,  # rad
        "vtas": 5.0, "vcas": 5.0,  # m/s
        "mach": 0.02,
        "qbar": 500.0,  # Pa
        "altitude": 30.0, "altitude_agl": 30.0,  # m
        "nz": 0.25,  # g
        "vertical_speed": 2.5,  # m/s
        "glideslope_dev": 0.35 * _DEG, "localiser_dev": 1.25 * _DEG,  # rad (about one dot)
    }
)

#: A state's reference counts as moving when its largest excursion from the initial value
#: exceeds this fraction of the state's nMAE floor (project default: far below any commanded
#: manoeuvre, far above float round-off).
HOLD_RATIO_MIN_EXCURSION = 1e-3

#: :func:`hold_error_ratio` averages over the samples where the reference is away from its
#: initial value by more than this fraction of its largest excursion (project default).
HOLD_RATIO_ACTIVE_FRACTION = 0.05

#: Default recovery band per state (|error| within which a state counts as recovered), in the
#: state's SI unit. Project default: about a fifth to a half of the nMAE floor.
RECOVERY_BANDS: Mapping[str, float] = MappingProxyType(
    {
        "p": 1.0 * _DEG, "q": 1.0 * _DEG, "r": 1.0 * _DEG,  # rad/s
        "phi": 2.0 * _DEG, "theta": 2.0 * _DEG, "psi": 2.0 * _DEG,  # rad
        "heading": 2.0 * _DEG, "gamma": 2.0 * _DEG,  # rad
        "alpha": 1.0 * _DEG, "beta": 1.0 * _DEG,  # rad
        "vtas": 2.5, "vcas": 2.5,  # m/s
        "mach": 0.01,
        "qbar": 250.0,  # Pa
        "altitude": 15.0, "altitude_agl": 15.0,  # m
        "nz": 0.1,  # g
        "vertical_speed": 1.0,  # m/s
        "glideslope_dev": 0.175 * _DEG, "localiser_dev": 0.625 * _DEG,  # rad (half a dot)
    }
)

#: An effector counts as saturated within this fraction of its travel from a limit
#: (project default).
SATURATION_TOLERANCE = 0.005


def wrap_angle(x: np.ndarray | float) -> np.ndarray:
    """Wrap angles (rad) to [-pi, pi)."""
    return (np.asarray(x, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def _lookup(table: Mapping[str, float], state: str, override: Mapping[str, float] | None,
            what: str) -> float:
    if override is not None and state in override:
        value = float(override[state])
    elif state in table:
        value = float(table[state])
    else:
        raise KeyError(
            f"no default {what} for state {state!r}; states with defaults: {sorted(table)}; "
            f"pass one explicitly (e.g. {{{state!r}: value}})"
        )
    if not value > 0.0:
        raise ValueError(f"{what} for {state!r} must be positive, got {value}")
    return value


def nmae_floor(state: str, floors: Mapping[str, float] | None = None) -> float:
    """The nMAE floor of ``state`` (SI unit of the state): ``floors`` override, else default."""
    return _lookup(NMAE_FLOORS, state, floors, "nMAE floor")


def recovery_band(state: str, bands: Mapping[str, float] | None = None) -> float:
    """The recovery band of ``state`` (SI unit of the state): ``bands`` override, else default."""
    return _lookup(RECOVERY_BANDS, state, bands, "recovery band")


def tracking_error(traj: Trajectory, state: str) -> np.ndarray:
    """``ref/<state> - <state>`` per sample, in the state's unit (wrapped for angle states)."""
    err = traj.channel(REF_PREFIX + state) - traj.channel(state)
    return wrap_angle(err) if state in WRAPPED_STATES else err


def nmae(reference: np.ndarray, output: np.ndarray, floor: float, wrap: bool = False) -> float:
    """Normalised mean absolute error (dimensionless; 0.05 is 5 %).

    ``mean|reference - output| / max(max(reference) - min(reference), floor)``.

    Args:
        reference: reference samples (unit of the tracked state).
        output: tracked-state samples, the same unit and shape as ``reference``.
        floor: lower bound on the denominator, same unit (> 0).
        wrap: wrap the error to [-pi, pi) (for angles in rad).
    """
    ref = np.asarray(reference, dtype=float)
    y = np.asarray(output, dtype=float)
    if ref.shape != y.shape or ref.size == 0:
        raise ValueError(f"reference and output must be non-empty and equal in shape, got "
                         f"{ref.shape} and {y.shape}")
    if not floor > 0.0:
        raise ValueError(f"floor must be positive, got {floor}")
    err = ref - y
    if wrap:
        err = wrap_angle(err)
    span = float(np.max(ref) - np.min(ref))
    return float(np.mean(np.abs(err)) / max(span, floor))


def rmse(error: np.ndarray) -> float:
    """Root-mean-square of ``error`` (unit of the error)."""
    e = np.asarray(error, dtype=float)
    if e.size == 0:
        raise ValueError("rmse of an empty error signal")
    return float(np.sqrt(np.mean(e * e)))


def max_abs_error(error: np.ndarray) -> float:
    """Maximum of ``|error|`` (unit of the error)."""
    e = np.asarray(error, dtype=float)
    if e.size == 0:
        raise ValueError("max_abs_error of an empty error signal")
    return float(np.max(np.abs(e)))


def time_to_stay_within(time: np.ndarray, deviation: np.ndarray, band: float, start_s: float,
                        min_hold_s: float = 0.0) -> float | None:
    """Time (s) after ``start_s`` until ``|deviation| <= band`` holds for the rest of the record.

    Only samples with ``time >= start_s`` count. Returns 0.0 if the deviation never leaves the
    band; ``None`` if it is outside the band at the last sample, if no sample lies after
    ``start_s``, or if it has stayed inside for less than ``min_hold_s`` when the record ends.
    """
    t = np.asarray(time, dtype=float)
    d = np.abs(np.asarray(deviation, dtype=float))
    if t.shape != d.shape:
        raise ValueError(f"time and deviation differ in shape: {t.shape} vs {d.shape}")
    if not band > 0.0:
        raise ValueError(f"band must be positive, got {band}")
    after = t >= start_s
    if not np.any(after):
        return None
    t, d = t[after], d[after]
    outside = np.flatnonzero(d > band)
    if outside.size == 0:
        t_in = float(t[0])
        result = 0.0
    else:
        last = int(outside[-1])
        if last == t.size - 1:
            return None
        t_in = float(t[last + 1])
        result = t_in - float(start_s)
    if float(t[-1]) - t_in < min_hold_s:
        return None
    return result


def relative_settling_time(time: np.ndarray, values: np.ndarray, tol: float) -> float | None:
    """The time (s, on ``time``'s clock) from which ``values`` stay within ``tol`` (a fraction)
    of their final value to the end of the record, e.g. when an estimate has converged;
    ``None`` when the final value is zero (no relative band)."""
    v = np.asarray(values, dtype=float)
    final = float(v[-1])
    if final == 0.0:
        return None
    t0 = float(np.asarray(time, dtype=float)[0])
    after = time_to_stay_within(time, v - final, tol * abs(final), t0)
    return None if after is None else t0 + after


RECOVERY_HOLD_S = 5.0
"""A fault counts as recovered once the tracking error has stayed inside its band this long (s),
or to the end of the record if that is sooner (project default). Without a hold time a
reference manoeuvre flown well after the fault would count as part of the recovery."""


def recovery_time(time: np.ndarray, error: np.ndarray, onset_s: float, band: float,
                  hold_s: float = RECOVERY_HOLD_S) -> float | None:
    """Recovery time (s) after a fault at ``onset_s``.

    The time from ``onset_s`` until the tracking error is inside ``[-band, band]`` (units of the
    error) and stays there for ``hold_s`` (or to the end of the record, if that is sooner);
    0.0 if it is inside from the onset on, ``None`` if it never recovers.
    """
    t = np.asarray(time, dtype=float)
    d = np.abs(np.asarray(error, dtype=float))
    if t.shape != d.shape:
        raise ValueError(f"time and error differ in shape: {t.shape} vs {d.shape}")
    if not band > 0.0:
        raise ValueError(f"band must be positive, got {band}")
    if not hold_s >= 0.0:
        raise ValueError(f"hold_s must be >= 0, got {hold_s}")
    after = t >= onset_s
    if not np.any(after):
        return None
    t, inside = t[after], d[after] <= band
    # runs of consecutive inside samples: starts where inside begins, ends where it stops
    edges = np.diff(np.concatenate(([0], inside.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    for a, b in zip(starts, ends, strict=True):
        if b == t.size - 1 or t[b] - t[a] >= hold_s:
            return float(t[a] - float(onset_s))
    return None


def control_activity(commands: Mapping[str, np.ndarray]) -> float:
    """Control activity ``sum_k ||u_k - u_(k-1)||^2`` over all given command signals.

    Each signal is in its own unit (rad for surfaces, 0..1 for engines), so the result is a sum
    of rad^2 and squared fractions: compare it between policies on the same scenario only.
    Returns 0.0 for no signals or a single sample.
    """
    total = 0.0
    for name, u in commands.items():
        arr = np.asarray(u, dtype=float)
        if arr.ndim != 1:
            raise ValueError(f"command {name!r} must be 1-D, got shape {arr.shape}")
        du = np.diff(arr)
        total += float(np.sum(du * du))
    return total


def saturation_time(time: np.ndarray, position: np.ndarray, lower: float, upper: float,
                    tolerance: float = SATURATION_TOLERANCE) -> float:
    """Time (s) an effector spends at or beyond a travel limit.

    A sample is saturated when ``position <= lower + tol`` or ``position >= upper - tol`` with
    ``tol = tolerance * (upper - lower)``. Sample ``k`` is held for ``time[k+1] - time[k]``
    (zero-order hold), so the last sample adds nothing.
    """
    if not upper > lower:
        raise ValueError(f"saturation limits need lower < upper, got ({lower}, {upper})")
    t = np.asarray(time, dtype=float)
    x = np.asarray(position, dtype=float)
    if t.shape != x.shape:
        raise ValueError(f"time and position differ in shape: {t.shape} vs {x.shape}")
    tol = tolerance * (upper - lower)
    sat = (x <= lower + tol) | (x >= upper - tol)
    return float(np.sum(np.diff(t) * sat[:-1]))


def saturation_times(traj: Trajectory, limits: Mapping[str, tuple[float, float]],
                     tolerance: float = SATURATION_TOLERANCE) -> dict[str, float]:
    """Time at saturation (s) per effector, using ``pos/<name>`` if recorded, else ``cmd/<name>``.

    ``limits`` maps effector name to ``(min, max)`` in the effector's unit (rad or 0..1).
    Effectors in ``limits`` that the trajectory does not record are skipped, so the whole
    effector table can be passed.
    """
    out: dict[str, float] = {}
    for name in sorted(limits):
        lo, hi = limits[name]
        for prefix in (POS_PREFIX, CMD_PREFIX):
            if traj.has(prefix + name):
                out[name] = saturation_time(traj.time, traj.channel(prefix + name), float(lo),
                                            float(hi), tolerance)
                break
    return out


def violation_steps(violations: Iterable[np.ndarray]) -> int:
    """Number of samples at which at least one of the boolean violation masks is True."""
    combined: np.ndarray | None = None
    for mask in violations:
        m = np.asarray(mask, dtype=bool)
        combined = m.copy() if combined is None else (combined | m)
    return 0 if combined is None else int(np.count_nonzero(combined))


def hold_error_ratio(reference: np.ndarray, output: np.ndarray, wrap: bool = False
                     ) -> float:
    """Tracking error relative to the error of holding the initial value (dimensionless),
    while the reference is manoeuvring.

    ``mean|reference - output| / mean|reference - reference[0]|``, both means over the samples
    where ``|reference - reference[0]|`` exceeds :data:`HOLD_RATIO_ACTIVE_FRACTION` of its
    largest value (the manoeuvre). It is 1 for an output that stays where the reference
    started (trim hold: every episode starts in trim with the reference at the trim value), 0
    for perfect tracking, above 1 for an output that drifts the wrong way. The denominator is
    the reference's own size, so the ratio does not depend on how much of the record the
    manoeuvre fills (nMAE, divided by the span, does: a doublet in a long record gives trim
    hold a small nMAE); errors outside the manoeuvre (a fault transient after it) are left to
    the nMAE and recovery criteria. Raises ``ValueError`` for a reference that does not move.
    """
    ref = np.asarray(reference, dtype=float)
    y = np.asarray(output, dtype=float)
    if ref.shape != y.shape or ref.size == 0:
        raise ValueError(f"reference and output must be non-empty and equal in shape, got "
                         f"{ref.shape} and {y.shape}")
    err, exc = ref - y, ref - ref[0]
    if wrap:
        err, exc = wrap_angle(err), wrap_angle(exc)
    size = np.abs(exc)
    peak = float(np.max(size))
    if not peak > 0.0:
        raise ValueError("the reference does not move: the hold-error ratio is undefined")
    active = size > HOLD_RATIO_ACTIVE_FRACTION * peak
    return float(np.mean(np.abs(err[active])) / np.mean(size[active]))


def summary_metrics(traj: Trajectory,
                    effector_limits: Mapping[str, tuple[float, float]] | None = None,
                    floors: Mapping[str, float] | None = None,
                    bands: Mapping[str, float] | None = None,
                    ) -> dict[str, float | int | bool | None]:
    """The standard metric set of one trajectory, as a flat dictionary.

    Keys (units in brackets; ``<s>`` a tracked state, ``<e>`` an effector):

    * ``duration_s`` [s], ``n_samples``, ``survived`` (no termination event);
    * ``nmae/<s>`` [-], ``rmse/<s>`` and ``max_error/<s>`` [unit of s] for each tracked state,
      and ``nmae_mean`` (mean nMAE over tracked states, ``None`` if none is tracked);
    * ``nmae_dvk_mean`` [-], when pitch, bank and sideslip are all tracked (the attitude task):
      the same mean over those three with every denominator floored at 10 deg instead of this
      project's 5 deg and 2 deg, the definition of Dally & van Kampen (2022), to compare with
      their published figures like for like;
    * with a ``fault_onset`` event: ``fault_onset_s`` [s], ``recovery_time_s/<s>`` [s] per
      tracked state (band :data:`RECOVERY_BANDS` or ``bands``) and ``recovery_time_s``, the
      latest of them (``None`` if any state never recovers);
    * ``control_activity`` over all ``cmd/`` channels (see :func:`control_activity`);
    * ``saturation_time_s/<e>`` [s] for each effector in ``effector_limits``.
    """
    out: dict[str, float | int | bool | None] = {
        "duration_s": traj.duration,
        "n_samples": traj.n_samples,
        "survived": traj.survived,
    }
    states = traj.tracked_states()
    nmaes = []
    for s in states:
        err = tracking_error(traj, s)
        value = nmae(traj.channel(REF_PREFIX + s), traj.channel(s), nmae_floor(s, floors),
                     wrap=s in WRAPPED_STATES)
        nmaes.append(value)
        out[f"nmae/{s}"] = value
        out[f"rmse/{s}"] = rmse(err)
        out[f"max_error/{s}"] = max_abs_error(err)
    out["nmae_mean"] = float(np.mean(nmaes)) if nmaes else None
    if all(s in states for s in DVK_STATES):
        out["nmae_dvk_mean"] = float(np.mean([
            nmae(traj.channel(REF_PREFIX + s), traj.channel(s), DVK_FLOOR_RAD,
                 wrap=s in WRAPPED_STATES) for s in DVK_STATES]))
    onsets = traj.events_of("fault_onset")
    if onsets:
        onset = onsets[0].time_s
        out["fault_onset_s"] = onset
        rec: list[float | None] = []
        for s in states:
            rec_s = recovery_time(traj.time, tracking_error(traj, s), onset,
                                  recovery_band(s, bands))
            rec.append(rec_s)
            out[f"recovery_time_s/{s}"] = rec_s
        if rec:
            recovered = [v for v in rec if v is not None]
            out["recovery_time_s"] = max(recovered) if len(recovered) == len(rec) else None
    cmds = {e: traj.channel(CMD_PREFIX + e) for e in traj.effectors(CMD_PREFIX)}
    if cmds:
        out["control_activity"] = control_activity(cmds)
    if effector_limits:
        for name, value in saturation_times(traj, effector_limits).items():
            out[f"saturation_time_s/{name}"] = value
    return out
