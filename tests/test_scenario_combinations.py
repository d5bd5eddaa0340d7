"""The combination, manoeuvre-time and envelope scenarios."""

from __future__ import annotations

import math

import pytest

from ftfc_gym.aircraft import faults as F
from ftfc_gym.envs.scenario_combinations import (
    COMBINATION_ONSET_S,
    ENVELOPE_CONDITIONS,
    ROLL_DOUBLET,
    combination_scenarios,
    roll_after_fault,
)
from ftfc_gym.envs.scenarios import SCENARIO_NAMES, Scenario, get_scenario
from ftfc_gym.evaluation.compare import default_env_id, fixed_scenarios
from ftfc_gym.evaluation.episode import fly_episode
from ftfc_gym.evaluation.records import EvaluationJob


def _names() -> list[str]:
    return list(combination_scenarios(lambda *a: (lambda: ()), lambda *a, **k: None))


def test_every_combination_is_a_fixed_catalogue_rate_scenario_with_faults_in_the_episode():
    names = _names()
    assert len(names) == len(set(names)) >= 14
    fixed = set(fixed_scenarios())
    for n in names:
        s = get_scenario(n)
        assert isinstance(s, Scenario) and n in SCENARIO_NAMES and n in fixed
        assert s.task == "rate" and s.name == n and s.description
        if n != "nominal-roll":
            assert s.fault_list(), n
            assert all(f.onset_s == COMBINATION_ONSET_S for f in s.fault_list())


def test_envelope_variants_fly_the_fc5_hard_over_elsewhere():
    base = get_scenario("rudder-hardover")
    for fc in ENVELOPE_CONDITIONS:
        s = get_scenario(f"rudder-hardover-{fc.lower()}")
        assert s.flight_condition.name == fc
        assert s.fault_list() == base.fault_list()


def test_combinations_hold_the_faults_their_names_promise():
    kinds = {n: {type(f) for f in get_scenario(n).fault_list()} for n in _names()}
    assert kinds["rudder-hardover-engine-out"] == {F.RudderHardover, F.EngineFailure}
    assert kinds["aileron-hardover-hydraulic-loss-2-4"] == {F.SurfaceHardover, F.HydraulicLoss}
    loe = [f.remaining for f in get_scenario("aileron-loe-70-roll").fault_list()]
    assert len(loe) == 4 and all(r == pytest.approx(0.3) for r in loe)
    assert len(get_scenario("aileron-loe-30-roll").fault_list()) == 4


def test_the_roll_doublet_follows_the_fault_and_is_the_papers_shape():
    ref = roll_after_fault()
    assert ROLL_DOUBLET.start_s > COMBINATION_ONSET_S
    assert ROLL_DOUBLET.amplitude == pytest.approx(math.radians(2.5))
    peak = ROLL_DOUBLET.start_s + 0.5 * ROLL_DOUBLET.half_period_s
    assert ref.p(peak) == pytest.approx(math.radians(2.5))
    assert ref.p(COMBINATION_ONSET_S) == 0.0 and ref.r(peak) == 0.0


def test_the_healthy_aircraft_flies_the_roll_manoeuvre():
    """nominal-roll is the sanity check of the roll scenarios: a classical autopilot passes it
    in calm air (the faster doublet tried first did not)."""
    job = EvaluationJob(policy="conventional", env_id=default_env_id("nominal-roll"),
                        scenario="nominal-roll", seed=0)
    ep = fly_episode(job, keep_trajectory=False).episode
    failed = [c["name"] for c in ep["criteria"] if c.get("passed") is False]
    assert ep["passed"], failed
