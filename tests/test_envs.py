"""Gymnasium/SB3 contract of the ftfc-gym environments: registration, checkers, determinism,
spaces, bad keyword arguments, truncation, vector envs, rendering."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ftfc_gym.envs  # noqa: F401  (registers the IDs)
from ftfc_gym.envs import ENV_IDS, OBSERVATION_LAYOUT, list_info, obs_channel
from ftfc_gym.envs.rewards import ControlRate, Survival, TrackingError, reward_term_from_dict

RATE = "ftfc_gym/B747-RateTracking-v1"
ATT = "ftfc_gym/B747-AttitudeTracking-v1"
MAN = "ftfc_gym/B747-Manoeuvre-v1"
ELAL = "ftfc_gym/B747-ElAl1862-v1"


def _make(env_id: str = RATE, **kw):
    return gym.make(env_id, **kw)


def test_ids_registered_and_listed():
    for env_id in ENV_IDS:
        assert env_id in gym.registry
    info = list_info()
    assert [e["id"] for e in info["env_ids"]] == list(ENV_IDS)
    names = {s["name"] for s in info["scenarios"]}
    for required in ("nominal", "stabiliser-runaway", "elevator-stuck", "aileron-stuck",
                     "rudder-hardover", "hydraulic-loss-1-4", "engine-failure", "el-al-1862",
                     "random-faults"):
        assert required in names


def test_ids_are_version_1_and_the_v0_ids_are_gone():
    """Plant v1 and the sensor observation came with the IDs' version 1; the v0 IDs are not
    registered, and Gymnasium names the v1 ID when one asks for v0."""
    assert all(env_id.endswith("-v1") for env_id in ENV_IDS)
    for env_id in ENV_IDS:
        old = env_id[:-1] + "0"
        assert old not in gym.registry
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            with pytest.raises(gym.error.DeprecatedEnv, match=env_id):
                gym.make(old)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env_no_warnings(env_id):
    env = _make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env_no_warnings(env_id):
    import stable_baselines3.common.env_checker as sb3_checker
    env = _make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


def _rollout(env, seed, n, action_seed=1):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    trim = env.unwrapped.trim_action()
    out = [np.concatenate([v.copy() for v in obs.values()])]
    rewards = []
    for _ in range(n):
        a = np.clip(trim + 0.05 * rng.standard_normal(trim.shape), -1, 1).astype(np.float32)
        obs, r, term, trunc, _ = env.step(a)
        out.append(np.concatenate([v.copy() for v in obs.values()]))
        rewards.append(r)
    return np.array(out), np.array(rewards)


def test_deterministic_under_seed_with_turbulence_and_noise():
    kw = dict(turbulence="moderate", sensor_noise=True, duration_s=2.0)
    e1, e2 = _make(**kw), _make(**kw)
    o1, r1 = _rollout(e1, 7, 60)
    o2, r2 = _rollout(e2, 7, 60)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    o3, _ = _rollout(e1, 8, 60)  # another seed: other gusts and noise
    assert not np.array_equal(o1, o3)
    o4, _ = _rollout(e1, 7, 60)  # the same env again with the first seed
    np.testing.assert_array_equal(o1, o4)


def _q_history(turbulence):
    env = _make(duration_s=3.0, turbulence=turbulence)
    env.reset(seed=3)
    a = env.unwrapped.trim_action()
    return np.array([env.step(a)[0]["state"][1] for _ in range(100)])


def test_turbulence_disturbs_the_aircraft():
    calm, light, severe = (_q_history(t) for t in ("none", "light", "severe"))
    assert np.std(calm) < 1e-5  # trim hold in calm air stays in trim
    assert np.std(light) > 100 * np.std(calm)
    assert np.std(severe) > 2 * np.std(light)


def test_observation_layout_and_obs_channel():
    env = _make()
    obs, info = env.reset(seed=0)
    layout = env.unwrapped.layout
    assert set(obs) == set(layout.keys) == set(OBSERVATION_LAYOUT["rate"].keys)
    for key, arr in obs.items():
        assert arr.dtype == np.float32 and arr.shape == (len(layout.keys[key]),)
    assert env.observation_space.contains(obs)
    theta = obs_channel(obs, "theta")
    assert theta == pytest.approx(info["trim"]["theta"], abs=1e-5)
    assert obs_channel(obs, "pos/stabiliser") == pytest.approx(
        env.unwrapped.trim_result.position("stabiliser"), abs=1e-5)
    with pytest.raises(KeyError, match="channels"):
        obs_channel(obs, "no_such_channel")
    att = _make("ftfc_gym/B747-AttitudeTracking-v1").reset(seed=0)[0]
    assert set(att) >= {"ref_attitude", "err_attitude"} and "ref_rates" not in att
    man = _make("ftfc_gym/B747-Manoeuvre-v1").reset(seed=0)[0]
    assert {"targets", "ref_rates", "ref_attitude"} <= set(man)
    assert obs_channel(man, "target/altitude", "manoeuvre") == pytest.approx(
        obs_channel(man, "altitude", "manoeuvre"), abs=1.0)


def test_layout_module_does_not_import_jsbsim():
    code = ("import sys; import ftfc_gym.envs.layout, ftfc_gym.envs; "
            "assert 'jsbsim' not in sys.modules, 'jsbsim imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_action_mapping_and_trim_action():
    env = _make(duration_s=1.0)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    trim = u.trim_action()
    for e, a in zip(u.effectors, trim, strict=True):
        assert e.denormalise(float(a)) == pytest.approx(u._trim.position(e.name), abs=1e-6)
    assert env.action_space.shape == (23,)  # every control surface: 11 + 12 spoilers
    # holding the trim keeps the aircraft in trim
    for _ in range(50):
        obs, *_ = env.step(trim)
    assert abs(obs_channel(obs, "q")) < 1e-3
    all_env = _make(effectors="all", duration_s=1.0)
    assert all_env.action_space.shape[0] > 11
    names = [e.name for e in all_env.unwrapped.effectors]
    assert "spoiler_1" in names and "engine_4" in names


def test_reward_is_sum_of_terms_and_composable():
    env = _make(duration_s=1.0, reward=[Survival(0.5), {"type": "tracking_error",
                                                        "weight": 2.0}, ControlRate(0.0)])
    env.reset(seed=0)
    _, r, _, _, info = env.step(env.unwrapped.trim_action())
    assert set(info["reward_terms"]) == {"survival", "tracking_error", "control_rate"}
    assert r == pytest.approx(sum(info["reward_terms"].values()))
    assert info["reward_terms"]["survival"] == 0.5
    with pytest.raises(ValueError, match="valid keys"):
        reward_term_from_dict({"type": "tracking_error", "wieght": 1.0})
    with pytest.raises(ValueError, match="valid types"):
        reward_term_from_dict({"type": "nope"})
    assert TrackingError().weight == 1.0


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"scenario": "no-such-scenario"}, "valid scenarios"),
    ({"effectors": "most"}, "valid choices"),
    ({"effectors": ["aileron_left_outboard", "wing"]}, "valid effectors"),
    ({"fdi_mode": "psychic"}, "valid choices"),
    ({"fdi_latency_s": -0.5}, r"fdi_latency_s must be a finite number in \[0, "),
    ({"task": "aerobatics"}, "valid choices"),
    ({"turbulence": "hurricane"}, "valid choices"),
    ({"scenario": "stabiliser-runaway", "duration_s": 5.0}, "valid onsets"),
    ({"plant_dt": 0.003}, "must divide"),
    ({"render_mode": "ascii"}, "valid choices"),
])
def test_bad_kwargs_raise_with_valid_choices(kwargs, match):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gym.make itself warns about a bad render_mode
        with pytest.raises((ValueError, KeyError), match=match):
            _make(**kwargs)


def test_truncation_at_time_limit_is_never_termination():
    env = _make(duration_s=0.5)
    env.reset(seed=0)
    a = env.unwrapped.trim_action()
    flags = [env.step(a)[2:4] for _ in range(25)]
    assert all(not term for term, _ in flags)
    assert [trunc for _, trunc in flags] == [False] * 24 + [True]
    traj = env.unwrapped.trajectory()
    assert traj.n_samples == 26 and traj.survived
    assert traj.events_of("truncation")
    assert {"p", "q", "r"} <= set(traj.tracked_states())
    assert traj.has("cmd/stabiliser") and traj.has("pos/stabiliser")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(a)


def test_episode_summary_in_info_at_end():
    env = _make(duration_s=0.2)
    env.reset(seed=0)
    a = env.unwrapped.trim_action()
    for _ in range(9):
        info = env.step(a)[4]
        assert "episode_summary" not in info
    info = env.step(a)[4]
    s = info["episode_summary"]
    assert s["survived"] is True and s["scenario"] == "nominal"
    assert "nmae/q" in s and "constraints" in info and "active_faults" in info


def test_flatten_wrapper_and_non_finite_action():
    env = gym.wrappers.FlattenObservation(_make(duration_s=0.2))
    obs, _ = env.reset(seed=0)
    assert obs.ndim == 1 and env.observation_space.contains(obs)
    obs, *_ = env.step(env.unwrapped.trim_action())
    assert env.observation_space.contains(obs)
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(env.action_space.shape, np.nan, dtype=np.float32))


def test_async_vector_env():
    envs = gym.make_vec(RATE, num_envs=2, vectorization_mode="async", duration_s=0.2)
    try:
        obs, _ = envs.reset(seed=0)
        assert obs["state"].shape == (2, len(OBSERVATION_LAYOUT["rate"].keys["state"]))
        for _ in range(3):
            obs, r, term, trunc, _ = envs.step(envs.action_space.sample())
        assert r.shape == (2,) and not term.any()
    finally:
        envs.close()


@pytest.mark.slow
def test_sb3_subproc_vec_env():
    import stable_baselines3.common.env_util as sb3_env_util
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # "module:id" makes the worker processes import the package that registers the IDs
    venv = sb3_env_util.make_vec_env(f"ftfc_gym.envs:{RATE}", n_envs=2, vec_env_cls=SubprocVecEnv,
                                     env_kwargs={"duration_s": 0.2}, seed=0)
    try:
        obs = venv.reset()
        assert obs["state"].shape[0] == 2
        for _ in range(3):
            obs, r, done, _ = venv.step(np.stack([venv.action_space.sample()] * 2))
        assert r.shape == (2,)
    finally:
        venv.close()


def test_render_rgb_array():
    env = _make(duration_s=0.5, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.unwrapped.trim_action())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.shape[0] > 100 and img.shape[1] > 100
    assert img.std() > 1.0  # not a blank canvas
    env.close()


# ---------------------------------------------------------------- fast step path and thrust
def test_state_layout_is_the_sensor_set_and_privileged_appends_the_truth():
    from ftfc_gym.envs.layout import PRIVILEGED_SPEC, STATE_SPEC, observation_layout

    names = tuple(s[0] for s in STATE_SPEC)
    assert names == ("p", "q", "r", "phi", "theta", "psi", "alpha", "beta", "vtas", "vcas",
                     "mach", "qbar", "altitude", "altitude_agl", "nx", "ny", "nz", "gamma",
                     "vertical_speed", "north", "east", "n1_1", "n1_2", "n1_3", "n1_4", "flap",
                     "gear")
    for _, unit, lo, hi in STATE_SPEC[21:25]:
        assert unit == "%" and lo == 0.0 and hi == 120.0
    assert STATE_SPEC[14][1:] == STATE_SPEC[15][1:]  # nx bounded like ny
    assert tuple(s[0] for s in PRIVILEGED_SPEC) == ("thrust_1", "thrust_2", "thrust_3",
                                                    "thrust_4", "alphadot")
    for _, unit, lo, hi in PRIVILEGED_SPEC[:4]:
        assert unit == "N" and lo == 0.0 and hi == 300e3
    lay = observation_layout("rate", privileged=True)
    assert lay.keys["state"] == names + tuple(s[0] for s in PRIVILEGED_SPEC)


def test_thrust_observed_in_newtons_with_privileged_and_matches_the_plant():
    env = _make(duration_s=1.0, privileged=True)
    obs, _ = env.reset(seed=0)
    thrust = [obs_channel(obs, f"thrust_{k}", env.unwrapped.layout) for k in (1, 2, 3, 4)]
    # trimmed cruise: four equal engines, each well inside the 193.5 kN static rating
    assert min(thrust) > 5e3 and max(thrust) < 193.5e3
    assert max(thrust) - min(thrust) < 1e-3 * max(thrust)
    obs, *_ = env.step(env.unwrapped.trim_action())
    i = env.unwrapped.layout.locate("thrust_1")[1]
    np.testing.assert_allclose(obs["state"][i:i + 4], env.unwrapped.plant.engine_thrust(),
                               rtol=1e-6)
    traj = env.unwrapped.trajectory()
    assert traj.has("thrust_1") and traj.channel("thrust_1")[-1] == pytest.approx(
        float(obs["state"][i]), rel=1e-6)


def test_copy_obs_false_reuses_arrays_with_the_same_values():
    # the unwrapped env: Gymnasium's passive checker rightly warns about reused arrays
    fresh, reused = _make(duration_s=1.0), _make(duration_s=1.0, copy_obs=False).unwrapped
    a_obs, _ = fresh.reset(seed=0)
    b_obs, _ = reused.reset(seed=0)
    a = fresh.unwrapped.trim_action()
    kept_a = dict(a_obs)
    for _ in range(3):
        a1, *_ = fresh.step(a)
        b1, *_ = reused.step(a)
        for k in a1:
            np.testing.assert_array_equal(a1[k], b1[k])
            assert b1[k] is b_obs[k]                        # the same array every step
            assert not np.shares_memory(a1[k], kept_a[k])   # a fresh array every step
        kept_a = a1


def test_long_episode_records_every_step_as_observed():
    env = _make(duration_s=25.0)  # 1250 steps: the recorder grows past its first block
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    trim = env.unwrapped.trim_action()
    states, actions = [obs["state"].copy()], []
    while True:
        a = trim + 0.3 * rng.standard_normal(trim.shape).astype(np.float32)
        a[0] = 3.0  # out of range: clipped to +1
        obs, _, term, trunc, _ = env.step(a)
        states.append(obs["state"].copy())
        actions.append(np.clip(a, -1.0, 1.0))
        if term or trunc:
            break
    traj = env.unwrapped.trajectory()
    assert traj.n_samples == 1251 == len(states)
    for j, c in enumerate(env.unwrapped.layout.keys["state"]):
        np.testing.assert_allclose(traj.channel(c), np.array(states)[:, j],
                                   rtol=1e-6, atol=1e-6)
    for i, e in enumerate(env.unwrapped.effectors):
        expected = [e.denormalise(float(v)) for v in np.array(actions)[:, i]]
        np.testing.assert_allclose(traj.channel(f"cmd/{e.name}")[1:], expected, atol=1e-6)
    assert traj.channel(f"cmd/{env.unwrapped.effectors[0].name}")[1] == pytest.approx(
        env.unwrapped.effectors[0].max_value)


def test_observation_is_clipped_but_the_trajectory_keeps_the_truth():
    env = _make(duration_s=1.0)
    env.reset(seed=0)
    u = env.unwrapped
    j = u.layout.keys["state"].index("vtas")
    u._observer._hi_head[j] = 100.0  # a bound below the true airspeed (about 250 m/s at FC5)
    obs, *_ = env.step(u.trim_action())
    assert obs["state"][j] == pytest.approx(100.0)
    assert u.trajectory().channel("vtas")[-1] > 150.0


def test_reward_terms_follow_their_formulas():
    env = _make(duration_s=1.0, reward=[Survival(1.0), TrackingError(2.0), ControlRate(0.5),
                                        {"type": "control_effort", "weight": 0.3},
                                        {"type": "state_penalty", "state": "alpha",
                                         "scale": 0.1, "weight": 0.2}])
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    trim = u.trim_action().astype(float)
    a1 = np.clip(trim + 0.2, -1, 1)
    a2 = np.clip(trim - 0.1, -1, 1)
    env.step(a1.astype(np.float32))
    obs, r, _, _, info = env.step(a2.astype(np.float32))
    a1 = a1.astype(np.float32).astype(float)
    a2 = a2.astype(np.float32).astype(float)
    traj = u.trajectory()
    n = len(a2)
    err = np.array([traj.channel(f"err/{c}")[-1] for c in ("p", "q", "r")])
    scale = np.radians(5.0)
    terms = info["reward_terms"]
    assert terms["tracking_error"] == pytest.approx(
        -2.0 * np.mean(np.minimum(np.abs(err) / scale, 1.0)), rel=1e-9)
    assert terms["control_rate"] == pytest.approx(-0.5 * np.sum((a2 - a1) ** 2) / (4 * n),
                                                  rel=1e-9)
    assert terms["control_effort"] == pytest.approx(  # trim_action() is float32: rel 1e-6
        -0.3 * np.sum((a2 - trim) ** 2) / (4 * n), rel=1e-6)
    alpha = traj.channel("alpha")[-1]
    assert terms["state_penalty"] == pytest.approx(-0.2 * min(abs(alpha) / 0.1, 1.0), rel=1e-9)
    assert r == pytest.approx(sum(terms.values()))
    assert all(isinstance(v, float) for v in info["constraints"].values())


def test_sensor_noise_measures_the_state_and_its_errors():
    env = _make(duration_s=1.0, sensor_noise=True)
    obs, _ = env.reset(seed=4)
    u = env.unwrapped
    for _ in range(5):
        obs, *_ = env.step(u.trim_action())
    traj = u.trajectory()
    names = u.layout.keys["state"]
    truth = np.array([traj.channel(c)[-1] for c in names])
    from ftfc_gym.envs.disturbances import SensorNoise

    noise_std, bias_std, _ = SensorNoise(enabled=True).arrays(names)
    dev = np.abs(obs["state"].astype(float) - truth)  # in trim: the lags follow the truth
    assert np.all(dev <= 6 * (noise_std + bias_std) + 1e-3 * np.abs(truth) + 1e-6)
    assert np.any(dev > 0)
    measured_pqr = obs["state"][:3].astype(float)
    np.testing.assert_allclose(obs["err_rates"], obs["ref_rates"] - measured_pqr, atol=1e-6)
    true_err = np.array([traj.channel(f"err/{c}")[-1] for c in ("p", "q", "r")])
    np.testing.assert_allclose(true_err, [traj.channel(f"ref/{c}")[-1] - traj.channel(c)[-1]
                                          for c in ("p", "q", "r")], atol=1e-12)


@pytest.mark.slow
def test_env_benchmark_tables_and_plant_step_convergence():
    from ftfc_gym.bench.env import PLANT_DTS, plant_dt_check, ratio_by_plant_dt

    table = ratio_by_plant_dt(RATE, steps=20, repeats=1)
    assert list(table) == [str(d) for d in PLANT_DTS]
    assert [table[k]["substeps"] for k in table] == [2, 4, 8]
    for row in table.values():
        assert row["bare_fdm_ratio"] > 0 and row["sim_s_per_wall_s"] > 0
    check = plant_dt_check(duration_s=6.0)
    for key in ("pitch_max_q_diff_deg_s", "lateral_max_p_diff_deg_s"):
        errs = [check[f"dt_{d}"][key] for d in PLANT_DTS]
        assert errs[0] > errs[1] > errs[2] > 0.0  # the integration error shrinks with dt


# ---------------------------------------------------- alphadot, flaps, gear, mass and limits
def test_alphadot_flap_and_gear_observed_and_match_the_plant():
    from ftfc_gym.envs.layout import PRIVILEGED_SPEC, STATE_SPEC

    for _, _, lo, hi in (*STATE_SPEC[25:], *PRIVILEGED_SPEC[4:]):
        assert np.isfinite(lo) and np.isfinite(hi) and hi > lo
    env = gym.make(MAN, scenario="approach", duration_s=2.0, privileged=True)
    obs, _ = env.reset(seed=0)
    assert obs_channel(obs, "flap") == pytest.approx(math.radians(30.0), abs=1e-6)
    assert obs_channel(obs, "gear") == pytest.approx(1.0)
    action = env.unwrapped.trim_action()
    action[[e.name for e in env.unwrapped.effectors].index("elevator_left_inboard")] += 0.3
    for _ in range(10):
        obs, *_ = env.step(action)
    fdm = env.unwrapped.plant.fdm
    adot = obs_channel(obs, "alphadot", env.unwrapped.layout)
    assert abs(adot) > 1e-3  # the elevator step pitches the aircraft
    assert adot == pytest.approx(fdm["aero/alphadot-rad_sec"], rel=1e-5, abs=1e-7)
    assert env.unwrapped.trajectory().has("alphadot")
    env.close()
    obs, _ = _make(duration_s=1.0).reset(seed=0)  # FC5: clean, gear up
    assert obs_channel(obs, "flap") == 0.0 and obs_channel(obs, "gear") == 0.0


def test_fdi_key_reports_mass_and_damage_of_the_el_al_separation():
    env = gym.make(ELAL, duration_s=12.0)
    obs, _ = env.reset(seed=0)
    layout = env.unwrapped.layout
    assert layout.keys["fdi"][-11:] == (
        "fdi/mass_kg", "fdi/cg_x", "fdi/cg_y", "fdi/cg_z", "fdi/ixx", "fdi/iyy", "fdi/izz",
        "fdi/ixz", "fdi/damage_dcl", "fdi/damage_dcd", "fdi/damage_arm")
    m0 = layout.channel(obs, "fdi/mass_kg")
    assert m0 == pytest.approx(env.unwrapped.scenario.flight_condition.mass_kg, rel=1e-6)
    assert layout.channel(obs, "fdi/ixz") > 0.0 and layout.channel(obs, "fdi/damage_dcl") == 0
    while True:
        obs, _, term, trunc, _ = env.step(env.unwrapped.trim_action())
        if term or trunc:
            break
    rep = env.unwrapped.fdi_report
    assert len(rep.engines_attached) == 4 and not any(rep.engines_attached[2:])
    mass = rep.mass
    assert layout.channel(obs, "fdi/mass_kg") == pytest.approx(mass.mass_kg, rel=1e-6)
    assert layout.channel(obs, "fdi/mass_kg") < m0 - 10000.0  # two engines left
    assert layout.channel(obs, "fdi/cg_y") == pytest.approx(mass.cg_m[1], rel=1e-5)
    assert layout.channel(obs, "fdi/cg_y") < -0.05  # the mass moved to the left wing
    assert layout.channel(obs, "fdi/izz") == pytest.approx(mass.inertia_kgm2[2, 2], rel=1e-6)
    assert layout.channel(obs, "fdi/ixz") == pytest.approx(mass.ixz_kgm2, rel=1e-5)
    assert layout.channel(obs, "fdi/damage_dcl") == pytest.approx(rep.damage_dcl, rel=1e-6)
    assert rep.damage_dcl < 0.0 and layout.channel(obs, "fdi/damage_arm") > 0.0
    env.close()


def test_assessment_task_and_limits_of_the_flight_condition():
    from ftfc_gym.assessment.limits import DEFAULT_STALL_SPEED_CAS_MPS

    limits, tasks = {}, {}
    for env_id, sc in ((MAN, "approach"), (RATE, "nominal"), (ELAL, "el-al-1862"),
                       (MAN, "altitude-change"), (ATT, "nominal-attitude")):
        env = gym.make(env_id, scenario=sc, duration_s=11.0)
        env.reset(seed=0)
        with pytest.raises(RuntimeError):
            gym.make(env_id, scenario=sc).unwrapped.assessment_limits()
        limits[sc], tasks[sc] = env.unwrapped.assessment_limits(), env.unwrapped.assessment_task()
        assert set(limits[sc].effector_limits) == {e.name for e in env.unwrapped.effectors}
        env.close()
    assert tasks == {"approach": "approach", "nominal": "rate", "el-al-1862": "heading_change",
                     "altitude-change": "altitude_change", "nominal-attitude": "attitude"}
    fc1, fc5, elal = limits["approach"], limits["nominal"], limits["el-al-1862"]
    assert math.degrees(fc1.alpha_stall_warning_rad) == pytest.approx(16.0)
    assert math.degrees(fc5.alpha_stall_warning_rad) == pytest.approx(13.0)
    # clean and heavy: the stall speeds are well above the landing configuration's
    assert fc5.stall_speed_cas_mps > fc1.stall_speed_cas_mps + 20.0
    assert elal.stall_speed_cas_mps > fc1.stall_speed_cas_mps + 20.0
    assert fc1.stall_speed_cas_mps > DEFAULT_STALL_SPEED_CAS_MPS  # 1-g warning > the default
    # FC5 flies faster than its 1-g stall-warning speed, by less than 1.5 times
    vcas = _make(duration_s=1.0).reset(seed=0)[0]["state"][9]
    assert fc5.stall_speed_cas_mps < vcas < 1.5 * fc5.stall_speed_cas_mps
