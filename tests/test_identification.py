"""Online identification, step 2 and the identified controller: the gated RLS recovers a known
coefficient increment on synthetic data and holds without excitation; on the env the identified
rate model follows a perturbed plant and stays at the onboard model on the nominal one; bad
settings are rejected."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym  # noqa: F401  (registers the envs)
from ftfc_gym.controllers.adaptive.identification import (
    DEFAULT_PARAMETERS,
    PARAMETER_NAMES,
    IdentificationConfig,
    OnlineIdentifier,
    StateVariableFilter,
)
from ftfc_gym.controllers.adaptive.rls import GatedRls
from ftfc_gym.controllers.registry import POLICY_NAMES, make_policy
from ftfc_gym.envs.layout import STATE_CHANNELS
from ftfc_gym.envs.scenarios import get_scenario

DT = 0.02


def test_filter_derivative_is_exact_for_a_ramp():
    f = StateVariableFilter(1, 2.0, 0.7, DT)
    for k in range(400):
        y, dy = f.step(np.array([0.3 * k * DT]))
    assert dy[0] == pytest.approx(0.3, rel=1e-9)
    assert 0.99 < f.derivative_gain < 1.0
    lag = 2 * 0.7 / (2 * math.pi * 2.0) + DT / 2  # filter lag plus half a hold
    assert y[0] == pytest.approx(0.3 * (400 * DT - lag), abs=1e-4)


def _rls(**kw):
    args = dict(prior_mean=np.zeros(3), prior_std=[0.01, 0.5, 0.5], noise_std=1e-3,
                forgetting=0.995, dt=DT, dead_zone=1e-3, excitation_s=0.5, bias_time_s=2.0)
    args.update(kw)
    return GatedRls(**args)


def test_rls_recovers_a_known_increment_on_synthetic_data():
    rng = np.random.default_rng(0)
    truth = np.array([0.004, -0.3, 0.12])
    est = _rls()
    for k in range(1500):
        t = k * DT
        phi = np.array([1.0, 0.02 * math.sin(1.3 * t), 0.03 * math.sin(2.9 * t + 1.0)])
        est.update(phi, float(truth @ phi) + 1e-3 * rng.normal())
    assert est.theta == pytest.approx(truth, abs=0.01)
    assert np.all(est.std() < est.prior_std)
    assert est.held < 100  # learnt, not held


def test_rls_holds_without_excitation_and_the_covariance_stays_bounded():
    est = _rls()
    for k in range(500):  # excited: learn something
        phi = np.array([1.0, 0.02 * math.sin(1.3 * k * DT), 0.0])
        est.update(phi, float(0.2 * phi[1]))
    assert est.gate_ratio > 1.0  # learnt: the alpha-like regressor excites it
    rng = np.random.default_rng(1)

    def steady(n):  # steady flight: constant regressors, noisy output
        for _ in range(n):
            est.update(np.array([1.0, 0.001, 0.0]), float(0.2 * 0.001) + 1e-3 * rng.normal())

    steady(150)  # 3 s: the excitation monitor (0.5 s) forgets the manoeuvre
    learnt = est.theta.copy()
    updates = est.updates
    steady(5000)  # 100 s
    assert est.updates == updates  # every steady sample was held
    assert 0.0 <= est.gate_ratio < 1.0  # held: the excitation is below the dead zone
    assert est.theta[1:] == pytest.approx(learnt[1:], abs=1e-12)  # slopes held exactly
    assert np.all(est.std() <= est.prior_std + 1e-12)


def test_rls_std_is_that_of_the_current_information_matrix():
    """The standard deviations are computed once per learnt sample; every read, held samples
    and resets included, equals the covariance's diagonal of the information matrix then."""
    est = _rls()
    rng = np.random.default_rng(2)

    def fresh():
        return np.sqrt(np.diag(est.covariance()))

    assert np.array_equal(est.std(), est.prior_std)
    for k in range(300):
        if k < 150:
            phi = np.array([1.0, 0.02 * math.sin(1.3 * k * DT), 0.01 * math.cos(2.1 * k * DT)])
        else:  # steady: held samples
            phi = np.array([1.0, 0.001, 0.0])
        est.update(phi, float(0.2 * phi[1]) + 1e-3 * rng.normal())
        assert np.array_equal(est.std(), fresh())
    learnt = est.std()
    learnt[:] = 0.0  # a caller's copy: writing it changes nothing
    assert np.array_equal(est.std(), fresh())
    assert np.all(est.std() < est.prior_std)
    est.reset()
    assert np.array_equal(est.std(), est.prior_std)


def test_rls_bounds_and_bad_input():
    est = _rls(lower=[-1.0, -0.05, -1.0], upper=[1.0, 0.05, 1.0])
    for k in range(500):
        phi = np.array([1.0, 0.02 * math.sin(1.3 * k * DT), 0.0])
        est.update(phi, float(0.5 * phi[1]))
    assert est.theta[1] == pytest.approx(0.05)
    with pytest.raises(ValueError, match="prior_std"):
        _rls(prior_std=[0.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="forgetting"):
        _rls(forgetting=0.5)
    with pytest.raises(ValueError, match="outside the bounds"):
        _rls(lower=[0.1, -1.0, -1.0])


def _fly(policy, uncertainty, seed=0, duration_s=12.0):
    # the paper's doublet at its full size (the catalogue sizes it to 0.55 at FC5): the
    # excitation these tests measure the estimates with
    scenario = get_scenario("uncertain-aero").replace(size_reference=False)
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario=scenario,
                   aero_uncertainty=uncertainty, duration_s=duration_s)
    pol = make_policy(policy, env)
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        a, _ = pol.predict(obs)
        obs, _, term, trunc, _ = env.step(a)
        done = term or trunc
    env.close()
    return pol


ELEVATORS = slice(4, 8)  # the paper's surfaces: 4 ailerons, 4 elevators, stabiliser, rudders


@pytest.mark.slow  # two 12 s episodes with identification
@pytest.mark.parametrize("factors, want", [
    (0.0, {"Cm.elevator": 1.0, "Cm.q": 0.0}),  # the nominal plant (noise on)
    ({"Cmde": 0.6, "Cmq": 0.7}, {"Cm.elevator": 0.6, "Cm.q": 0.3 * 20.7}),
])
def test_identified_model_follows_the_plant_and_not_the_noise(factors, want):
    """At the end of the doublet: the implied elevator factor and the Cmq increment (per unit
    q c/2V; the tables' Cmq is -20.7 at FC5) match the plant's, within the noise; the rate
    model's elevator columns of g change by that factor (and not on the nominal plant)."""
    pol = _fly("ndi-mpc-id", factors)
    d = pol.identification[0]
    assert d["factors"]["Cm.elevator"] == pytest.approx(want["Cm.elevator"], abs=0.08)
    assert d["estimates"]["Cm.q"] == pytest.approx(want["Cm.q"], abs=2.0)
    nominal, identified = pol.contexts[0].last_models
    assert [e.group for e in nominal.effectors[ELEVATORS]] == ["elevator"] * 4
    _, g0 = nominal.evaluate(nominal.pqr_measured)
    _, g1 = identified.evaluate(nominal.pqr_measured)
    ratio = g1[1, ELEVATORS] / g0[1, ELEVATORS]
    assert ratio == pytest.approx(np.full(4, want["Cm.elevator"]), abs=0.08)


def test_parameters_not_identified_stay_at_zero():
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario="uncertain-aero", duration_s=6.0)
    pol = make_policy("ndi-mpc-id", env, {"identification": {"parameters": ["Cm.bias",
                                                                           "Cm.elevator"]},
                                          "horizon": 5})
    obs, _ = env.reset(seed=0)
    for _ in range(300):
        obs, *_ = env.step(pol.predict(obs)[0])
    env.close()
    h = pol.identifiers[0].history()
    assert pol.config.mpc.horizon == 5
    assert h["gate"].shape == (len(h["t"]), 6) and np.all(h["gate"] >= 0.0)
    assert np.all(h["values"][:, PARAMETER_NAMES.index("Cm.q")] == 0.0)
    assert np.any(h["values"][:, PARAMETER_NAMES.index("Cm.elevator")] != 0.0)


def test_default_parameters():
    assert "Cm.elevator" in DEFAULT_PARAMETERS and "CZ.alpha" in DEFAULT_PARAMETERS
    assert not any(n.endswith(".stabiliser") for n in DEFAULT_PARAMETERS)
    assert IdentificationConfig().parameters == DEFAULT_PARAMETERS


def test_policies_are_registered_and_run_without_fdi():
    assert {"ndi-mpc-id", "ndi-pinv-id"} <= set(POLICY_NAMES)
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario="blind-elevator-loe")
    for name in ("ndi-mpc-id", "ndi-pinv-id"):
        pol = make_policy(name, env)
        obs, _ = env.reset(seed=0)
        for _ in range(100):
            a, _ = pol.predict(obs)
            obs, *_ = env.step(a)
        assert pol.identification[0]["updates"] > 0
        assert np.all(np.abs(a) <= 1.0)
    env.close()


def test_with_the_nx_sensor_the_ekf_uses_it():
    """Env-level: the identifier reads the x accelerometer and its bias stays within a few of
    the sensor model's bias standard deviations."""
    assert "nx" in STATE_CHANNELS
    pol = _fly("ndi-mpc-id", 0.0, duration_s=4.0)
    ekf = pol.identifiers[0].ekf
    assert ekf.has_nx
    assert abs(ekf.x[8]) < 4 * ekf.bias_std["nx"] + 5e-3


@pytest.mark.parametrize("data, match", [
    ({"forgetting": 0.5}, "forgetting"),
    ({"forgetting": 1.5}, "forgetting"),
    ({"parameters": ["Cm.foo"]}, "valid: CX.bias"),
    ({"parameters": "Cm.bias"}, "sequence of names"),
    ({"noise_scale": -1.0}, "noise_scale"),
    ({"factor_limits": (1.2, 3.0)}, "factor_limits"),
    ({"filter_hz": 0.0}, "filter_hz"),
    ({"ekf": {"gust_std": -1.0}}, "gust_std"),
    ({"forgeting": 0.99}, "valid keys"),
])
def test_bad_config_names_the_valid_choices(data, match):
    with pytest.raises(ValueError, match=match):
        IdentificationConfig.from_dict(data)


def test_filter_above_nyquist_is_rejected():
    with pytest.raises(ValueError, match="Nyquist"):
        OnlineIdentifier((), DT, IdentificationConfig(filter_hz=30.0))


def test_unknown_estimate_name():
    ident = OnlineIdentifier((), DT)
    with pytest.raises(KeyError, match="valid: CX.bias"):
        ident.estimate("Cm.elev")


def test_missing_sensor_channel_is_named():
    from ftfc_gym.controllers.adaptive.identified_policy import sensor_channels
    from ftfc_gym.envs.layout import ObservationLayout

    layout = ObservationLayout(keys={"state": ("p", "q", "r")}, units={}, low={}, high={})
    with pytest.raises(ValueError, match=r"needs the sensor channels \['phi'"):
        sensor_channels(layout)
