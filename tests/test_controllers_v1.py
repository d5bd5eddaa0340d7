"""The model-based controllers' plant-v1 options: each changes what it should, and the
defaults fly as before.

* ``surfaces="all"``: the flight spoilers are allocated (they move under a roll command),
  ``"paper"`` holds them at trim;
* ``actuator_model``: the MPC predicts the surfaces through first-order lags, so the command
  leads the position by the configured time constant; ``ndi-pinv`` commands its allocated
  deflections through a lead on the lags;
* ``plant_version="v1"``: the locked-out outboard ailerons get no command and the rudder
  command stays inside the ratio changer's travel.
"""

from __future__ import annotations

import hashlib
import math

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym  # noqa: F401  (registers the envs)
from ftfc_gym import make_policy
from ftfc_gym.aircraft.effectors import effector, outboard_aileron_unlocked, resolve_effector_set
from ftfc_gym.aircraft.geometry import KT
from ftfc_gym.aircraft.plant_model import PlantModel
from ftfc_gym.aircraft.rudder_ratio import NOMINAL, rudder_travel_limits
from ftfc_gym.bench.synthetic_rate_model import synthetic_747_rate_model
from ftfc_gym.controllers.effector_limits import EffectorLimits
from ftfc_gym.controllers.model_context import (
    RUDDER_FRACTION_STEP,
    PlantV1Limits,
    QuantisedFraction,
    actuator_lags,
    resolve_plant_assumption,
)
from ftfc_gym.controllers.ndi_mpc.config import NdiMpcConfig
from ftfc_gym.controllers.ndi_mpc.core import NdiMpcCore
from ftfc_gym.controllers.ndi_mpc.policy import NdiMpcPolicyConfig
from ftfc_gym.envs.scenarios import Scenario
from ftfc_gym.guidance import BodyRateReference, Constant, Doublet

DEG = math.pi / 180.0
DT = 0.02
ENV_ID = "ftfc_gym/B747-RateTracking-v1"
ROLL = Scenario(name="roll-doublet-short", condition="FC5", duration_s=3.0,
                reference=BodyRateReference(p=Doublet(2.5 * DEG, start_s=0.2, half_period_s=1.0,
                                                      rise_s=0.2),
                                            q=Constant(0.0), r=Constant(0.0)))


def _fly(env, policy, n: int, seed: int = 0) -> tuple[np.ndarray, list]:
    """Actions (n, n_action) and the observations they were computed from."""
    obs, _ = env.reset(seed=seed)
    actions, observations = [], []
    for _ in range(n):
        a, _ = policy.predict(obs, deterministic=True)
        actions.append(np.asarray(a, dtype=np.float32).copy())
        observations.append(obs)
        obs, *_ = env.step(a)
    return np.array(actions), observations


def _physical(env, actions: np.ndarray, name: str) -> np.ndarray:
    """The commanded position (rad) of action effector ``name``."""
    names = [e.name for e in env.unwrapped.effectors]
    e = effector(name)
    return np.array([e.denormalise(float(a)) for a in actions[:, names.index(name)]])


@pytest.fixture(scope="module")
def roll_env_v1():
    env = gym.make(ENV_ID, effectors="all", plant_version="v1", scenario=ROLL)
    yield env
    env.close()


# ---- surfaces --------------------------------------------------------------------------------
def test_spoilers_move_under_a_roll_command_only_when_allocated(roll_env_v1):
    env = roll_env_v1
    spoilers = [e.name for e in env.unwrapped.effectors if e.group == "spoiler"]
    flown = {}
    for surfaces in ("paper", "all"):
        policy = make_policy("ndi-mpc", env, {"surfaces": surfaces, "plant_version": "v1"})
        actions, _ = _fly(env, policy, 60)
        flown[surfaces] = np.array([_physical(env, actions, s) for s in spoilers])  # (12, n)
    held = flown["paper"]
    assert np.all(held == held[:, :1])  # at their episode-start (trim) positions throughout
    moved = flown["all"]
    assert np.max(moved) > 1.0 * DEG  # a roll command raises spoilers ...
    assert np.min(moved) >= -1e-9  # ... up only (their travel is [0, max])
    left = [i for i, s in enumerate(spoilers) if effector(s).side < 0]
    right = [i for i, s in enumerate(spoilers) if effector(s).side > 0]
    # a positive (right-wing-down) roll command raises the right wing's spoilers first
    k = int(np.argmax(np.max(moved, axis=0)))
    assert moved[right, k].max() > moved[left, k].max()


def test_ndi_pinv_allocates_the_spoilers_too(roll_env_v1):
    env = roll_env_v1
    spoilers = [e.name for e in env.unwrapped.effectors if e.group == "spoiler"]
    policy = make_policy("ndi-pinv", env, {"surfaces": "all", "plant_version": "v1"})
    actions, _ = _fly(env, policy, 60)
    assert max(_physical(env, actions, s).max() for s in spoilers) > 1.0 * DEG


def test_surfaces_all_needs_spoilers_in_the_action_set():
    env = gym.make(ENV_ID, effectors="paper")  # the paper's 11 surfaces
    try:
        policy = make_policy("ndi-mpc", env, {"surfaces": "all"})
        obs, _ = env.reset(seed=0)
        with pytest.raises(ValueError, match="effectors='surfaces'"):
            policy.predict(obs)
    finally:
        env.close()


# ---- actuator model --------------------------------------------------------------------------
def _core(limits, **cfg):
    _, g = synthetic_747_rate_model().evaluate(np.zeros(3))
    return NdiMpcCore(NdiMpcConfig(horizon=5, **cfg), 11, g, limits)


@pytest.fixture(scope="module")
def limits():
    return EffectorLimits.from_effectors(resolve_effector_set("paper"))


@pytest.mark.parametrize("tau", [0.0495, 0.15, 0.30])
def test_mpc_predicted_position_lags_the_command_by_tau(limits, tau):
    core = _core(limits, actuator_lag_s=tau)
    model = synthetic_747_rate_model()
    u_prev = np.full(11, 0.5 * DEG)
    ref = np.array([0.01, 0.005, 0.002])
    u_cmd, diag = core.step(model, np.zeros(3), ref, u_prev, limits)
    pos = core.predicted_position
    assert pos is not None and diag.fallback == "none"
    a = 1.0 - math.exp(-DT / tau)
    moved = np.abs(u_cmd - u_prev) > 1e-6
    assert moved.any()
    # one sample of the first-order lag from the measured position towards the command
    np.testing.assert_allclose(pos[moved], u_prev[moved] + a * (u_cmd - u_prev)[moved],
                               rtol=1e-9, atol=1e-12)
    # the command leads the position: it asks for more than the surface reaches
    assert np.all(np.abs(u_cmd - u_prev)[moved] > np.abs(pos - u_prev)[moved])


def test_mpc_without_actuator_model_commands_the_position_itself(limits):
    core = _core(limits)
    core.step(synthetic_747_rate_model(), np.zeros(3), np.array([0.01, 0.0, 0.0]),
              np.zeros(11), limits)
    assert core.predicted_position is None


def _fly_lagged(core, limits, tau: float, n: int = 75) -> float:
    """RMS rate error of the closed loop with first-order actuators of ``tau`` (s)."""
    model = synthetic_747_rate_model()
    a = 1.0 - math.exp(-DT / tau)
    x, pos = np.zeros(3), np.zeros(11)
    ref = np.array([0.05, 0.03, 0.01])
    err = []
    for _ in range(n):
        u_cmd, _ = core.step(model, x, ref, pos, limits)
        step = np.clip(a * (u_cmd - pos), -limits.rate_decr * DT, limits.rate_incr * DT)
        pos = np.clip(pos + step, limits.lower, limits.upper)
        x = model.step(x, pos, DT, substeps=1)
        err.append(x - ref)
    return float(np.sqrt(np.mean(np.square(err))))


def test_actuator_model_tracks_better_through_lagged_actuators(limits):
    tau = 0.15
    aware = _fly_lagged(_core(limits, actuator_lag_s=tau), limits, tau)
    unaware = _fly_lagged(_core(limits), limits, tau)
    assert aware < 0.9 * unaware


def test_actuator_lags_come_from_the_plant_model():
    surfaces = resolve_effector_set("paper")
    lags = dict(zip([e.name for e in surfaces], actuator_lags(PlantModel("v1"), surfaces),
                    strict=True))
    assert lags["aileron_left_inboard"] == 0.15 and lags["rudder_upper"] == 0.30
    fast = actuator_lags(PlantModel("v1", lag_s={"rudder": 0.0495}), surfaces)
    assert fast[[e.name for e in surfaces].index("rudder_lower")] == 0.0495
    # v0's plant has no lags: the table's nominal (v1) values
    assert actuator_lags(PlantModel("v0"), surfaces) == tuple(lags.values())


def test_policy_actuator_model_sets_the_core_lags(roll_env_v1):
    policy = make_policy("ndi-mpc", roll_env_v1, {"actuator_model": True,
                                                  "plant_version": "env"})
    obs, _ = roll_env_v1.reset(seed=0)
    policy.predict(obs)
    mpc = policy.controllers[0].mpc
    assert mpc.actuator_lag_s[0] == 0.15 and mpc.actuator_lag_s[9] == 0.30


def test_the_default_actuator_model_adds_no_lag_on_the_lag_free_v0_plant():
    """Regression: the default actuator model gave the MPC v1's nominal lags on a v0 env."""
    env = gym.make(ENV_ID, plant_version="v0", duration_s=1.0)
    try:
        policy = make_policy("ndi-mpc", env)
        obs, _ = env.reset(seed=0)
        policy.predict(obs)
        assert policy.config.actuator_model
        assert policy.controllers[0].mpc.actuator_lag_s == NdiMpcConfig().actuator_lag_s
    finally:
        env.close()


# ---- plant-v1 limits -------------------------------------------------------------------------
def test_locked_out_outboard_ailerons_get_no_command(roll_env_v1):
    env = roll_env_v1
    outboard = ("aileron_left_outboard", "aileron_right_outboard")
    commanded = {}
    for version in ("v0", "v1"):
        policy = make_policy("ndi-mpc", env, {"plant_version": version})
        actions, _ = _fly(env, policy, 60)
        commanded[version] = np.array([_physical(env, actions, n) for n in outboard])
    assert np.max(np.abs(commanded["v0"])) > 0.2 * DEG  # v0's controller relies on them
    # flaps up: faired, no command (0 rad, to the float32 action's resolution)
    np.testing.assert_allclose(commanded["v1"], 0.0, atol=1e-6)


def test_rudder_command_stays_inside_the_ratio_limited_travel():
    scenario = Scenario(name="yaw-doublet-short", condition="FC5", duration_s=3.0,
                        reference=BodyRateReference(
                            p=Constant(0.0), q=Constant(0.0),
                            r=Doublet(4.0 * DEG, start_s=0.1, half_period_s=1.0, rise_s=0.1)))
    env = gym.make(ENV_ID, plant_version="v1", scenario=scenario)
    try:
        policy = make_policy("ndi-mpc", env, {"plant_version": "v1"})
        actions, observations = _fly(env, policy, 80)
        reader = policy.controllers[0].reader
        rudder = effector("rudder_upper")
        cmd = _physical(env, actions, "rudder_upper")
        for u, obs in zip(cmd, observations, strict=True):
            vcas_kts = reader.read(obs).vcas / KT
            lo, hi = rudder_travel_limits(rudder, vcas_kts, NOMINAL)
            assert lo - 1e-9 <= u <= hi + 1e-9
        assert np.max(np.abs(cmd)) > 1.0 * DEG  # the yaw command does use the rudder
    finally:
        env.close()


def test_rudder_fraction_is_conservative_and_does_not_flicker():
    limits = PlantV1Limits(PlantModel("v1"), resolve_effector_set("paper"))
    rng = np.random.default_rng(0)
    kt = KT
    base = 250.0
    fractions = []
    for v in base + rng.normal(0.0, 0.5, 200):
        f = limits.rudder_fraction(v * kt)
        assert f <= NOMINAL.fraction(v) + 1e-12  # never more travel than the plant's
        fractions.append(f)
    assert len(set(fractions)) <= 2  # airspeed noise moves it by at most one step
    assert NOMINAL.fraction(base) - min(fractions) < 2.5 * RUDDER_FRACTION_STEP


def test_a_quantised_fraction_follows_down_at_once_up_by_two_steps_and_to_full_travel():
    held = QuantisedFraction(0.25)
    assert held(0.6) == 0.5  # rounded down: never more travel than measured
    assert held(0.76) == 0.5  # one step up: noise, held
    assert held(1.0 - 1e-3) == 0.5
    assert held(0.49) == 0.25  # down: at once
    assert held(0.74) == 0.25
    assert held(0.75) == 0.75  # two steps up
    assert held(1.0) == 1.0  # full travel, though only one step up
    floor = QuantisedFraction(0.01, minimum_steps=1)
    assert floor(0.0) == 0.01
    with pytest.raises(ValueError, match="step"):
        QuantisedFraction(0.0)


def test_the_rudder_fraction_returns_to_full_travel_when_slowing_down():
    """The limits give the rudders their whole travel back below the ratio changer's
    full-travel speed, after following it down just above (one step short before)."""
    limits = PlantV1Limits(PlantModel("v1"), resolve_effector_set("paper"))
    full_kts = NOMINAL.full_kts
    above = limits.rudder_fraction((full_kts + 0.3) * KT)
    assert above < 1.0
    assert limits.rudder_fraction((full_kts - 5.0) * KT) == 1.0


def test_the_outboard_aileron_lockout_holds_through_flap_transducer_noise():
    """Regression: followed unquantised, the flap reading's noise (0.05 deg about 0) opened
    the faired outboard ailerons by a few percent at random on most samples, and each change
    of limits discarded the MPC's plan."""
    limits = PlantV1Limits(PlantModel("v1"), resolve_effector_set("paper"))
    rng = np.random.default_rng(0)
    assert {limits.aileron_unlock(f) for f in rng.normal(0.0, 0.05, 500)} == {0.0}
    # it still follows the flaps out, never ahead of the plant's lockout
    for flap in (0.3, 0.6, 0.8, 1.0, 5.0, 0.1):
        got = limits.aileron_unlock(flap)
        assert got <= outboard_aileron_unlocked(flap) + 1e-12
    assert limits.aileron_unlock(1.0) == 1.0
    limits.reset()
    assert limits.aileron_unlock(0.0) == 0.0


@pytest.mark.slow
def test_sensor_noise_does_not_restart_the_mpc_at_every_sample():
    from ftfc_gym.evaluation.compare import campaign_env_kwargs

    env = gym.make(ENV_ID, scenario="nominal", **campaign_env_kwargs(None))
    policy = make_policy("ndi-mpc", env)
    obs, _ = env.reset(seed=0)
    changed = 0
    for _ in range(250):
        obs, *_ = env.step(policy.predict(obs)[0])
        changed += bool(policy.last_diagnostics.limits_changed)
    env.close()
    assert changed <= 10, changed  # 6 now; 189 before the lockout was quantised


def test_a_jammed_rudder_keeps_its_pin_under_the_ratio_changer():
    surfaces = resolve_effector_set("paper")
    v1 = PlantV1Limits(PlantModel("v1"), surfaces)
    lo = np.array([e.min_value for e in surfaces])
    hi = np.array([e.max_value for e in surfaces])
    i = [e.name for e in surfaces].index("rudder_upper")
    lo[i] = hi[i] = 24.0 * DEG  # jammed outside the ratio-limited travel
    new_lo, new_hi = v1.apply(lo, hi, (0.5, 1.0))
    assert new_lo[i] == new_hi[i] == 24.0 * DEG
    j = [e.name for e in surfaces].index("rudder_lower")
    assert new_hi[j] == pytest.approx(12.5 * DEG) and new_lo[j] == pytest.approx(-12.5 * DEG)


# ---- configuration ---------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    ({"surfaces": "spoilers"},
     r"unknown surfaces 'spoilers'; valid choices: \['auto', 'paper', 'all'\]"),
    ({"plant_version": "v2"}, r"unknown plant_version 'v2'; valid choices: \['v0', 'v1', 'env'\]"),
    ({"actuator_model": "yes"}, "actuator_model must be True or False, got 'yes'"),
    ({"actuator_lag_s": -0.1}, r"actuator_lag_s must be >= 0 s"),
])
def test_config_validation_names_the_bad_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        NdiMpcPolicyConfig.from_dict(kwargs)


def test_ndi_pinv_config_validation():
    from ftfc_gym.controllers.baselines.ndi_pinv import NdiPinvConfig

    with pytest.raises(ValueError, match="valid choices"):
        NdiPinvConfig(surfaces="every")
    with pytest.raises(ValueError, match="compensated_lag_s .* got -0.1"):
        NdiPinvConfig(compensated_lag_s=-0.1)
    with pytest.raises(TypeError, match="actuator_model must be True or False, got 'yes'"):
        NdiPinvConfig(actuator_model="yes")  # type: ignore[arg-type]


def test_ndi_pinv_leads_its_deflections_through_the_lags_and_not_on_v0(roll_env_v1):
    from ftfc_gym.controllers.actuator_compensation import COMPENSATED_LAG_S

    def controller(config):
        policy = make_policy("ndi-pinv", roll_env_v1, config)
        obs, _ = roll_env_v1.reset(seed=0)
        policy.predict(obs)
        return policy.controllers[0]

    ctl = controller({"plant_version": "v1"})
    effs = ctl.plumbing.controlled_effectors
    assert ctl.actuators.active and ctl.actuators.compensated_lag_s == COMPENSATED_LAG_S
    assert ctl.actuators.lags_s.tolist() == list(actuator_lags(ctl.ctx.plant, effs))
    assert not controller({"plant_version": "v1", "actuator_model": False}).actuators.active
    assert not controller({"plant_version": "v0"}).actuators.active


@pytest.mark.slow
def test_ndi_pinv_flies_the_attitude_task_through_v1_lags_only_with_the_actuator_model():
    """Regression: without an actuator model ndi-pinv's attitude loop, behind v1's 0.15 s
    lags, took alpha past the stall warning on nominal-attitude (65 % nMAE on seed 0)."""
    from ftfc_gym.evaluation import evaluate

    verdicts = {}
    for model in (True, False):
        out, _ = evaluate("ndi-pinv", scenario="nominal-attitude", episodes=1, seed=0,
                          policy_config={"actuator_model": model}, progress=False, workers=1,
                          env_kwargs={"duration_s": 40.0})
        ep = out["episodes"][0]
        verdicts[model] = (ep["passed"], ep["metrics"]["nmae_mean"])
    assert verdicts[True][0] and verdicts[True][1] < 0.1, verdicts
    assert not verdicts[False][0] and verdicts[False][1] > 2 * verdicts[True][1], verdicts


def test_plant_version_env_needs_an_env_with_a_plant_model():
    with pytest.raises(ValueError, match="has none; give 'v0' or 'v1'"):
        resolve_plant_assumption("env", object())


def test_lag_count_must_match_the_effector_set(limits):
    with pytest.raises(ValueError, match="actuator_lag_s has 3 values but the effector set"):
        _core(limits, actuator_lag_s=(0.1, 0.1, 0.1))


# ---- v0 defaults unchanged -------------------------------------------------------------------
FINGERPRINTS = {
    # sha256 of the float32 actions of 50 steps from reset(seed=0), recorded before the
    # options existed
    ("ndi-mpc", "paper"): "d19e358044811d0126574bdfad609d923114921908a0b4832743bde7a443651f",
    ("ndi-pinv", "paper"): "836562b84a72fceb2253146da3f088d044df174b6648a586ccad301255a85603",
    ("ndi-mpc", "all"): "e1f666f8702025dd1a7855c9f2527d5c34f4a1cc3228c7427542aa68946b6748",
}


@pytest.mark.parametrize("policy_name, effectors", list(FINGERPRINTS))
def test_v0_options_fly_the_actions_of_before_the_options(policy_name, effectors):
    """On the v0 plant, the options that name v0's assumptions fly what the controllers flew
    before plant versions existed."""
    env = gym.make(ENV_ID, effectors=effectors, plant_version="v0", privileged=True)
    config = {"surfaces": "paper", "plant_version": "v0", "onboard_model": "plant-tables",
              **({"actuator_model": False} if policy_name == "ndi-mpc" else {})}
    try:
        for _ in range(2):  # twice: building anew flies the same
            actions, _ = _fly(env, make_policy(policy_name, env, config), 50)
            digest = hashlib.sha256(actions.astype(np.float32).tobytes()).hexdigest()
            assert digest == FINGERPRINTS[(policy_name, effectors)]
    finally:
        env.close()
