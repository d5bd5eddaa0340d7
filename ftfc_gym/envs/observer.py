"""Observation assembly: the head of true values, sensor errors, clipping and the FDI key.

Each step the env hands :meth:`Observer.publish` the *head*: the values of every observation
key except ``fdi``, in layout order, as Python floats (the same row the recorder keeps). The
observer copies it into a float64 work vector, adds sensor noise and bias (then recomputes the
measured errors), clips it to the bounds, refreshes the ``fdi`` tail when the report changed
(:func:`~ftfc_gym.envs.fdi_codec.encode_fdi`) and returns float32 arrays per key.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence

import numpy as np

from ftfc_gym.aircraft.fdi_report import FdiReport
from ftfc_gym.envs.disturbances import SensorNoise
from ftfc_gym.envs.fdi_codec import encode_fdi
from ftfc_gym.envs.layout import STATE_CHANNELS, ObservationLayout

__all__ = ["Observer"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_N_STATE = len(STATE_CHANNELS)
_I = {n: i for i, n in enumerate(STATE_CHANNELS)}
_count_nonzero = np.count_nonzero


class Observer:
    """Builds observations of one layout (buffers preallocated once).

    Args:
        layout: the env's observation layout.
        tracked: the tracked state channels (the order of references and errors).
        copy: return fresh arrays every step (``False`` reuses one set of arrays).
    """

    def __init__(self, layout: ObservationLayout, tracked: Sequence[str], copy: bool) -> None:
        self.copy = copy
        slices: dict[str, slice] = {}
        j = 0
        for key, ch in layout.keys.items():
            slices[key] = slice(j, j + len(ch))
            j += len(ch)
        self.head_len = h = slices["fdi"].start if "fdi" in slices else j
        self.head_names = [c for key in layout.keys if key != "fdi" for c in layout.keys[key]]
        self._tmp = np.zeros(j)
        self._tmp_head = self._tmp[:h]
        self._outside = np.zeros(2 * h, dtype=bool)  # below the low bounds, above the high
        self._below, self._above = self._outside[:h], self._outside[h:]
        self._buf = np.zeros(j, dtype=np.float32)
        lo = np.concatenate([layout.low[k] for k in layout.keys])
        hi = np.concatenate([layout.high[k] for k in layout.keys])
        self._lo_head, self._hi_head = lo[:h].copy(), hi[:h].copy()
        self._lo_fdi, self._hi_fdi = lo[h:].copy(), hi[h:].copy()
        self._keys = tuple(layout.keys)
        self._getter = operator.itemgetter(*slices.values())
        self._views = {k: self._buf[sl] for k, sl in slices.items()}
        self._err_slices = [slices[k] for k in ("err_rates", "err_attitude") if k in slices]
        self._tracked_arr = np.array([_I[c] for c in tracked])
        self._wrap_idx = [i for i, c in enumerate(tracked) if c in ("phi", "psi")]
        self._noise_std: np.ndarray | None = None
        self._bias: np.ndarray | None = None

    def start_episode(self, sensor_noise: SensorNoise, rng: np.random.Generator) -> None:
        """Use ``sensor_noise`` this episode, drawing its bias from ``rng`` (``state`` order,
        SI; nothing when it is off)."""
        if sensor_noise.enabled and sensor_noise.scale > 0.0:
            noise_std, bias_std = sensor_noise.std_arrays()
            self._noise_std = noise_std
            self._bias = rng.standard_normal(_N_STATE) * bias_std
        else:
            self._noise_std = self._bias = None

    def publish(self, head: Sequence[float], ref_values: Sequence[float], rng: np.random.Generator,
                fdi_report: FdiReport | None) -> dict[str, np.ndarray]:
        """The observation of ``head`` (see the module docstring); ``fdi_report``: the report
        to encode now (``None``: keep the ``fdi`` key as it is)."""
        th = self._tmp_head
        th[:] = head
        if self._noise_std is not None:
            self._add_sensor_errors(th, ref_values, rng)
        # clipping by comparison masks, not np.maximum/np.minimum (docs/benchmarks.md: the
        # SIMD max/min kernels slow the later JSBSim steps down)
        below, above = self._below, self._above
        np.less(th, self._lo_head, out=below)
        np.greater(th, self._hi_head, out=above)
        # outside the bounds: a departed aircraft, or sensor noise on a channel at its limit
        # (the flaps' mean position at 0 rad reads below 0 on about half the samples)
        if _count_nonzero(self._outside):
            np.copyto(th, self._lo_head, where=below)
            np.copyto(th, self._hi_head, where=above)
        if fdi_report is not None:
            np.clip(encode_fdi(fdi_report), self._lo_fdi, self._hi_fdi,
                    out=self._tmp[self.head_len:])
        if self.copy:
            return dict(zip(self._keys, self._getter(self._tmp.astype(np.float32)),
                            strict=False))
        self._buf[:] = self._tmp
        return self._views

    def _add_sensor_errors(self, head: np.ndarray, ref_values: Sequence[float],
                           rng: np.random.Generator) -> None:
        """Turn the true head into measurements: bias and white noise on the state, the
        errors recomputed from the measured state."""
        m = head[:_N_STATE]
        m += self._bias
        m += rng.standard_normal(_N_STATE) * self._noise_std
        err = np.subtract(ref_values, m[self._tracked_arr])
        if self._wrap_idx:
            w = self._wrap_idx
            err[w] = (err[w] + _PI) % _TWO_PI - _PI
        j = 0
        for sl in self._err_slices:
            n = sl.stop - sl.start
            head[sl] = err[j:j + n]
            j += n
