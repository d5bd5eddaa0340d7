"""Linearise the trimmed JSBSim plant: numerical Jacobians of its rigid-body dynamics.

The model is the JSBSim plant itself. At the trim of :func:`~ftfc_gym.aircraft.trim.trim` each
state and each effector is perturbed in turn, JSBSim evaluates its accelerations with
integration suspended, and central finite differences give

    d(dx)/dt = A dx + B du,

with the state ``x = (u, w, q, theta, v, p, r, phi)``: body-axis velocities u, w, v (m/s), body
rates q, p, r (rad/s), pitch and bank angles theta, phi (rad); ``u`` are effector positions
(rad of surface deflection). Axes are JSBSim's **body axes** (x forward along the fuselage
reference line, y right wing, z down) -- not stability axes; the eigenvalues (the modes) do not
depend on that choice. Altitude and heading are left out: their derivatives enter only through
the density gradient and the Earth's rotation, which the modes of Etkin's small-perturbation
equations also neglect.

How JSBSim is evaluated at a state (and the alpha-dot terms):

* the state is set through JSBSim's initial-condition properties, body velocities first (so that
  the attitude and altitude set after them keep the body velocities), then ``run_ic``; the
  state read back is checked against the one asked for;
* trim status is on, so the actuators jump to their commands (no rate limit) and the engines
  keep the spool speeds of the trim: thrust is that of a fixed throttle, varying only through
  the engine tables' Mach and altitude dependence (engine dynamics are not part of the model);
* JSBSim computes alpha-dot (``FGAuxiliary``) from the body accelerations of the *previous*
  evaluation, and the aerodynamics use it (``CLadot``, ``Cmadot``). The accelerations at a state
  are therefore the fixed point of ``xdot = f(x, alphadot(xdot))``. Evaluations are repeated with
  integration suspended until the accelerations stop changing (the contraction factor is about
  ``qbar S CLadot c / (2 m V^2)``, of order 0.01, so a few passes reach 1e-12). The Jacobians are
  then those of the solved, explicit form -- Etkin's ``(m - Z_wdot) wdot = ...`` solved for
  ``wdot`` -- which is what a time-marching simulation of the plant follows (up to JSBSim's
  one-step lag of alpha-dot, negligible at 100 Hz).

The kinematic rows are exact: ``theta_dot = q cos(phi) - r sin(phi)`` and ``phi_dot = p +
tan(theta) (q sin(phi) + r cos(phi))``. After linearising, the plant is put back at the trim.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ftfc_gym._config import FromDict
from ftfc_gym.aircraft.conditions import FlightCondition
from ftfc_gym.aircraft.effectors import PAPER_SURFACES, effector
from ftfc_gym.aircraft.geometry import FT
from ftfc_gym.aircraft.plant import Plant, PlantError
from ftfc_gym.aircraft.trim import TrimResult, initialise

STATE_NAMES: tuple[str, ...] = ("u", "w", "q", "theta", "v", "p", "r", "phi")
"""Order of the states of :class:`LinearModel` (body axes; m/s, rad/s, rad)."""
LONGITUDINAL_STATES: tuple[str, ...] = STATE_NAMES[:4]
LATERAL_STATES: tuple[str, ...] = STATE_NAMES[4:]
_LONG = slice(0, 4)
_LAT = slice(4, 8)

_ACC = ("accelerations/udot-ft_sec2", "accelerations/wdot-ft_sec2",
        "accelerations/qdot-rad_sec2", "accelerations/vdot-ft_sec2",
        "accelerations/pdot-rad_sec2", "accelerations/rdot-rad_sec2")
_ACC_SCALE = np.array([FT, FT, 1.0, FT, 1.0, 1.0])
_ACC_ROWS = (0, 1, 2, 4, 5, 6)  # rows of xdot the accelerations fill (theta, phi: kinematics)
_STATE_READ = ("velocities/u-fps", "velocities/w-fps", "velocities/q-rad_sec",
               "attitude/theta-rad", "velocities/v-fps", "velocities/p-rad_sec",
               "velocities/r-rad_sec", "attitude/phi-rad")
_STATE_READ_SCALE = np.array([FT, FT, 1.0, 1.0, FT, 1.0, 1.0, 1.0])
_MAX_PASSES = 20


@dataclass(frozen=True)
class FiniteDifferenceSteps(FromDict):
    """Perturbation sizes of the central differences (project defaults).

    Attributes:
        velocity: step of u, w, v, m/s.
        rate: step of q, p, r, rad/s.
        angle: step of theta, phi, rad.
        surface: step of an effector position, rad.
    """

    velocity: float = 0.1
    rate: float = 1e-3
    angle: float = 1e-3
    surface: float = 1e-3

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, float | int) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"finite-difference step {f.name}={v!r} must be a positive "
                                 "finite number")

    def state_steps(self) -> np.ndarray:
        """Steps in :data:`STATE_NAMES` order."""
        v, r, a = self.velocity, self.rate, self.angle
        return np.array([v, v, r, a, v, r, r, a])


@dataclass(frozen=True)
class LinearModel:
    """The plant linearised about a trim, body axes, SI.

    ``d(dx)/dt = a @ dx + b @ du`` with ``dx = x - trim_state`` in :data:`STATE_NAMES` order
    (u, w, v m/s; q, p, r rad/s; theta, phi rad) and ``du`` the effector positions minus
    ``trim_inputs`` (rad) in ``input_names`` order.

    Attributes:
        condition: the trimmed flight condition.
        state_names: :data:`STATE_NAMES`.
        input_names: effectors of the columns of ``b``.
        a: state matrix, 8 x 8.
        b: input matrix, 8 x len(input_names).
        trim_state: the trim values of the states.
        trim_inputs: the trim positions of the inputs, rad.
        airspeed: true airspeed at the trim, m/s.
        alpha: trim angle of attack, rad.
    """

    condition: FlightCondition
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    a: np.ndarray
    b: np.ndarray
    trim_state: np.ndarray
    trim_inputs: np.ndarray
    airspeed: float
    alpha: float

    @property
    def a_long(self) -> np.ndarray:
        """Longitudinal state matrix, states (u, w, q, theta)."""
        return self.a[_LONG, _LONG].copy()

    @property
    def b_long(self) -> np.ndarray:
        """Longitudinal rows of ``b``."""
        return self.b[_LONG].copy()

    @property
    def a_lat(self) -> np.ndarray:
        """Lateral-directional state matrix, states (v, p, r, phi)."""
        return self.a[_LAT, _LAT].copy()

    @property
    def b_lat(self) -> np.ndarray:
        """Lateral-directional rows of ``b``."""
        return self.b[_LAT].copy()

    def coupling(self) -> float:
        """Largest longitudinal-lateral coupling term of ``a``, relative to the largest entry.

        Each entry of the off-diagonal blocks is scaled to consistent units (velocities by the
        airspeed) before the ratio is taken; a symmetric trim gives a value near zero.
        """
        scale = np.array([self.airspeed, self.airspeed, 1.0, 1.0, self.airspeed, 1.0, 1.0,
                          1.0])
        a = self.a * scale[None, :] / scale[:, None]
        off = max(np.max(np.abs(a[_LONG, _LAT])), np.max(np.abs(a[_LAT, _LONG])))
        return float(off / np.max(np.abs(a)))

    def input_index(self, name: str) -> int:
        """Column of ``b`` of effector ``name``."""
        try:
            return self.input_names.index(name)
        except ValueError:
            raise KeyError(f"effector {name!r} is not an input of this model; inputs: "
                           f"{', '.join(self.input_names)}") from None


class StateEvaluator:
    """Evaluates the plant's state derivative at arbitrary states near a trim.

    Args:
        plant: the plant (it is re-initialised at the trim first).
        trim_result: the trim of ``plant``.

    :meth:`derivative` leaves the plant at the state it was asked for; :meth:`restore` puts it
    back at the trim.
    """

    def __init__(self, plant: Plant, trim_result: TrimResult):
        self.plant = plant
        self.trim = trim_result
        self.restore()
        fdm = plant.fdm
        self.altitude_ft = float(fdm["position/h-sl-ft"])
        self.x0 = self.read_state()
        self.positions0 = np.array(trim_result.positions, dtype=float)
        self.airspeed = float(fdm["velocities/vt-fps"]) * FT

    def restore(self) -> None:
        """Initialise the plant at the trim (engines at their steady state there)."""
        t = self.trim
        initialise(self.plant, t.condition, t.alpha, t.beta, t.phi, t.positions)

    def read_state(self) -> np.ndarray:
        """Current state in :data:`STATE_NAMES` order, SI."""
        fdm = self.plant.fdm
        return np.array([fdm[k] for k in _STATE_READ]) * _STATE_READ_SCALE

    def set_state(self, x: np.ndarray, positions: np.ndarray) -> None:
        """Put the plant at state ``x`` with effectors at ``positions`` (no time advance)."""
        fdm = self.plant.fdm
        u, w, q, theta, v, p, r, phi = (float(s) for s in x)
        fdm["ic/u-fps"] = u / FT
        fdm["ic/v-fps"] = v / FT
        fdm["ic/w-fps"] = w / FT
        fdm["ic/phi-rad"] = phi
        fdm["ic/theta-rad"] = theta
        fdm["ic/psi-true-rad"] = 0.0
        fdm["ic/h-sl-ft"] = self.altitude_ft
        fdm["ic/p-rad_sec"] = p
        fdm["ic/q-rad_sec"] = q
        fdm["ic/r-rad_sec"] = r
        self.plant.set_commands(positions)
        fdm.set_trim_status(True)
        try:
            fdm.run_ic()
        finally:
            fdm.set_trim_status(False)
        got = self.read_state()
        tol = np.array([1e-6, 1e-6, 1e-9, 1e-9, 1e-6, 1e-9, 1e-9, 1e-9])
        if np.any(np.abs(got - x) > tol):
            bad = [n for n, g, e, t in zip(STATE_NAMES, got, x, tol, strict=True)
                   if abs(g - e) > t]
            raise PlantError(f"JSBSim did not accept the state asked for: {bad} differ "
                             f"(asked {x.tolist()}, got {got.tolist()})")

    def accelerations(self) -> np.ndarray:
        """(udot, wdot, qdot, vdot, pdot, rdot) at the current state, alpha-dot consistent.

        Units m/s^2 and rad/s^2, body axes. JSBSim's lagged alpha-dot is iterated to its fixed
        point with integration suspended; raises :class:`PlantError` if it does not settle.
        """
        fdm = self.plant.fdm
        fdm.set_trim_status(True)
        fdm.suspend_integration()
        try:
            prev = np.array([fdm[k] for k in _ACC])
            for _ in range(_MAX_PASSES):
                fdm.run()
                acc = np.array([fdm[k] for k in _ACC])
                if np.all(np.abs(acc - prev) <= 1e-12 + 1e-10 * np.abs(acc)):
                    return acc * _ACC_SCALE
                prev = acc
        finally:
            fdm.resume_integration()
            fdm.set_trim_status(False)
        raise PlantError(f"JSBSim's alpha-dot did not settle in {_MAX_PASSES} evaluations "
                         f"at state {self.read_state().tolist()}")

    def derivative(self, x: np.ndarray, positions: np.ndarray | None = None) -> np.ndarray:
        """State derivative at ``x`` (and effector ``positions``; trim if ``None``), SI."""
        pos = self.positions0 if positions is None else np.asarray(positions, dtype=float)
        self.set_state(np.asarray(x, dtype=float), pos)
        xdot = np.empty(len(STATE_NAMES))
        xdot[list(_ACC_ROWS)] = self.accelerations()
        _, _, q, theta, _, p, r, phi = x
        xdot[3] = q * math.cos(phi) - r * math.sin(phi)
        xdot[7] = p + math.tan(theta) * (q * math.sin(phi) + r * math.cos(phi))
        return xdot


def linearise(plant: Plant, trim_result: TrimResult,
              effectors: Sequence[str] = PAPER_SURFACES,
              steps: FiniteDifferenceSteps | None = None) -> LinearModel:
    """Linearise ``plant`` about ``trim_result`` by central differences on JSBSim.

    Args:
        plant: the plant that was trimmed.
        trim_result: its trim (:func:`~ftfc_gym.aircraft.trim.trim`).
        effectors: effector names of the columns of ``B`` (the 11 surfaces of Joosten et al.
            by default); an effector at a travel limit is differenced one-sidedly inward.
        steps: perturbation sizes (:class:`FiniteDifferenceSteps` defaults if ``None``).

    Returns:
        The :class:`LinearModel` (body axes, SI). The plant is left initialised at the trim.
    """
    steps = steps or FiniteDifferenceSteps()
    effs = [effector(n) for n in effectors]
    ev = StateEvaluator(plant, trim_result)
    try:
        x0, pos0 = ev.x0, ev.positions0
        n = len(STATE_NAMES)
        a = np.empty((n, n))
        for j, h in enumerate(steps.state_steps()):
            dx = np.zeros(n)
            dx[j] = h
            a[:, j] = (ev.derivative(x0 + dx) - ev.derivative(x0 - dx)) / (2.0 * h)
        b = np.empty((n, len(effs)))
        for j, e in enumerate(effs):
            h = steps.surface
            p0 = pos0[e.index]
            hi = min(p0 + h, e.max_value)
            lo = max(p0 - h, e.min_value)
            if hi - lo <= 0.0:
                raise ValueError(f"effector {e.name!r} has no travel to perturb")
            pp, pm = pos0.copy(), pos0.copy()
            pp[e.index], pm[e.index] = hi, lo
            b[:, j] = (ev.derivative(x0, pp) - ev.derivative(x0, pm)) / (hi - lo)
    finally:
        ev.restore()
    for arr in (a, b, x0):
        arr.flags.writeable = False
    trim_inputs = pos0[[e.index for e in effs]]
    trim_inputs.flags.writeable = False
    return LinearModel(
        condition=trim_result.condition, state_names=STATE_NAMES,
        input_names=tuple(e.name for e in effs), a=a, b=b, trim_state=x0,
        trim_inputs=trim_inputs, airspeed=ev.airspeed, alpha=float(trim_result.alpha),
    )


__all__ = ["STATE_NAMES", "LONGITUDINAL_STATES", "LATERAL_STATES", "FiniteDifferenceSteps",
           "LinearModel", "StateEvaluator", "linearise"]
