"""The El Al 1862 approach starts as the accident's approach did: the damaged aircraft already
flying, trimmed with its damage, not a healthy aircraft losing two engines at t = 0."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym  # noqa: F401  (registers the envs)
from ftfc_gym.aircraft.faults import EngineFailure, el_al_1862
from ftfc_gym.envs.scenarios import START_MODES, Scenario, get_scenario
from ftfc_gym.evaluation.sweep import scenario_at

ENV_ID = "ftfc_gym/B747-ElAl1862-v1"
DEG = math.pi / 180.0
ABOVE_KTS = 260.0
"""Above the damaged aircraft's lowest trimmable speed at flaps 10 (220 kt)."""
BELOW_KTS = 200.0
"""Below it."""


def _env(vcas_kts: float, start: str = "trimmed-damaged", **kw: object) -> gym.Env:
    sc = scenario_at(get_scenario("el-al-1862-approach"), "airspeed", vcas_kts)
    return gym.make(ENV_ID, scenario=sc.replace(start=start), duration_s=5.0, **kw)


def _hold_trim(env: gym.Env, seconds: float) -> dict[str, np.ndarray]:
    """Step ``env`` holding the trim action (no control activity) for ``seconds``."""
    u = env.unwrapped
    trim = u.trim_action()
    obs: dict[str, np.ndarray] = {}
    for _ in range(int(round(seconds / u.control_dt))):
        obs, _, terminated, _, _ = env.step(trim)
        assert not terminated
    return obs


def _bank_and_roll_rate(env: gym.Env, obs: dict[str, np.ndarray]) -> tuple[float, float]:
    layout = env.unwrapped.layout
    return layout.channel(obs, "phi"), layout.channel(obs, "p")


def test_the_damaged_start_stays_wings_level_where_the_default_start_rolls_off():
    damaged, healthy = _env(ABOVE_KTS), _env(ABOVE_KTS, start="trimmed-healthy")
    try:
        _, info = damaged.reset(seed=0)
        assert info["start_trim"]["feasible"] and info["start_trim"]["start"] == "trimmed-damaged"
        phi, p = _bank_and_roll_rate(damaged, _hold_trim(damaged, 2.0))
        assert abs(phi) < 0.5 * DEG and abs(p) < 0.2 * DEG
        healthy.reset(seed=0)
        phi_h, p_h = _bank_and_roll_rate(healthy, _hold_trim(healthy, 2.0))
        assert abs(phi_h) > 5.0 * DEG and abs(p_h) > 2.0 * DEG  # the separation's upset
    finally:
        damaged.close()
        healthy.close()


def test_the_first_observation_shows_the_damaged_trim():
    env = _env(ABOVE_KTS)
    try:
        obs, info = env.reset(seed=0)
        u = env.unwrapped
        trim = u.trim_result
        names = [e.name for e in u.effectors]
        want = np.array([trim.position(n) for n in names])
        np.testing.assert_allclose(obs["effectors"], want, atol=1e-9)
        np.testing.assert_allclose(obs["trim_action"], u.trim_action(), atol=1e-7)
        # the damaged right wing rolls it right: the trim holds the left aileron well up
        assert trim.position("aileron_left_inboard") < -5.0 * DEG
        assert abs(u.layout.channel(obs, "phi")) < 1e-6
        assert abs(u.layout.channel(obs, "beta") - trim.beta) < 1e-6
        assert u.layout.channel(obs, "n1_3") == 0.0 == u.layout.channel(obs, "n1_4")
        assert u.layout.channel(obs, "n1_1") > 50.0
        assert list(info["fdi"]["engines_attached"]) == [True, True, False, False]
        assert list(info["trim"]["engines_running"]) == [True, True, False, False]
        assert set(info["start_trim"]["residual"]) == {"udot", "vdot", "wdot", "pdot", "qdot",
                                                       "rdot"}
    finally:
        env.close()


def test_the_faults_of_t0_start_once_at_the_reset_not_again_at_the_first_step():
    env = _env(ABOVE_KTS)
    try:
        obs0, info = env.reset(seed=0)
        u = env.unwrapped
        assert [f.kind for f in info["active_faults"]] == ["engine_separation"]
        assert [(e.time_s, e.kind) for e in u.events] == [(0.0, "fault_onset")]
        trim = u.trim_action()
        for _ in range(3):
            obs, _, _, _, step_info = env.step(trim)
            assert "fdi" not in step_info  # the report does not change at t = 0 again
        assert [(e.time_s, e.kind) for e in u.events] == [(0.0, "fault_onset")]
        # no step change: the state moves only as the residual of the trim moves it
        lay = u.layout
        for c in ("p", "q", "r"):
            assert abs(lay.channel(obs, c)) < 0.01 * DEG
        for c in ("phi", "beta", "alpha"):
            assert abs(lay.channel(obs, c) - lay.channel(obs0, c)) < 0.01 * DEG
        np.testing.assert_allclose(obs["effectors"], obs0["effectors"], atol=1e-6)
    finally:
        env.close()


def test_a_delayed_fdi_has_reported_the_old_damage_at_the_reset():
    env = _env(ABOVE_KTS, fdi_mode="delayed", fdi_latency_s=1.0)
    try:
        _, info = env.reset(seed=0)
        assert list(info["fdi"]["engines_attached"]) == [True, True, False, False]
        assert list(info["fdi"]["hydraulics"]) == [True, True, False, False]
        trim = env.unwrapped.trim_action()
        for _ in range(60):  # past the latency: nothing new to report
            assert "fdi" not in env.step(trim)[4]
    finally:
        env.close()


def test_below_the_lowest_trimmable_speed_the_start_says_what_is_missing():
    env = _env(BELOW_KTS)
    try:
        obs_a, info = env.reset(seed=0)
        start = info["start_trim"]
        assert start["feasible"] is False and start["reason"]
        assert max(abs(v) for v in start["residual"].values()) > 1e-3
        assert start["saturated"]  # the best it can do uses some effectors to their limits
        assert info["trim"]["converged"] is False
        obs_b, info_b = env.reset(seed=0)  # deterministic
        assert info_b["start_trim"] == start
        for k in obs_a:
            np.testing.assert_array_equal(obs_a[k], obs_b[k])
    finally:
        env.close()


def test_where_two_engines_cannot_hold_level_flight_the_start_descends_wings_level():
    env = _env(300.0)  # flaps 10 and the damage's drag: full throttle does not hold 300 kt level
    try:
        _, info = env.reset(seed=0)
        start = info["start_trim"]
        assert start["feasible"] and -3.0 < start["gamma_deg"] < 0.0
        assert info["trim"]["gamma"] == pytest.approx(math.radians(start["gamma_deg"]))
        assert abs(info["trim"]["phi"]) == 0.0
    finally:
        env.close()


def test_a_damaged_start_works_for_any_fault_of_t0_an_engine_failure_say():
    sc = Scenario(name="engine-out-trimmed", task="rate", condition="FC5",
                  faults=(EngineFailure(1, 0.0),), duration_s=5.0, start="trimmed-damaged")
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario=sc)
    try:
        obs, info = env.reset(seed=0)
        assert info["start_trim"]["feasible"], info["start_trim"]["reason"]
        assert list(info["trim"]["engines_running"]) == [False, True, True, True]
        assert env.unwrapped.layout.channel(obs, "n1_1") < 30.0  # cut off before the start
        obs = _hold_trim(env, 2.0)
        phi, p = _bank_and_roll_rate(env, obs)
        assert abs(phi) < 0.5 * DEG and abs(p) < 0.2 * DEG
    finally:
        env.close()


def test_a_bad_start_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="trimmed-healthy.*trimmed-damaged"):
        Scenario(name="x", faults=el_al_1862(0.0), start="damaged")
    with pytest.raises(ValueError, match="onset_s = 0"):
        Scenario(name="x", faults=el_al_1862(10.0), start="trimmed-damaged")
    with pytest.raises(ValueError, match="onset_s = 0"):
        Scenario(name="x", start="trimmed-damaged")
    assert START_MODES == ("trimmed-healthy", "trimmed-damaged")
    sc = Scenario.from_dict({"name": "x", "faults": (EngineFailure(1, 0.0),),
                             "start": "trimmed-damaged"})
    assert sc.start_faults() == sc.fault_list() and sc.summary()["start"] == "trimmed-damaged"


def test_only_the_approach_scenarios_start_damaged():
    assert get_scenario("el-al-1862-approach").start == "trimmed-damaged"
    assert get_scenario("el-al-1862-approach-clean").start == "trimmed-damaged"
    assert get_scenario("el-al-1862-departure").start == "trimmed-healthy"
    assert get_scenario("nominal").start == "trimmed-healthy"
