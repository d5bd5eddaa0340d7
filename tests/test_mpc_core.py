"""Closed-loop behaviour of the NDI + MPC core on the synthetic 747-like rate model."""

from __future__ import annotations

import numpy as np
import pytest

from ftfc_gym.aircraft.effectors import resolve_effector_set
from ftfc_gym.bench.synthetic_rate_model import synthetic_747_rate_model
from ftfc_gym.controllers.effector_limits import EffectorLimits
from ftfc_gym.controllers.ndi_mpc.config import NdiMpcConfig
from ftfc_gym.controllers.ndi_mpc.core import NdiMpcCore
from ftfc_gym.controllers.rate_loop.model import finite_difference_jacobian, rate_model_jacobian

DT = 0.02
STEP = np.array([0.05, 0.03, 0.01])  # rad/s


@pytest.fixture(scope="module")
def limits():
    return EffectorLimits.from_effectors(resolve_effector_set("paper"))


def _core(limits, **cfg):
    model = synthetic_747_rate_model()
    _, g = model.evaluate(np.zeros(3))
    return NdiMpcCore(NdiMpcConfig(**{"horizon": 5, **cfg}), 11, g, limits)


def _fly(core, limits, n_steps=150, ref=STEP, plant=None, fault=None, check=True):
    """Closed loop with Euler integration; returns rates (n, 3), commands (n, 11), diags."""
    model = synthetic_747_rate_model()
    plant = plant or model
    x, u = np.zeros(3), np.zeros(11)
    xs, us, diags = [], [], []
    lim = limits
    for k in range(n_steps):
        if fault is not None and k == fault[0]:
            lim, plant = fault[1](u, lim, plant)
        u_cmd, d = core.step(model, x, ref, u, lim)
        if check:
            assert np.all(u_cmd >= lim.lower - 1e-12) and np.all(u_cmd <= lim.upper + 1e-12)
            assert np.all(u_cmd - u <= lim.rate_incr * DT + 1e-12)
            assert np.all(u - u_cmd <= lim.rate_decr * DT + 1e-12)
            assert d.bound_violation <= 1e-12
        u = u_cmd
        x = plant.step(x, u, DT, substeps=1)
        xs.append(x)
        us.append(u)
        diags.append(d)
    return np.array(xs), np.array(us), diags


@pytest.mark.parametrize("approximation", ["frozen", "previous", "reference_model", "jacobian"])
def test_each_approximation_tracks_a_step(limits, approximation):
    core = _core(limits, approximation=approximation)
    xs, _, diags = _fly(core, limits)
    assert np.allclose(xs[-1], STEP, atol=0.03 * np.max(STEP))
    assert all(d.fallback == "none" for d in diags)
    for d in diags:
        if d.moment_attained:
            assert d.moment_residual < 1e-4
    assert sum(d.moment_attained for d in diags) >= 0.95 * len(diags)


def test_moment_matches_predicted_rate(limits):
    """With the exact one-step Euler plant the measured rate is the MPC's ν_0 (NDI exact)."""
    core = _core(limits)
    model = synthetic_747_rate_model()
    x, u = np.zeros(3), np.zeros(11)
    for _ in range(60):
        u, d = core.step(model, x, STEP, u, limits)
        _, nu = core.plan
        f, g = model.evaluate(x)
        x = x + DT * (f + g @ u)
        if d.moment_attained:
            assert np.max(np.abs((x - nu[0]) / DT)) < 1e-4


def _jam_and_derate(u, lim, plant):
    lim = lim.with_fdi(lock={4: float(u[4]), 5: float(u[5])}, effectiveness={9: 0.5})
    eff = np.ones(11)
    eff[9] = 0.5
    return lim, plant.with_effectiveness(eff)


def test_locked_surfaces_stay_at_lock_position(limits):
    core = _core(limits, horizon=10)
    ref = np.array([0.0, 0.04, 0.0])
    xs, us, diags = _fly(core, limits, n_steps=200, ref=ref, fault=(40, _jam_and_derate))
    locked = us[40:, [4, 5]]
    assert np.all(locked == us[39, [4, 5]])
    assert abs(xs[-1, 1] - ref[1]) < 0.03 * ref[1]


def test_zero_effectiveness_surface_not_relied_on(limits):
    def kill_aileron(u, lim, plant):
        eff = np.ones(11)
        eff[0] = 0.0
        return lim.with_fdi(effectiveness={0: 0.0}), plant.with_effectiveness(eff)

    core = _core(limits)
    ref = np.array([0.06, 0.0, 0.0])
    xs, us, diags = _fly(core, limits, n_steps=220, ref=ref, fault=(30, kill_aileron))
    dead = np.abs(us[30:, 0])
    assert np.all(np.diff(dead) <= 1e-12)  # only ever moves back towards neutral
    assert abs(xs[-1, 0] - ref[0]) < 0.03 * ref[0]  # the other ailerons do the work


def test_unavailable_surface_pinned_at_measured_position(limits):
    core = _core(limits)
    lim = limits.with_fdi(unavailable=[2])
    model = synthetic_747_rate_model()
    u_prev = np.zeros(11)
    u_prev[2] = 0.05
    u_cmd, _ = core.step(model, np.zeros(3), STEP, u_prev, lim)
    assert u_cmd[2] == 0.05


def test_failed_solve_falls_back_to_pseudo_inverse(limits):
    core = _core(limits, max_iter=1)
    xs, _, diags = _fly(core, limits, n_steps=100)
    assert all(d.fallback == "pseudo_inverse" for d in diags)
    assert all(d.status != "solved" for d in diags)
    assert np.allclose(xs[-1], STEP, atol=0.1 * np.max(STEP))  # still flies


def test_infeasible_solve_uses_shifted_plan(limits):
    core = _core(limits)
    model = synthetic_747_rate_model()
    x, u = np.zeros(3), np.zeros(11)
    for _ in range(5):
        u, d = core.step(model, x, STEP, u, limits)
        x = model.step(x, u, DT)
    assert d.fallback == "none"
    # the measured elevator is far outside its travel: the horizon cannot bring it back
    u_bad = u.copy()
    u_bad[4] = limits.upper[4] + 0.1
    u_cmd, d = core.step(model, x, STEP, u_bad, limits)
    assert d.fallback == "shifted_plan"
    assert d.status != "solved"
    assert u_cmd[4] == pytest.approx(u_bad[4] - limits.rate_decr[4] * DT)
    others = np.arange(11) != 4
    assert np.all(u_cmd[others] <= limits.upper[others])
    assert np.all(u_cmd[others] >= limits.lower[others])


def test_two_stage_matches_merged(limits):
    ref = np.array([0.04, 0.02, 0.01])
    xs_m, _, _ = _fly(_core(limits, formulation="merged"), limits, n_steps=120, ref=ref)
    xs_t, _, diags = _fly(_core(limits, formulation="two_stage"), limits, n_steps=120, ref=ref)
    assert np.max(np.abs(xs_m - xs_t)) < 0.05 * np.max(np.abs(ref))
    assert any(d.iterations > 0 for d in diags)


def test_reset_and_reference_shapes(limits):
    core = _core(limits)
    model = synthetic_747_rate_model()
    horizon_ref = np.tile(STEP, (5, 1))
    u1, _ = core.step(model, np.zeros(3), horizon_ref, np.zeros(11), limits)
    core.reset()
    assert core.plan is None
    u2, _ = core.step(model, np.zeros(3), STEP, np.zeros(11), limits)
    assert np.allclose(u1, u2, atol=1e-12)  # reset makes episodes reproducible
    with pytest.raises(ValueError, match="pqr_ref_horizon"):
        core.step(model, np.zeros(3), np.zeros((4, 3)), np.zeros(11), limits)
    with pytest.raises(ValueError, match="surfaces"):
        core.step(model, np.zeros(3), STEP, np.zeros(10), limits)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"horizon": 0}, "horizon"),
        ({"approximation": "exact"}, "frozen, previous, reference_model, jacobian"),
        ({"formulation": "stacked"}, "merged, two_stage"),
        ({"q_weight": (1.0, -1.0, 1.0)}, "positive definite"),
        ({"q_weight": ((1.0, 2.0, 0.0), (2.0, 1.0, 0.0), (0.0, 0.0, 1.0))}, "positive definite"),
        ({"qu_weight": 0.0}, "qu_weight"),
        ({"ru_weight": -1.0}, "ru_weight"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"max_iter": 0}, "max_iter"),
        ({"reference_time_constants": (0.5, 0.5)}, "reference_time_constants"),
    ],
)
def test_config_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        NdiMpcConfig(**kwargs)


def test_config_from_dict(limits):
    cfg = NdiMpcConfig.from_dict({"horizon": 3, "q_weight": [2.0, 2.0, 1.0]})
    assert cfg.horizon == 3 and cfg.q_weight == (2.0, 2.0, 1.0)
    assert NdiMpcConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="valid keys: \\['horizon'"):
        NdiMpcConfig.from_dict({"horizon": 3, "horizn": 4})
    with pytest.raises(ValueError, match="effector set has 11"):
        _core(limits, qu_weight=(1e-4, 1e-4))


class _LinearModel:
    def __init__(self):
        self.a = np.array([[-1.0, 0.2, 0.0], [0.0, -0.5, 0.1], [0.3, 0.0, -0.2]])
        self.b = np.array([[1.0, 0.0], [0.0, -1.0], [0.0, 0.5]])

    def evaluate(self, pqr):
        return self.a @ pqr, self.b * (1.0 + pqr[0])


def test_finite_difference_jacobian():
    model = _LinearModel()
    u = np.array([0.1, -0.2])
    jac = finite_difference_jacobian(model, np.array([0.1, 0.0, 0.0]), u)
    expected = model.a.copy()
    expected[:, 0] += model.b @ u
    assert np.allclose(jac, expected, atol=1e-8)
    assert np.allclose(rate_model_jacobian(model, np.zeros(3), u), jac, atol=1e-8)


def test_factorisation_reuse_matches_full_update(limits):
    """Keeping the KKT factorisation (g error carried in the rhs) flies like refactoring."""
    ref = np.array([0.05, 0.03, 0.01])
    xs_full, us_full, d_full = _fly(_core(limits, horizon=10, matrix_reuse_tol=0.0), limits,
                                    n_steps=120, ref=ref, fault=(60, _jam_and_derate))
    xs_re, us_re, d_re = _fly(_core(limits, horizon=10), limits, n_steps=120, ref=ref,
                              fault=(60, _jam_and_derate))
    assert sum(d.refactorisations == 0 for d in d_re) > 0.5 * len(d_re)
    assert all(d.refactorisations >= 1 for d in d_full[1:])
    assert np.max(np.abs(xs_full - xs_re)) < 1e-3 * np.max(ref)
    # with the default tracking weight the first (cold) solve of the N = 10 problem stops at
    # the iteration cap and falls back to N = 1; both variants must do the same
    assert [d.fallback for d in d_re] == [d.fallback for d in d_full]
    for d in d_re:
        assert d.fallback == "none" or d is d_re[1]
        if d.moment_attained:
            assert d.moment_residual < 1e-4
    assert [k for k, d in enumerate(d_re) if d.limits_changed] == [60]


def test_short_horizon_fallback_after_limits_change(limits):
    """An infeasible solve right after the limits changed has no valid plan: re-plan N = 1."""
    core = _core(limits)
    model = synthetic_747_rate_model()
    x, u = np.zeros(3), np.zeros(11)
    for _ in range(5):
        u, d = core.step(model, x, STEP, u, limits)
        x = model.step(x, u, DT)
    derated = limits.with_fdi(effectiveness={9: 0.5})
    u_bad = u.copy()
    u_bad[4] = limits.upper[4] + 0.1  # the horizon cannot bring it back: infeasible
    u_cmd, d = core.step(model, x, STEP, u_bad, derated)
    assert d.limits_changed
    assert d.status != "solved"
    assert d.fallback == "short_horizon"
    assert u_cmd[4] == pytest.approx(u_bad[4] - limits.rate_decr[4] * DT)
    assert d.bound_violation <= 1e-12
    assert np.all(u_cmd - u_bad <= limits.rate_incr * DT + 1e-12)
    assert np.all(u_bad - u_cmd <= limits.rate_decr * DT + 1e-12)
    _, d_next = core.step(model, x, STEP, u_cmd, derated)
    assert not d_next.limits_changed


def test_new_config_fields_validated():
    with pytest.raises(ValueError, match="matrix_reuse_tol"):
        NdiMpcConfig(matrix_reuse_tol=-1e-3)
    with pytest.raises(ValueError, match="osqp_scaling"):
        NdiMpcConfig(osqp_scaling=-1)
    assert NdiMpcConfig(osqp_scaling=10).osqp_settings.scaling == 10
    with pytest.raises(Exception, match="osqp_check_dualgap"):
        NdiMpcConfig(osqp_check_dualgap="no")  # type: ignore[arg-type]


def test_the_duality_gap_test_reaches_osqp_off_by_default_and_on_when_asked():
    from ftfc_gym.controllers.solvers.qp import FixedPatternQP, OsqpSettings, SparsePattern

    assert NdiMpcConfig().osqp_settings.check_dualgap is False
    assert NdiMpcConfig(osqp_check_dualgap=True).osqp_settings.check_dualgap is True
    pattern = SparsePattern((2, 2), np.array([0, 1]), np.array([0, 1]))
    for flag in (False, True):
        qp = FixedPatternQP(pattern, np.ones(2), np.zeros(2), pattern, np.ones(2),
                            -np.ones(2), np.ones(2), OsqpSettings(check_dualgap=flag))
        assert bool(qp._solver.settings.check_dualgap) is flag


def test_time_limit_zero_disables_the_limit():
    """Regression: OSQP 1.x rejects time_limit=0, which the config documents as 'disabled'."""
    from ftfc_gym.controllers.solvers.qp import OSQP_NO_TIME_LIMIT, OsqpSettings

    assert OsqpSettings(time_limit=0.0).as_kwargs()["time_limit"] == OSQP_NO_TIME_LIMIT
    assert OsqpSettings(time_limit=2e-3).as_kwargs()["time_limit"] == 2e-3


def test_a_rate_limit_moving_a_little_keeps_the_plan(limits):
    """Regression: the stabiliser's rate limit is scheduled on airspeed, so a new limits object
    with a slightly different rate arrived every sample, and each one cold-started OSQP and
    dropped the plan (about three times the iterations over a campaign episode). A small drift
    keeps the plan; a derating by half is a change."""
    model = synthetic_747_rate_model()
    core = _core(limits, horizon=10)
    x, u = np.zeros(3), np.zeros(11)
    diags = []
    for k in range(40):
        scale = np.ones(11)
        scale[8] = 1.0 + 0.001 * k  # the stabiliser, drifting 0.1 % per sample (4 % in all)
        lim = EffectorLimits(limits.lower, limits.upper, limits.rate_incr * scale,
                             limits.rate_decr * scale, limits.effectiveness, limits.available)
        u, d = core.step(model, x, STEP, u, lim)
        x = model.step(x, u, DT, substeps=1)
        diags.append(d)
    assert not any(d.limits_changed for d in diags)
    assert core.plan is not None
    derated = EffectorLimits(limits.lower, limits.upper, 0.5 * lim.rate_incr,
                             0.5 * lim.rate_decr, limits.effectiveness, limits.available)
    _, d = core.step(model, x, STEP, u, derated)
    assert d.limits_changed


def test_actuator_lag_stays_feasible_when_noise_puts_a_pinned_surface_off_its_pin(limits):
    """Regression: with the actuator lag in the QP, the first sample's reach was taken from the
    measured position; sensor noise put a locked surface's reading off its pin, the first
    sample's box followed it, and the later samples' lag rows (``u_j = (1 - a) u_{j-1}`` on a
    pin) made the QP primal infeasible: half of all samples fell back to the short horizon."""
    core = _core(limits, actuator_lag_s=0.15)
    model = synthetic_747_rate_model()
    locked = limits.with_fdi(lock={0: 0.0, 3: 0.0})  # the outboard ailerons, faired
    x, u = np.zeros(3), np.zeros(11)
    rng = np.random.default_rng(0)
    for _ in range(40):
        measured = u + rng.normal(0.0, 1e-3, 11)  # position transducer noise, rad
        measured[[0, 3]] = [1.5e-3, -1.5e-3]      # the faired surfaces read off their pin
        u_cmd, d = core.step(model, x, STEP, measured, locked)
        assert d.status == "solved" and d.fallback == "none", (d.status, d.fallback)
        assert u_cmd[0] == 0.0 and u_cmd[3] == 0.0  # a command onto the pin, not off it
        u = core.predicted_position.copy()
        x = model.step(x, u, DT, substeps=1)
