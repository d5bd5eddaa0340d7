"""The El Al 1862 scenario family makes, resets and flies on plant version v1, with the policy
owning the remaining throttles when it asks for every effector; the approach scenarios start
trimmed with the damage (tests/test_el_al_start.py), the departure healthy."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym  # noqa: F401  (registers the envs)
from ftfc_gym.envs.scenarios import (
    EL_AL_APPROACH_FLAP_DEG,
    EL_AL_APPROACH_VCAS_KTS,
    SCENARIO_NAMES,
    el_al_approach_condition,
    get_scenario,
)

FAMILY = ("el-al-1862-departure", "el-al-1862-approach-clean", "el-al-1862-approach")


def test_the_family_is_in_the_catalogue_and_its_approach_says_so():
    assert set(FAMILY) <= set(SCENARIO_NAMES)
    approach = get_scenario("el-al-1862-approach")
    assert "approach" in approach.name
    fc = approach.flight_condition
    assert (fc.vcas_kts, fc.flap_deg) == (EL_AL_APPROACH_VCAS_KTS, EL_AL_APPROACH_FLAP_DEG)
    assert el_al_approach_condition(200.0, 20.0).vcas_kts == 200.0
    faults = approach.fault_list()
    assert faults[0].damage_model == "el-al-1862" and faults[0].engines == (3, 4)


@pytest.mark.parametrize("name", FAMILY)
def test_each_scenario_makes_resets_and_steps_on_plant_v1(name):
    env = gym.make("ftfc_gym/B747-ElAl1862-v1", scenario=name, plant_version="v1",
                   effectors="all")
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        damaged = name != "el-al-1862-departure"
        assert info["start_trim"]["start"] == ("trimmed-damaged" if damaged
                                               else "trimmed-healthy")
        assert info["start_trim"]["feasible"]  # 260 kt: above the lowest trimmable speeds
        assert len(info["active_faults"]) == int(damaged)
        if damaged:  # the policy owns the throttles: the separated engines at 0, the others on
            thr = info["trim_action"][[e.group == "engine" for e in env.unwrapped.effectors]]
            assert thr[2] == thr[3] == -1.0 and thr[0] > -1.0 and thr[1] > -1.0
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        for _ in range(3):
            obs, reward, terminated, truncated, info = env.step(zero)
        assert np.isfinite(reward)
    finally:
        env.close()
