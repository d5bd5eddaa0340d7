"""The incremental NDI policy ``indi``: its filter, synchronisation, hedging, configuration and
short closed-loop flights."""

from __future__ import annotations

import cmath
import math

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym.envs  # noqa: F401  (registers the IDs)
from ftfc_gym.controllers.adaptive.indi import (
    IndiConfig,
    IndiController,
    IndiPolicy,
)
from ftfc_gym.controllers.adaptive.indi_filter import SecondOrderFilter
from ftfc_gym.controllers.model_context import actuator_lags
from ftfc_gym.controllers.policy_spec import BUILTINS, parse_policy_spec
from ftfc_gym.controllers.registry import make_policy

RATE = "ftfc_gym/B747-RateTracking-v1"
ATTITUDE = "ftfc_gym/B747-AttitudeTracking-v1"
DT = 0.02
DEG = math.pi / 180.0


def fly(scenario: str, duration_s: float, env_id: str = RATE, config=None, **env_kwargs):
    """Fly one episode of ``indi`` from seed 0; (errors (n, 3), terminated, policy)."""
    env = gym.make(env_id, scenario=scenario, duration_s=duration_s, **env_kwargs)
    policy = make_policy("indi", env, config)
    obs, _ = env.reset(seed=0)
    key = "err_rates" if "err_rates" in obs else "err_attitude"
    errors, terminated = [], False
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        errors.append(np.asarray(obs[key], dtype=float))
        if terminated or truncated:
            break
    env.close()
    return np.array(errors), terminated, policy


def rms_deg(x: np.ndarray) -> np.ndarray:
    return np.degrees(np.sqrt(np.mean(x ** 2, axis=0)))


def steady_sine_response(filt: SecondOrderFilter, omega: float, n: int = 4000):
    """Gain and phase (rad) of the filter's value and derivative outputs on sin(omega t),
    fitted over the second half of ``n`` samples (transient gone)."""
    t = np.arange(n) * filt.dt
    y, yd = np.empty(n), np.empty(n)
    filt.reset(np.zeros(1))
    for k in range(n):
        a, b = filt(np.array([math.sin(omega * t[k])]))
        y[k], yd[k] = a[0], b[0]
    half = slice(n // 2, n)
    basis = np.column_stack([np.sin(omega * t[half]), np.cos(omega * t[half])])
    out = []
    for sig in (y[half], yd[half]):
        (s, c), *_ = np.linalg.lstsq(basis, sig, rcond=None)
        out.append((math.hypot(s, c), math.atan2(c, s)))
    return out


@pytest.mark.parametrize("omega", [0.5, 2.0, 5.0, 10.0])
def test_filter_differentiates_a_sine_with_the_second_order_gain_and_phase(omega):
    filt = SecondOrderFilter(20.0, 0.7, DT, 1)
    (gain_y, phase_y), (gain_d, phase_d) = steady_sine_response(filt, omega)
    h, sh = filt.frequency_response(omega)
    assert gain_y == pytest.approx(abs(h), rel=5e-3)
    assert gain_d == pytest.approx(abs(sh), rel=5e-3)  # omega |H|: the derivative's gain
    assert phase_y == pytest.approx(cmath.phase(h), abs=5e-3)
    assert phase_d == pytest.approx(cmath.phase(sh), abs=5e-3)  # 90 deg ahead of the value
    assert phase_d - phase_y == pytest.approx(math.pi / 2, abs=1e-3)


def test_filter_derivative_of_a_ramp_is_its_slope_and_a_constant_gives_zero():
    filt = SecondOrderFilter(20.0, 0.7, DT, 2)
    filt.reset(np.array([1.0, -2.0]))
    for k in range(1, 200):
        _, yd = filt(np.array([1.0 + 0.3 * k * DT, -2.0]))
    assert yd == pytest.approx([0.3, 0.0], abs=1e-9)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"natural_frequency_rad_s": 200.0}, "Nyquist"),
    ({"natural_frequency_rad_s": -1.0}, "natural_frequency_rad_s"),
    ({"damping": 0.0}, "damping"),
    ({"dt": 0.0}, "dt"),
    ({"size": 0}, "size"),
])
def test_filter_rejects_bad_settings_naming_them(kwargs, match):
    args = {"natural_frequency_rad_s": 20.0, "damping": 0.7, "dt": DT, "size": 3, **kwargs}
    with pytest.raises(ValueError, match=match):
        SecondOrderFilter(**args)


def test_filter_rejects_an_input_of_the_wrong_size():
    filt = SecondOrderFilter(20.0, 0.7, DT, 3)
    with pytest.raises(ValueError, match="3 channels"):
        filt(np.zeros(2))


@pytest.fixture(scope="module")
def rate_env():
    env = gym.make(RATE, scenario="nominal", duration_s=2.0)
    yield env
    env.close()


def controller_of(env, config=None) -> IndiController:
    policy = IndiPolicy.from_env(env, config)
    obs, _ = env.reset(seed=0)
    policy.predict(obs)
    return policy.controllers[0]


def test_acceleration_and_positions_are_synchronised(rate_env):
    """For rates that integrate g u, the filtered acceleration equals g times the filtered
    positions: no lag between the two signals the increment is built from."""
    ctl = controller_of(rate_env)
    m = ctl.position_filter.size
    rng = np.random.default_rng(0)
    g = rng.normal(size=(3, m))
    u = np.cumsum(rng.normal(scale=0.01, size=(300, m)), axis=0)
    u[0] = 0.0  # both start at rest: the rates' filter sees no acceleration yet
    ctl.rate_filter.reset(np.zeros(3))
    ctl.position_filter.reset(u[0])
    w = np.zeros(3)
    for k in range(1, len(u)):
        w = w + 0.5 * DT * g @ (u[k] + u[k - 1])  # trapezoidal: the filter's own integral
        _, wdot_f = ctl.rate_filter(w)
        u0, _ = ctl.position_filter(u[k])
        assert wdot_f == pytest.approx(g @ u0, abs=1e-9)
    assert (ctl.rate_filter.natural_frequency_rad_s, ctl.rate_filter.damping) == (
        ctl.position_filter.natural_frequency_rad_s, ctl.position_filter.damping)


def hold_still(env, config, steps: int = 250):
    """Fly an aircraft that does not answer: the observation, rates and surfaces included,
    is frozen at the reset's, with a 3 deg/s pitch-rate reference, so the rate box about the
    unmoving surfaces saturates every step. Returns the controller and the initial rates."""
    obs, _ = env.reset(seed=0)
    policy = IndiPolicy.from_env(env, {"integral_gain": 0.0, **config})
    frozen = {k: np.array(v, copy=True) for k, v in obs.items()}
    frozen["ref_rates"] = np.array([0.0, 3.0 * DEG, 0.0], dtype=frozen["ref_rates"].dtype)
    for _ in range(steps):  # 5 s, ten pitch time constants
        policy.predict(frozen)
    ctl = policy.controllers[0]
    return ctl, ctl.reader.read(frozen).pqr.copy()


@pytest.fixture(scope="module")
def rate_env_v0():
    env = gym.make(RATE, scenario="nominal", duration_s=2.0, plant_version="v0",
                   effectors="paper")
    yield env
    env.close()


@pytest.mark.parametrize(("env_name", "config"), [
    ("rate_env_v0", {}),
    # v1's surfaces in the lag-free box of one sample's motion (the hedging is the same law
    # with the lag compensation, in the box of its targets)
    ("rate_env", {"actuator_model": False}),
])
def test_a_saturated_axis_does_not_wind_the_reference_model_up(request, env_name, config):
    """Hedged, the reference model stays with the measured rates and the pitch demand stays at
    the reference model's own acceleration; unhedged, the model runs off to the reference and
    the error feedback adds its faster gain on top (regression: with tau_e = tau the model
    cancelled out of the command, so hedging changed nothing)."""
    env = request.getfixturevalue(env_name)
    hedged, pqr0 = hold_still(env, {"hedging": True, **config})
    free, _ = hold_still(env, {"hedging": False, **config})
    assert abs(math.degrees(hedged.reference_model[1] - pqr0[1])) < 0.3
    assert hedged.hedge[1] < 0.0  # the shortfall opposes the pitch-up demand
    assert math.degrees(free.reference_model[1] - pqr0[1]) > 2.5
    assert free.pseudo_control[1] > 1.5 * hedged.pseudo_control[1] > 0.0


def test_config_rejects_unknown_keys_naming_the_valid_ones():
    with pytest.raises(ValueError, match="filter_natural_frequency_rad_s"):
        IndiConfig.from_dict({"natural_frequency": 20.0})
    cfg = IndiConfig.from_dict({"filter_natural_frequency_rad_s": 25, "attitude": {"k_beta": 1}})
    assert cfg.filter_natural_frequency_rad_s == 25 and cfg.attitude.k_beta == 1.0


@pytest.mark.parametrize(("field", "value", "error"), [
    ("filter_natural_frequency_rad_s", 0.0, ValueError),
    ("filter_damping", -0.1, ValueError),
    ("filter_damping", True, ValueError),
    ("error_time_constants", (0.3, 0.0, 0.5), ValueError),
    ("reference_time_constants", (0.3, 0.3), ValueError),
    ("weights", (1.0, -1.0), ValueError),
    ("hedging", "yes", TypeError),
    ("use_fdi", 1, TypeError),
    ("actuator_model", "on", TypeError),
    ("compensated_lag_s", -0.05, ValueError),
    ("compensated_lag_s", True, ValueError),
    ("integral_gain", -1.0, ValueError),
])
def test_config_rejects_bad_values_naming_the_field(field, value, error):
    with pytest.raises(error, match=field):
        IndiConfig(**{field: value})


def test_filter_above_the_nyquist_frequency_of_the_env_is_refused(rate_env):
    with pytest.raises(ValueError, match="Nyquist"):
        controller_of(rate_env, {"filter_natural_frequency_rad_s": 200.0})


def test_indi_is_a_builtin_policy(rate_env):
    assert "indi" in BUILTINS and parse_policy_spec("indi").name == "indi"
    policy = make_policy("indi", rate_env)
    assert isinstance(policy, IndiPolicy) and policy.config.use_fdi
    nofdi = make_policy("indi", rate_env, {"use_fdi": False})
    assert not nofdi.config.use_fdi


def test_nominal_rate_tracking_short_flight_on_the_lag_free_v0_plant():
    err, terminated, _ = fly("nominal", 6.0, plant_version="v0", effectors="paper")
    assert not terminated
    assert np.all(rms_deg(err) < 0.3), rms_deg(err)


def test_attitude_task_short_flight_on_the_lag_free_v0_plant():
    err, terminated, _ = fly("nominal-attitude", 6.0, env_id=ATTITUDE, plant_version="v0",
                             effectors="paper")
    assert not terminated
    assert np.all(rms_deg(err) < 2.0), rms_deg(err)


def test_the_lags_compensated_are_the_assumed_plants_and_none_on_v0(rate_env):
    ctl = controller_of(rate_env)
    effs = ctl.plumbing.controlled_effectors
    assert ctl.actuators.lags_s.tolist() == list(actuator_lags(ctl.ctx.plant, effs))
    rudders = [i for i, e in enumerate(effs) if e.group == "rudder"]
    assert ctl.actuators.lags_s[rudders].tolist() == [0.30, 0.30]
    off = controller_of(rate_env, {"actuator_model": False})
    v0 = controller_of(rate_env, {"plant_version": "v0"})
    assert not off.actuators.active and not v0.actuators.active


def test_plant_v1_short_flight():
    """The default plant (v1: actuator lags, spoilers allocated), held to v0's threshold."""
    err, terminated, _ = fly("nominal", 6.0)
    assert not terminated
    assert np.all(rms_deg(err) < 0.3), rms_deg(err)


def test_attitude_task_short_flight_on_plant_v1():
    """Regression: with the increment commanded as if it appeared at once and the rate box of
    a lag-free surface, the bank error was 5.5 deg RMS on v1 (1.06 deg on v0)."""
    err, terminated, _ = fly("nominal-attitude", 6.0, env_id=ATTITUDE)
    assert not terminated
    assert np.all(rms_deg(err) < 2.0), rms_deg(err)


@pytest.mark.slow
def test_rudder_hardover_is_survived_and_yaw_held():
    err, terminated, policy = fly("rudder-hardover", 20.0)
    assert not terminated
    after = err[int(12.0 / DT):]  # 2 s after the hardover at 10 s
    assert rms_deg(after)[2] < 0.5, rms_deg(after)
    assert policy.controllers[0].acceleration.shape == (3,)


@pytest.mark.slow
def test_nominal_seed_0_passes_its_criteria():
    import ftfc_gym

    record, _ = ftfc_gym.evaluate("indi", scenario="nominal", episodes=1, seed=0,
                                  progress=False, workers=1)
    episode = record["episodes"][0]
    assert episode["passed"], [c for c in episode["criteria"] if not c["passed"]]


def test_predict_never_raises_in_space_and_stays_finite():
    """Every observation channel at its bounds, then random in-space points: a finite action
    in the action space, with and without a reset between them (the filters keep no NaN)."""
    env = gym.make("ftfc_gym/B747-StabiliserRunaway-v1", duration_s=12.0)
    obs, _ = env.reset(seed=0)
    space = env.observation_space
    variants = []
    for key, sp in space.spaces.items():
        for j in range(sp.shape[0]):
            for v in (sp.low[j], sp.high[j]):
                o = {k: a.copy() for k, a in obs.items()}
                o[key][j] = v
                variants.append(o)
    rng = np.random.default_rng(0)
    variants += [{k: rng.uniform(sp.low, sp.high).astype(np.float32)
                  for k, sp in space.spaces.items()} for _ in range(10)]
    for reset in (True, False):
        policy = make_policy("indi", env)
        for o in variants:
            assert space.contains(o)
            if reset:
                policy.reset()
            action, _ = policy.predict(o)
            assert np.isfinite(action).all() and env.action_space.contains(action)
    env.close()
