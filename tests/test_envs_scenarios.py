"""Scenarios fly and their faults act; termination conditions fire; FDI modes report."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym.envs  # noqa: F401  (registers the IDs)
from ftfc_gym.envs.scenarios import (
    FAULT_KINDS,
    SCENARIO_NAMES,
    Scenario,
    ScenarioDistribution,
    get_scenario,
    make_fault,
)
from ftfc_gym.envs.terminations import LoadFactor, Overspeed, Stall, termination_from_dict

DEG = math.pi / 180.0
DURATION = 20.0

# scenario -> (channel, sign of (faulty - nominal) after the onset), with trim-hold inputs
EXPECTED = {
    "stabiliser-runaway": ("theta", -1),  # stabiliser trailing edge down: nose down
    "elevator-stuck": ("theta", -1),      # left elevators trailing edge down: nose down
    "aileron-stuck": ("phi", +1),         # left inboard aileron down: roll right
    "rudder-hardover": ("psi", -1),       # rudder trailing edge left: nose left
    "hydraulic-loss-1-4": ("theta", +1),      # elevators float trailing edge up: nose up
    "engine-failure": ("psi", -1),        # left engine out: yaw left
    "el-al-1862": ("phi", +1),            # right engines gone, right wing damaged: roll right
}


def _fly(scenario, env_id="ftfc_gym/B747-RateTracking-v1", **kw):
    env = gym.make(env_id, scenario=scenario, **kw)
    env.reset(seed=0)
    a = env.unwrapped.trim_action()
    while True:
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    return env.unwrapped.trajectory(), info


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_fault_acts_in_expected_direction(name):
    sc = get_scenario(name)
    env_id = ("ftfc_gym/B747-Manoeuvre-v1" if sc.task == "manoeuvre"
              else "ftfc_gym/B747-RateTracking-v1")
    sc = sc.replace(duration_s=DURATION)
    faulty, _ = _fly(sc, env_id)
    nominal, info = _fly(sc.replace(faults=()), env_id)
    assert nominal.survived and info["episode_summary"]["survived"]
    onset = faulty.events_of("fault_onset")[0].time_s
    assert onset == pytest.approx(sc.fault_list()[0].onset_s)
    channel, sign = EXPECTED[name]
    n = min(faulty.n_samples, nominal.n_samples)
    before = faulty.time[:n] < onset
    diff = faulty.channel(channel)[:n] - nominal.channel(channel)[:n]
    assert np.max(np.abs(diff[before])) < 1e-9  # identical until the onset
    assert sign * diff[n - 1] > 1.0 * DEG  # then diverges the expected way


@pytest.mark.slow
def test_every_catalogue_scenario_resets_and_steps():
    for name in SCENARIO_NAMES:
        sc = get_scenario(name)
        env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario=name, task=sc.task)
        obs, info = env.reset(seed=1)
        assert env.observation_space.contains(obs), name
        obs, r, term, trunc, info = env.step(env.unwrapped.trim_action())
        assert math.isfinite(r) and not term, name
        env.close()


def test_scenario_distribution_is_seeded():
    dist = get_scenario("random-faults")
    assert isinstance(dist, ScenarioDistribution)
    a = dist.sample(np.random.default_rng(5))
    b = dist.sample(np.random.default_rng(5))
    assert a == b
    drawn = {dist.sample(np.random.default_rng(s)).name.split("/")[-1] for s in range(40)}
    assert len(drawn) >= 5
    for kind in FAULT_KINDS:
        for f in make_fault(kind, 3.0, 0.7, np.random.default_rng(0)):
            assert f.onset_s == 3.0
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario="random-faults")
    names = set()
    for seed in range(6):
        env.reset(seed=seed)
        names.add(env.unwrapped.scenario.name)
    assert len(names) > 1
    env.reset(seed=2)
    first = env.unwrapped.scenario
    env.reset(seed=2)
    assert env.unwrapped.scenario == first


def test_user_scenario_object_and_task_switch():
    sc = Scenario(name="mine", task="rate", condition="FC6", duration_s=1.0)
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario=sc)
    env.reset(seed=0)
    assert env.unwrapped.scenario.name == "mine"
    assert env.unwrapped.trim_result.condition.name == "FC6"
    # a rate scenario flown on the attitude task keeps its faults, takes the task's reference
    env = gym.make("ftfc_gym/B747-AttitudeTracking-v1", scenario="stabiliser-runaway")
    obs, _ = env.reset(seed=0)
    assert "ref_attitude" in obs and env.unwrapped.scenario.fault_list()
    with pytest.raises(ValueError, match="reference is for the"):
        Scenario(name="bad", task="attitude",
                 reference=get_scenario("nominal").resolved_reference())


def _fly_action(action_fn, duration=30.0, **kw):
    env = gym.make("ftfc_gym/B747-RateTracking-v1", duration_s=duration, **kw)
    env.reset(seed=0)
    u = env.unwrapped
    while True:
        _, _, term, trunc, info = env.step(action_fn(u))
        if term or trunc:
            return term, trunc, info


def _elevators(u, value):
    a = u.trim_action().copy()
    for i, e in enumerate(u.effectors):
        if e.group == "elevator":
            a[i] = value
    return a


def test_pull_up_terminates_by_stall_or_load_factor():
    term, trunc, info = _fly_action(lambda u: _elevators(u, -1.0))  # full trailing edge up
    assert term and not trunc
    assert info["terminated_by"] in ("stall", "load_factor")
    assert info["constraints"][info["terminated_by"]] > 0.0
    assert not info["episode_summary"]["survived"]


def test_dive_terminates_by_overspeed():
    term, trunc, info = _fly_action(lambda u: _elevators(u, 0.6),
                                    terminations=[Overspeed(max_mach=0.55)])
    assert term and not trunc and info["terminated_by"] == "overspeed"


def test_termination_configs():
    assert isinstance(termination_from_dict({"type": "stall", "alpha_max": 0.2}), Stall)
    with pytest.raises(ValueError, match="valid keys"):
        termination_from_dict({"type": "load_factor", "nz": 3})
    assert LoadFactor().nz_max == pytest.approx(3.75)
    assert Stall(flap_deg=30.0).limit() > Stall().limit()


def test_fdi_oracle_and_delayed_report_the_fault():
    sc = get_scenario("aileron-stuck").replace(duration_s=14.0)
    idx = None
    seen = {}
    for mode, latency in (("oracle", 0.0), ("delayed", 2.0), ("none", 0.0)):
        env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario=sc, fdi_mode=mode,
                       fdi_latency_s=latency)
        obs, info = env.reset(seed=0)
        if mode == "none":
            assert "fdi" not in obs and info["fdi"] is None
            continue
        layout = env.unwrapped.layout
        idx = layout.locate("fdi/available/aileron_left_inboard")
        assert obs[idx[0]][idx[1]] == 1.0
        a = env.unwrapped.trim_action()
        t_report = None
        while True:
            obs, _, term, trunc, info = env.step(a)
            if t_report is None and obs[idx[0]][idx[1]] == 0.0:
                t_report = info["t"]
                assert info["fdi"]["available"]["aileron_left_inboard"] is False
            if term or trunc:
                break
        seen[mode] = t_report
        assert env.unwrapped.trajectory().events_of("fdi_report")
    assert seen["oracle"] == pytest.approx(10.0, abs=0.05)
    assert seen["delayed"] == pytest.approx(12.0, abs=0.05)


@pytest.mark.parametrize("channel", ["thrust", "n1"])
def test_engine_failure_shows_in_the_observed_thrust_and_n1(channel: str):
    sc = get_scenario("engine-failure").replace(duration_s=16.0)
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scenario=sc,
                   privileged=channel == "thrust")
    obs, _ = env.reset(seed=0)
    layout = env.unwrapped.layout
    idx = [layout.locate(f"{channel}_{k}")[1] for k in (1, 2, 3, 4)]
    before = obs["state"][idx].astype(float)
    a = env.unwrapped.trim_action()
    while True:
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    after = obs["state"][idx].astype(float)
    # engine 1 spooled down: no thrust; its fan windmills (JSBSim's turbine: 17 % N1 at FC5)
    assert after[0] < (0.2 if channel == "thrust" else 0.3) * before[0]
    assert channel == "thrust" or after[0] > 5.0
    np.testing.assert_allclose(after[1:], before[1:], rtol=0.1)  # the others still run
    assert env.observation_space.contains(obs)


def test_training_rudder_hardover_is_one_panel():
    # regression: random-faults drew both rudders at full travel, which no policy can hold on
    # the rate task (rudder-hardover-both), and never the benchmark's one-panel case
    panels = set()
    for seed in range(20):
        (fault,) = make_fault("rudder_hardover", 5.0, 0.5, np.random.default_rng(seed))
        assert len(fault.rudders) == 1
        panels.add(fault.rudders[0])
    assert panels == {"rudder_upper", "rudder_lower"}
