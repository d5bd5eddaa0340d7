"""The signal scales shipped agents were trained with: one owner, values pinned."""

from __future__ import annotations

from ftfc_gym.envs.rewards import DEFAULT_ERROR_SCALES, StatePenalty
from ftfc_gym.envs.scaling import CHANNEL_SCALING
from ftfc_gym.envs.signal_scales import ATTITUDE_ERROR_SCALE_RAD, BODY_RATE_SCALE_RAD_S

FIVE_DEG = 0.08726646259971647  # 5 deg in rad (and 5 deg/s in rad/s), as trained


def test_scales_are_the_values_the_shipped_agents_were_trained_with():
    assert BODY_RATE_SCALE_RAD_S == FIVE_DEG
    assert ATTITUDE_ERROR_SCALE_RAD == FIVE_DEG
    assert dict(DEFAULT_ERROR_SCALES) == {"p": FIVE_DEG, "q": FIVE_DEG, "r": FIVE_DEG,
                                          "theta": FIVE_DEG, "phi": FIVE_DEG, "beta": FIVE_DEG}
    assert StatePenalty().scale == FIVE_DEG
    for c in ("p", "q", "r"):
        assert CHANNEL_SCALING[c] == (0.0, FIVE_DEG)
    for c in ("err/p", "err/q", "err/r"):
        assert CHANNEL_SCALING[c] == (0.0, 0.017453292519943295)  # 1 deg/s


def test_reward_and_observation_scales_have_one_owner():
    for c in ("p", "q", "r"):
        assert DEFAULT_ERROR_SCALES[c] == CHANNEL_SCALING[c][1] == BODY_RATE_SCALE_RAD_S
