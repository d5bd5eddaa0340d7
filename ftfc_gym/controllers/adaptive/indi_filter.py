"""INDI's filter: the second-order low-pass filter it measures angular acceleration with
(:class:`SecondOrderFilter`). The actuator model it commands lagged surfaces through is
:class:`~ftfc_gym.controllers.actuator_compensation.ActuatorCompensation`.

Per channel the filter is ``H(s) = wn² / (s² + 2 zeta wn s + wn²)`` in state-space form,
state ``(y, y_dot)``: ``y`` is the low-passed signal, ``y_dot`` its time derivative, i.e. the
input passed through ``s H(s)``. Feeding the measured body rates gives the filtered angular
acceleration ``y_dot``; feeding the measured surface positions through the same ``H`` gives
positions with exactly the same lag, which is what synchronises the two in the incremental
law (Sieberling, Chu & Mulder, "Robust flight control using incremental nonlinear dynamic
inversion and angular acceleration prediction", J. Guidance, Control, and Dynamics 33(6),
2010).

The filter is discretised with the trapezoidal rule (Tustin, no pre-warping) at the control
step: ``(I - T/2 A) z+ = (I + T/2 A) z + T/2 B (u + u+)``. The discrete response is
``H((2/T) (z - 1)/(z + 1))``: below a tenth of the sample rate it is the continuous one to a
few tenths of a percent, and ``y`` is the trapezoidal integral of ``y_dot``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SecondOrderFilter"]


class SecondOrderFilter:
    """A bank of identical second-order low-pass filters with derivative output.

    Args:
        natural_frequency_rad_s: ``wn``, rad/s (> 0, below the Nyquist frequency ``pi / dt``).
        damping: ``zeta`` (> 0).
        dt: sample time, s (> 0).
        size: number of channels (>= 1).
    """

    def __init__(self, natural_frequency_rad_s: float, damping: float, dt: float,
                 size: int) -> None:
        wn, zeta, dt = float(natural_frequency_rad_s), float(damping), float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive sample time in s, got {dt!r}")
        if not (math.isfinite(wn) and 0.0 < wn < math.pi / dt):
            raise ValueError(f"natural_frequency_rad_s must be in (0, {math.pi / dt:.6g}) "
                             f"rad/s (below the Nyquist frequency at dt = {dt} s), got {wn!r}")
        if not (math.isfinite(zeta) and zeta > 0.0):
            raise ValueError(f"damping must be > 0, got {zeta!r}")
        if int(size) < 1:
            raise ValueError(f"size must be >= 1 channel, got {size!r}")
        self.natural_frequency_rad_s = wn
        self.damping = zeta
        self.dt = dt
        self.size = int(size)
        a = np.array([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]])
        b = np.array([0.0, wn * wn])
        lhs = np.eye(2) - 0.5 * dt * a
        self._phi = np.linalg.solve(lhs, np.eye(2) + 0.5 * dt * a)
        self._gam = np.linalg.solve(lhs, 0.5 * dt * b)
        self._y = np.zeros(self.size)
        self._yd = np.zeros(self.size)
        self._u = np.zeros(self.size)
        self._started = False

    @property
    def value(self) -> np.ndarray:
        """The low-passed signal ``y`` (size,), the input's unit (a copy)."""
        return self._y.copy()

    @property
    def derivative(self) -> np.ndarray:
        """Its time derivative ``y_dot`` (size,), the input's unit per s (a copy)."""
        return self._yd.copy()

    def reset(self, u0: np.ndarray | None = None) -> None:
        """Start at rest on ``u0`` (``y = u0``, ``y_dot = 0``); ``None``: at the next input."""
        self._started = False
        if u0 is not None:
            self._start(u0)

    def _start(self, u0: np.ndarray) -> None:
        u = self._check(u0)
        self._y[:] = u
        self._yd[:] = 0.0
        self._u[:] = u
        self._started = True

    def _check(self, u: np.ndarray) -> np.ndarray:
        arr = np.asarray(u, dtype=float).reshape(-1)
        if arr.shape != (self.size,):
            raise ValueError(f"the filter has {self.size} channels, got an input of shape "
                             f"{np.shape(u)}")
        return arr

    def __call__(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance one sample with input ``u`` (size,); returns ``(y, y_dot)`` (copies).

        The first input after :meth:`reset` (without ``u0``) starts the filter at rest on it."""
        if not self._started:
            self._start(u)
            return self.value, self.derivative
        u = self._check(u)
        (p11, p12), (p21, p22) = self._phi.tolist()
        g1, g2 = self._gam.tolist()
        s = self._u + u
        y, yd = self._y, self._yd
        y_new = p11 * y + p12 * yd + g1 * s
        yd_new = p21 * y + p22 * yd + g2 * s
        self._y[:] = y_new
        self._yd[:] = yd_new
        self._u[:] = u
        return self.value, self.derivative

    def frequency_response(self, omega_rad_s: float) -> tuple[complex, complex]:
        """The continuous-time responses ``(H(j w), j w H(j w))`` at ``w`` rad/s, which the
        discrete filter follows well below the Nyquist frequency."""
        s = 1j * float(omega_rad_s)
        wn, zeta = self.natural_frequency_rad_s, self.damping
        h = wn * wn / (s * s + 2.0 * zeta * wn * s + wn * wn)
        return complex(h), complex(s * h)
