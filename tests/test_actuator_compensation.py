"""The lead on first-order actuator lags shared by the rate loops (``indi``, ``ndi-pinv``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftfc_gym.aircraft.effectors import LAG_SHORTEST_S
from ftfc_gym.controllers.actuator_compensation import COMPENSATED_LAG_S, ActuatorCompensation

DT = 0.02


def lag(u: np.ndarray, command: np.ndarray, tau: np.ndarray, dt: float, n: int = 40):
    """A first-order lag ``1 / (tau s + 1)`` from ``u`` under ``command`` held for ``dt``,
    integrated in ``n`` substeps: (position after dt, largest rate on the way)."""
    h, top = dt / n, np.zeros_like(u)
    for _ in range(n):
        rate = (command - u) / tau
        top = np.maximum(top, np.abs(rate))
        u = u + h * rate
    return u, top


def test_actuator_compensation_puts_a_lagged_surface_at_the_target_one_sample_later():
    tau = np.array([0.15, 0.30, 0.15])
    act = ActuatorCompensation(tau, DT)
    u_m = np.array([0.01, -0.02, 0.0])
    target = u_m + np.array([0.004, -0.003, 0.0])
    reached, _ = lag(u_m, act.command(target, u_m), tau, DT, n=4000)
    assert reached == pytest.approx(target, abs=1e-7)
    assert act.targets(act.command(target, u_m), u_m) == pytest.approx(target, abs=1e-15)
    assert act.fraction == pytest.approx(1.0 - np.exp(-DT / tau))


def test_a_compensated_lag_moves_the_surface_as_the_faster_lag_would():
    tau = np.array([0.15, 0.30, 0.04])  # the last is already faster than tau_c
    act = ActuatorCompensation(tau, DT, compensated_lag_s=0.05)
    u_m = np.array([0.01, -0.02, 0.0])
    target = u_m + np.array([0.004, -0.003, 0.002])
    reached, _ = lag(u_m, act.command(target, u_m), tau, DT, n=4000)
    a_c = 1.0 - math.exp(-DT / 0.05)
    expected = u_m + np.array([a_c, a_c, 1.0 - math.exp(-DT / 0.04)]) * (target - u_m)
    assert reached == pytest.approx(expected, abs=1e-7)
    assert act.gain[:2] == pytest.approx(a_c / act.fraction[:2]) and act.gain[2] == 1.0
    assert act.gain[0] == pytest.approx(2.6, abs=0.05)
    command = act.command(target, u_m)
    assert act.targets(command, u_m) == pytest.approx(target, abs=1e-15)


@pytest.mark.parametrize("tau_c", [COMPENSATED_LAG_S, 0.0])
def test_the_lead_never_drives_the_shortest_lag_of_the_bracket_past_its_target(tau_c):
    """Uncapped, the lead on the nominal 0.15 s and 0.30 s lags would drive a surface whose lag
    is the bracket's 0.0495 s past its target (the default's 5.1 on the rudders by 1.7 times
    the step, the one-step inverse's 8 by 2.7 times)."""
    nominal = np.array([0.15, 0.30])
    u_m, target = np.zeros(2), np.array([0.01, 0.01])
    uncapped = ActuatorCompensation(nominal, DT, tau_c)
    assert np.any(u_m + -np.expm1(-DT / LAG_SHORTEST_S) * uncapped.command(target, u_m)
                  > 1.5 * target)
    shortest = np.full(2, LAG_SHORTEST_S)
    act = ActuatorCompensation(nominal, DT, tau_c, shortest)
    covered = -np.expm1(-DT / shortest)  # the exact step of the shortest lag
    reached = u_m + covered * (act.command(target, u_m) - u_m)
    assert bool(np.any(reached > target * (1.0 + 1e-12))) is False, reached
    assert np.all(reached > 0.0)
    if tau_c == 0.0:
        assert act.gain == pytest.approx(1.0 / covered)  # capped from the one-step inverse


def test_actuator_command_box_keeps_the_lag_inside_its_rate_limit_and_travel():
    tau = np.array([0.15, 0.30])
    act = ActuatorCompensation(tau, DT)
    rate = np.array([0.6, 0.9])  # rad/s
    lower, upper = np.array([-0.4, -0.4]), np.array([0.4, 0.02])
    u_m = np.array([0.0, 0.0])
    lo, hi = act.command_box(lower, upper, rate, rate, u_m)
    assert hi == pytest.approx([0.6 * 0.15, 0.02])  # rate * tau, then the travel
    assert lo == pytest.approx([-0.6 * 0.15, -0.9 * 0.30])
    for command in (lo, hi):
        _, top = lag(u_m, command, tau, DT)
        assert np.all(top <= rate * (1.0 + 1e-12))
    # a surface beyond its travel by more than the reach is sent back as fast as it may go
    lo, hi = act.command_box(lower, upper, rate, rate, np.array([0.0, 0.5]))
    assert lo[1] == hi[1] == pytest.approx(0.5 - 0.9 * 0.30)


def test_actuator_compensation_without_a_lag_is_the_identity_with_the_rate_box_of_a_sample():
    act = ActuatorCompensation((0.0, 0.0), DT)
    assert not act.active and act.fraction.tolist() == [1.0, 1.0]
    u_m, target = np.array([0.1, -0.1]), np.array([0.12, -0.13])
    assert act.command(target, u_m) == pytest.approx(target, abs=1e-15)
    lo, hi = act.command_box(np.full(2, -1.0), np.full(2, 1.0), np.ones(2), np.ones(2), u_m)
    assert hi - u_m == pytest.approx([DT, DT]) and u_m - lo == pytest.approx([DT, DT])


@pytest.mark.parametrize(("lags", "dt", "match"), [
    ((0.15, -0.1), DT, "lags_s"), ((0.15, math.nan), DT, "lags_s"), ((0.15,), 0.0, "dt"),
    ((0.15,), DT, "compensated_lag_s")])
def test_actuator_compensation_rejects_bad_settings_naming_them(lags, dt, match):
    with pytest.raises(ValueError, match=match):
        ActuatorCompensation(lags, dt, -0.01 if match == "compensated_lag_s" else 0.0)


@pytest.mark.parametrize("shortest", [(0.05,), (0.05, 0.2), (0.0, 0.1), (0.05, math.nan)])
def test_actuator_compensation_rejects_shortest_lags_outside_the_nominal_ones(shortest):
    with pytest.raises(ValueError, match="shortest_lags_s"):
        ActuatorCompensation((0.15, 0.15), DT, 0.05, shortest)
