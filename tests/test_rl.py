"""RL side: the public scaled wrapper, training on every algorithm and back end, resumable runs,
checkpoints flown through the one policy factory (CLI and API alike), and clear errors for
checkpoints that cannot be flown."""

from __future__ import annotations

import dataclasses
import json
import zipfile

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym.envs  # noqa: F401  registers the IDs
from ftfc_gym.cli.main import main as cli
from ftfc_gym.controllers.registry import check_policy_spec, make_policy
from ftfc_gym.controllers.rl.policy import ALGORITHMS, BACKENDS, MODEL_MEMBER, CheckpointError
from ftfc_gym.envs.scaling import CHANNEL_SCALING, ObservationActionTransform, TransformConfig
from ftfc_gym.envs.wrappers import ScaledObservationAction
from ftfc_gym.training.hyperparams import load_settings
from ftfc_gym.training.train import train

RATE = "ftfc_gym/B747-RateTracking-v1"
SHORT = {"duration_s": 1.0}  # 50-step training episodes
TINY_OFF = {"learning_starts": 60, "batch_size": 16, "buffer_size": 500, "train_freq": 1,
            "gradient_steps": 1, "policy_kwargs": {"net_arch": [8, 8]}}
TINY_PPO = {"n_steps": 64, "batch_size": 32, "n_epochs": 1, "n_envs": 1,
            "policy_kwargs": {"net_arch": [8, 8]}}


def _tiny(algo: str) -> dict:
    return dict(TINY_PPO if algo == "ppo" else TINY_OFF)


def _train(tmp, algo="sac", backend="sbx", steps=150, **kw):
    return train(algo, RATE, backend=backend, scenario="random-rate", env_kwargs=SHORT,
                 timesteps=steps, seed=1, out_dir=tmp, hyperparams=_tiny(algo),
                 checkpoint_every=100, eval_every=10_000, eval_episodes=0, verbose=False, **kw)


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rl") / "sac"
    _train(out)
    return out


# ------------------------------------------------------------------------------ wrapper
def test_scaled_wrapper_is_flat_order_one_and_trim_relative():
    env = gym.make(RATE, scaled=True)
    raw = gym.make(RATE)
    try:
        assert isinstance(env.unwrapped, ftfc_gym.envs.FlightControlEnv)
        obs, _ = env.reset(seed=0)
        robs, _ = raw.reset(seed=0)
        assert env.observation_space.shape == obs.shape and obs.dtype == np.float32
        assert np.max(np.abs(obs)) < 3.0, "a trimmed aircraft's scaled observation is O(1)"
        # a zero network output flies the trim: the env receives exactly the trim action
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
        raw.step(robs["trim_action"])
        np.testing.assert_allclose(env.unwrapped.trim_action(), robs["trim_action"])
        direct = ScaledObservationAction(gym.make(RATE))
        np.testing.assert_array_equal(direct.reset(seed=0)[0], env.reset(seed=0)[0])
        chans = env.get_wrapper_attr("channels")
        assert ("err_rates", "err/q") in chans and ("state", "psi") not in chans
    finally:
        env.close()
        raw.close()


def test_transform_round_trips_and_refuses_another_layout():
    from ftfc_gym.envs.layout import observation_layout

    lay = observation_layout("rate")
    t = ObservationActionTransform.from_layout(lay, TransformConfig(action_scale=0.3))
    back = ObservationActionTransform.from_dict(json.loads(json.dumps(t.to_dict())))
    assert back.channels == t.channels and back.config == t.config
    with pytest.raises(ValueError, match="does not have"):
        back.bind(observation_layout("rate", fdi=False))
    with pytest.raises(ValueError, match="action_scale"):
        TransformConfig(action_scale=3.0)
    with pytest.raises(ValueError, match="valid keys"):
        TransformConfig.from_dict({"scale": 1})
    assert CHANNEL_SCALING["err/q"][1] < CHANNEL_SCALING["q"][1]


def test_attitude_errors_are_scaled_finer_than_the_attitudes():
    """A 5 deg bank error must be of order one to the network (it was 0.17 at the bank's own
    30 deg scale, and attitude agents held their bank 5 deg short)."""
    from ftfc_gym.envs.layout import observation_layout

    t = ObservationActionTransform.from_layout(observation_layout("attitude"), TransformConfig())
    names = [c for _, c in t.channels]
    for c in ("theta", "phi", "beta"):
        assert CHANNEL_SCALING[f"err/{c}"][1] < CHANNEL_SCALING[c][1]
        assert t.scales[names.index(f"err/{c}")] == CHANNEL_SCALING[f"err/{c}"][1]
    assert np.radians(5.0) / t.scales[names.index("err/phi")] > 1.0


def test_axis_mixing_drives_each_axis_surfaces_together():
    from ftfc_gym.aircraft.effectors import PAPER_SURFACES, effector
    from ftfc_gym.envs.scaling import AXES, axis_mixing

    env = gym.make(RATE, scaled={"action_scale": 0.25, "action_mixing": "axes"})
    try:
        assert env.action_space.shape == (len(AXES),)
        obs, _ = env.reset(seed=0)
        raw = env.unwrapped
        trim = raw.trim_action()
        t = env.get_wrapper_attr("transform")
        # a pure roll command: ailerons antisymmetric by wing, everything else at trim
        a = t.env_action(np.array([1.0, 0.0, 0.0]), {"trim_action": trim})
        for i, name in enumerate(PAPER_SURFACES):
            e = effector(name)
            want = trim[i] + (0.25 * e.side if e.group == "aileron" else 0.0)
            assert a[i] == pytest.approx(np.clip(want, -1, 1), abs=1e-6), name
        a = t.env_action(np.array([0.0, -1.0, 0.5]), {"trim_action": trim})
        groups = [effector(n).group for n in PAPER_SURFACES]
        for i, g in enumerate(groups):
            off = {"elevator": -0.25, "stabiliser": -0.25, "rudder": 0.125}.get(g, 0.0)
            assert a[i] == pytest.approx(np.clip(trim[i] + off, -1, 1), abs=1e-6), g
        env.step(np.zeros(3))
        # the stored transform keeps the mixing, and an axis without surfaces is refused
        back = ObservationActionTransform.from_dict(json.loads(json.dumps(t.to_dict())))
        assert back.action_size == 3 and back.config.action_mixing == "axes"
        with pytest.raises(ValueError, match="yaw"):
            axis_mixing([n for n in PAPER_SURFACES if not n.startswith("rudder")])
        with pytest.raises(ValueError, match="action_mixing"):
            TransformConfig(action_mixing="ganged")
    finally:
        env.close()


def test_action_expo_keeps_fine_resolution_and_full_authority():
    from ftfc_gym.envs.layout import observation_layout

    lay = observation_layout("rate")
    t = ObservationActionTransform.from_layout(
        lay, TransformConfig(action_scale=1.0, action_expo=0.75))
    trim = {"trim_action": np.zeros(len(t.effectors))}
    full = t.env_action(np.ones(t.action_size), trim)
    np.testing.assert_allclose(full, 1.0, atol=1e-6)          # full output: full travel
    half = t.env_action(np.full(t.action_size, 0.5), trim)
    np.testing.assert_allclose(half, 0.25 * 0.5 + 0.75 * 0.125, atol=1e-6)
    small = t.env_action(np.full(t.action_size, 0.01), trim)
    np.testing.assert_allclose(small, 0.0025, rtol=1e-3)      # slope 0.25 about trim
    for bad in (1.0, -0.1, True):
        with pytest.raises(ValueError, match="action_expo"):
            TransformConfig(action_expo=bad)


def test_yaw_sideslip_gain_adds_sideslip_feedback_to_the_rudders_only():
    from ftfc_gym.aircraft.effectors import effector
    from ftfc_gym.envs.layout import observation_layout

    lay = observation_layout("attitude")
    plain = ObservationActionTransform.from_layout(
        lay, TransformConfig(action_scale=1.0, action_mixing="axes"))
    sas = ObservationActionTransform.from_layout(
        lay, TransformConfig(action_scale=1.0, action_mixing="axes", yaw_sideslip_gain=4.0))
    beta_i = lay.keys["state"].index("beta")
    state = np.zeros((2, len(lay.keys["state"])))
    state[:, beta_i] = [0.02, -0.05]  # rad
    obs = {"trim_action": np.zeros((2, len(sas.effectors))), "state": state}
    u = np.array([[0.1, -0.2, 0.05], [0.0, 0.3, -0.1]])
    diff = sas.env_action(u, obs) - plain.env_action(u, obs)
    for i, name in enumerate(sas.effectors):
        want = 4.0 * state[:, beta_i] if effector(name).group == "rudder" else 0.0
        np.testing.assert_allclose(diff[:, i], want, atol=1e-6, err_msg=name)
    # one observation as well as a batch; the clip still bounds the rudders
    one = {"trim_action": np.zeros(len(sas.effectors)), "state": state[0] * 50.0}
    a = sas.env_action(np.zeros(3), one)
    assert a.shape == (len(sas.effectors),) and np.max(np.abs(a)) == pytest.approx(1.0)
    # stored and read back with the model; a transform stored before the field reads as 0
    back = ObservationActionTransform.from_dict(json.loads(json.dumps(sas.to_dict())))
    assert back.config.yaw_sideslip_gain == 4.0
    old = plain.to_dict()
    del old["config"]["yaw_sideslip_gain"]
    assert ObservationActionTransform.from_dict(old).config.yaw_sideslip_gain == 0.0
    with pytest.raises(ValueError, match="needs action_mixing='axes'"):
        TransformConfig(yaw_sideslip_gain=1.0)
    for bad in (float("nan"), 1e3, True, "4"):
        with pytest.raises(ValueError, match="yaw_sideslip_gain"):
            TransformConfig(action_mixing="axes", yaw_sideslip_gain=bad)
    without_beta = dataclasses.replace(
        lay, keys={k: v for k, v in lay.keys.items() if k != "state"},
        low={k: v for k, v in lay.low.items() if k != "state"},
        high={k: v for k, v in lay.high.items() if k != "state"})
    with pytest.raises(ValueError, match="state:beta"):
        ObservationActionTransform(sas.channels[:0], [], [], sas.effectors,
                                   sas.config).bind(without_beta)


def test_yaw_roll_gain_moves_the_rudders_with_the_roll_output():
    from ftfc_gym.aircraft.effectors import effector
    from ftfc_gym.envs.layout import observation_layout

    lay = observation_layout("attitude")
    cfg = dict(action_scale=0.5, action_mixing="axes", action_offset="previous")
    plain = ObservationActionTransform.from_layout(lay, TransformConfig(**cfg))
    ari = ObservationActionTransform.from_layout(lay, TransformConfig(**cfg, yaw_roll_gain=0.4))
    obs = {"last_action": np.zeros(len(ari.effectors)), "trim_action": np.zeros(len(ari.effectors))}
    u = np.array([0.5, -0.2, 0.1])
    diff = ari.env_action(u, obs) - plain.env_action(u, obs)
    for i, name in enumerate(ari.effectors):
        want = 0.5 * 0.4 * 0.5 if effector(name).group == "rudder" else 0.0
        assert diff[i] == pytest.approx(want, abs=1e-7), name
    # no roll output, no crossfeed; stored with the model and read back
    np.testing.assert_array_equal(ari.env_action([0.0, -0.2, 0.1], obs),
                                  plain.env_action([0.0, -0.2, 0.1], obs))
    back = ObservationActionTransform.from_dict(json.loads(json.dumps(ari.to_dict())))
    assert back.config.yaw_roll_gain == 0.4
    np.testing.assert_array_equal(back.bind(lay).env_action(u, obs), ari.env_action(u, obs))
    with pytest.raises(ValueError, match="needs action_mixing='axes'"):
        TransformConfig(yaw_roll_gain=0.4)
    for bad in (float("nan"), 11.0, True, "0.4"):
        with pytest.raises(ValueError, match="yaw_roll_gain"):
            TransformConfig(action_mixing="axes", yaw_roll_gain=bad)


def test_observation_channels_select_keys_and_channels_in_layout_order():
    from ftfc_gym.envs.layout import observation_layout

    lay = observation_layout("attitude")
    full = ObservationActionTransform.from_layout(lay, TransformConfig())
    sel = ("effectors", "state:r", "err_attitude", "state:p")
    t = ObservationActionTransform.from_layout(lay, TransformConfig(observation_channels=sel))
    want = [kc for kc in full.channels
            if kc[0] in ("effectors", "err_attitude") or kc in (("state", "p"), ("state", "r"))]
    assert list(t.channels) == want and t.size == 2 + 3 + len(lay.keys["effectors"])
    # the kept channels carry the full transform's scaling, value for value
    idx = [full.channels.index(kc) for kc in t.channels]
    rng = np.random.default_rng(0)
    obs = {k: rng.normal(size=len(v)) for k, v in lay.keys.items()}
    np.testing.assert_array_equal(t.observation(obs), full.observation(obs)[idx])
    # stored with the model as a JSON list and read back as the same selection
    back = ObservationActionTransform.from_dict(json.loads(json.dumps(t.to_dict())))
    assert back.config.observation_channels == sel and back.channels == t.channels
    old = full.to_dict()
    del old["config"]["observation_channels"]
    assert ObservationActionTransform.from_dict(old).config.observation_channels == ()
    # the wrapper takes the selection as a keyword (rl-zoo3's env_wrapper entries)
    env = ScaledObservationAction(gym.make("ftfc_gym/B747-AttitudeTracking-v1"),
                                  observation_channels=list(sel))
    mine = ObservationActionTransform.from_layout(env.unwrapped.layout,
                                                  TransformConfig(observation_channels=sel))
    assert env.observation_space.shape == (mine.size,) and env.channels == mine.channels
    assert {k for k, _ in env.channels} == {"state", "effectors", "err_attitude"}
    for bad, match in ((["nope"], "no observation key 'nope'"),
                       (["state:psi"], "has no channel 'psi'"),
                       (["state:p", "state:p"], "repeated"),
                       ("state:p", "sequence of observation keys"),
                       ([3], "sequence of observation keys")):
        with pytest.raises(ValueError, match=match):
            ScaledObservationAction(env.env, observation_channels=bad)


def test_scaled_keyword_is_checked():
    with pytest.raises(ValueError, match="scaled must be"):
        gym.make(RATE, scaled="yes")


# ----------------------------------------------------------------------------- training
@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("algo", list(ALGORITHMS))
def test_every_algorithm_and_backend_trains_saves_loads_and_predicts(tmp_path, algo, backend):
    out = tmp_path / f"{algo}-{backend}"
    model = _train(out, algo, backend, steps=128)
    assert model.is_file() and (out / "best.zip").is_file()
    with zipfile.ZipFile(model) as z:
        member = json.loads(z.read(MODEL_MEMBER))
    assert member["training"]["algorithm"] == algo
    assert member["training"]["backend"] == backend
    env = gym.make(RATE)
    try:
        policy = make_policy(f"{algo}:{model}", env)
        obs, _ = env.reset(seed=3)
        a1, _ = policy.predict(obs, deterministic=True)
        a2, _ = policy.predict(obs, deterministic=True)
        np.testing.assert_array_equal(a1, a2)
        assert env.action_space.contains(a1)
    finally:
        env.close()


@pytest.mark.slow
def test_training_resumes_from_its_checkpoint(tmp_path):
    out = tmp_path / "run"
    _train(out, steps=120)
    record = json.loads((out / "train.json").read_text())
    assert record["trained_timesteps"] == 120 and len(record["segments"]) == 1
    _train(out, steps=200)
    record = json.loads((out / "train.json").read_text())
    assert record["trained_timesteps"] == 200
    assert [s["start_step"] for s in record["segments"]] == [0, 120]
    # each segment says which processor ran it (a run can span machines, whose speeds differ)
    from ftfc_gym.evaluation.provenance import cpu_model

    assert [s["processor"] for s in record["segments"]] == [cpu_model()] * 2
    assert record["machine"]["processor"] == cpu_model()
    state = json.loads((out / "checkpoint" / "state.json").read_text())
    assert state["num_timesteps"] == 200
    assert (out / "checkpoint" / "replay_buffer.pkl").is_file()


@pytest.mark.slow
def test_a_run_checkpointed_before_a_new_transform_field_resumes(tmp_path):
    """Regression: a checkpoint whose record predates a TransformConfig field (action_mixing,
    action_expo, at their defaults) was refused as 'trained with other settings'."""
    out = tmp_path / "run"
    # the per-surface action of the earlier PPO file: both new fields at their defaults
    per_surface = [{"ftfc_gym.envs.wrappers.ScaledObservationAction": {
        "action_offset": "trim", "action_scale": 0.5, "obs_clip": 10.0}}]
    hp = {**TINY_PPO, "env_wrapper": per_surface}

    def run(steps):
        train("ppo", RATE, backend="sb3", scenario="random-rate", env_kwargs=SHORT,
              timesteps=steps, seed=1, out_dir=out, hyperparams=hp, eval_episodes=0,
              verbose=False)

    run(64)
    state_file = out / "checkpoint" / "state.json"
    state = json.loads(state_file.read_text())
    for key in ("action_mixing", "action_expo", "yaw_sideslip_gain", "observation_channels",
                "yaw_roll_gain"):
        del state["record"]["settings"]["transform"][key]
    state_file.write_text(json.dumps(state))
    run(128)
    assert json.loads((out / "train.json").read_text())["trained_timesteps"] == 128


@pytest.mark.slow
def test_a_run_resumes_from_another_checkout(tmp_path):
    """Regression: the hyperparameter file's location is not a setting (a run started in one
    checkout must resume in another)."""
    out = tmp_path / "run"
    _train(out, steps=80)
    state_file = out / "checkpoint" / "state.json"
    state = json.loads(state_file.read_text())
    state["record"]["settings"]["source"] = "/elsewhere/ftfc_gym/training/hyperparams/sac.yml"
    state_file.write_text(json.dumps(state))
    _train(out, steps=120)
    assert json.loads((out / "train.json").read_text())["trained_timesteps"] == 120


@pytest.mark.slow
def test_cli_train_runs_resumes_and_writes_the_run_folder(tmp_path):
    """``ftfc-gym train`` as documented (docs/rl-baselines.md), with a tiny budget."""
    out = tmp_path / "cli-run"
    args = ["train", "--algo", "sac", "--backend", "sbx", "--env", RATE, "--scenario",
            "random-rate", "--env-kwarg", "sensor_noise=true", "--env-kwarg",
            'turbulence="light"', "--env-kwarg", "duration_s=1.0",
            *[f"--hyperparam={k}={json.dumps(v)}" for k, v in TINY_OFF.items()],
            "--timesteps", "100", "--seed", "0", "--out", str(out), "--eval-every", "100",
            "--eval-episodes", "1", "--checkpoint-every", "50"]
    assert cli(args) == 0
    assert cli([*args[:args.index("--timesteps") + 1], "150",
                *args[args.index("--timesteps") + 2:]]) == 0
    record = json.loads((out / "train.json").read_text())
    assert record["trained_timesteps"] == 150 and len(record["segments"]) == 2
    assert json.loads((out / "curve.json").read_text())[0]["timesteps"] == 100
    assert (out / "best.zip").is_file()
    # regression: best.zip's own record lacked the segment that wrote it
    from ftfc_gym.controllers.rl.policy import read_model_member

    inner = read_model_member(out / "best.zip")["training"]
    assert inner["best_at_timesteps"] == 100
    assert [(s["start_step"], s["end_step"]) for s in inner["segments"]] == [(0, 100)]


@pytest.mark.slow
def test_resuming_with_other_settings_is_refused(tmp_path):
    out = tmp_path / "run"
    _train(out, steps=80)
    with pytest.raises(ValueError, match="other settings.*settings"):
        train("sac", RATE, scenario="random-rate", env_kwargs=SHORT, timesteps=160, seed=1,
              out_dir=out, hyperparams={**TINY_OFF, "gamma": 0.9}, eval_episodes=0,
              verbose=False)
    _train(out, steps=80, fresh=True)  # --fresh discards it


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["sbx", "sb3"])
def test_fine_tuning_starts_from_the_parent_with_its_new_learning_rate(tmp_path, backend):
    parent, child = tmp_path / "parent", tmp_path / "child"
    _train(parent, backend=backend, steps=120)
    hp = {**TINY_OFF, "learning_rate": 1e-5}
    train("sac", RATE, backend=backend, scenario="random-rate", env_kwargs=SHORT,
          timesteps=200, seed=1, out_dir=child, hyperparams=hp, checkpoint_every=100,
          eval_every=10_000, eval_episodes=0, init_from=parent, verbose=False)
    record = json.loads((child / "train.json").read_text())
    assert record["trained_timesteps"] == 200 and record["init_from"] == str(parent)
    assert [s["start_step"] for s in record["segments"]] == [0, 120]
    assert [s.get("run") for s in record["segments"]] == ["parent", None]
    assert record["init_record"]["trained_timesteps"] == 120
    assert "--init-from" in record["command"] and "learning_rate=1e-05" in record["command"]
    from ftfc_gym.controllers.rl.policy import algorithm_class

    model = algorithm_class("sac", backend).load(str(child / "checkpoint" / "model.zip"),
                                                 device="cpu")
    if backend == "sbx":
        rates = [float(model.policy.actor_state.opt_state.hyperparams["learning_rate"]),
                 float(model.policy.qf_state.opt_state.hyperparams["learning_rate"])]
    else:
        rates = [g["lr"] for o in (model.actor.optimizer, model.critic.optimizer)
                 for g in o.param_groups]
    assert rates and all(r == pytest.approx(1e-5) for r in rates)
    # it resumes as itself (not from the parent again)
    train("sac", RATE, backend=backend, scenario="random-rate", env_kwargs=SHORT,
          timesteps=260, seed=1, out_dir=child, hyperparams=hp, checkpoint_every=100,
          eval_every=10_000, eval_episodes=0, init_from=parent, verbose=False)
    record = json.loads((child / "train.json").read_text())
    assert [s["start_step"] for s in record["segments"]] == [0, 120, 200]


@pytest.mark.slow
def test_fine_tuning_refuses_other_settings_and_unfinished_parents(tmp_path):
    parent = tmp_path / "parent"
    _train(parent, steps=80)
    kw = dict(scenario="random-rate", env_kwargs=SHORT, seed=1, eval_episodes=0,
              verbose=False)
    with pytest.raises(ValueError, match=r"other settings.*settings.*only \['learning_rate'\]"):
        train("sac", RATE, timesteps=160, out_dir=tmp_path / "a", init_from=parent,
              hyperparams={**TINY_OFF, "gamma": 0.9}, **kw)
    with pytest.raises(ValueError, match="trained 80 steps already"):
        train("sac", RATE, timesteps=80, out_dir=tmp_path / "b", init_from=parent,
              hyperparams=TINY_OFF, **kw)
    with pytest.raises(ValueError, match="no run folder with a checkpoint"):
        train("sac", RATE, timesteps=160, out_dir=tmp_path / "c", init_from=tmp_path / "none",
              hyperparams=TINY_OFF, **kw)


@pytest.mark.slow
def test_resuming_a_fine_tuning_does_not_check_its_parent_again(tmp_path):
    """Regression: resuming a fine-tuning re-validated its parent, so once the parent had been
    trained past the fine-tuning's --timesteps (or was gone) the resume was refused."""
    parent, child = tmp_path / "parent", tmp_path / "child"
    _train(parent, steps=80)
    _train(child, steps=160, init_from=parent)
    _train(parent, steps=240)  # the parent trains on, past the fine-tuning's 200 below
    _train(child, steps=200, init_from=parent)
    record = json.loads((child / "train.json").read_text())
    assert [s["start_step"] for s in record["segments"]] == [0, 80, 160]
    assert record["init_record"]["trained_timesteps"] == 80  # the parent as it was
    import shutil

    shutil.rmtree(parent)  # or is gone
    _train(child, steps=240, init_from=parent)
    assert json.loads((child / "train.json").read_text())["trained_timesteps"] == 240
    # a fresh start does check it (before discarding the checkpoint)
    with pytest.raises(ValueError, match="no run folder with a checkpoint"):
        _train(child, steps=320, init_from=parent, fresh=True)
    assert (child / "checkpoint" / "state.json").is_file()


def test_hyperparameter_files_are_rl_zoo3_entries_for_every_id():
    import yaml

    from ftfc_gym.envs import ENV_IDS
    from ftfc_gym.training.hyperparams import hyperparams_file

    for algo in ALGORITHMS:
        table = yaml.safe_load(hyperparams_file(algo).read_text())
        assert set(table) == set(ENV_IDS)
        for env_id in ENV_IDS:
            s = load_settings(algo, env_id, "sb3" if algo == "ppo" else "sbx")
            assert s.policy == "MlpPolicy"
    with pytest.raises(ValueError, match="unknown sac .* hyperparameter.*valid keys"):
        load_settings("sac", RATE, overrides={"learning_rat": 1e-3})


@pytest.mark.slow
def test_rl_zoo3_trains_with_the_shipped_file(tmp_path, monkeypatch):
    import sys

    import yaml

    from ftfc_gym.training.hyperparams import hyperparams_file

    table = yaml.safe_load(hyperparams_file("sac").read_text())
    entry = {**table[RATE], **TINY_OFF, "n_timesteps": 200}
    conf = tmp_path / "sac.yml"
    conf.write_text(yaml.safe_dump({RATE: entry}))
    from rl_zoo3.train import train as zoo_train

    monkeypatch.setattr(sys, "argv", [
        "rl_zoo3.train", "--algo", "sac", "--env", RATE, "--gym-packages", "ftfc_gym",
        "-conf", str(conf), "-f", str(tmp_path / "logs"), "--eval-freq", "-1", "--seed", "0",
        "--env-kwargs", "duration_s:1.0", "-n", "200", "--log-interval", "-1"])
    zoo_train()
    models = list((tmp_path / "logs").rglob("*.zip"))
    assert models, "rl-zoo3 saved no model"
    env = gym.make(RATE)
    try:
        policy = make_policy(f"sac:{models[0]}", env)
        obs, _ = env.reset(seed=0)
        assert env.action_space.contains(policy.predict(obs)[0])
    finally:
        env.close()


# --------------------------------------------------------------------- one policy factory
@pytest.mark.slow
def test_cli_and_api_fly_the_same_checkpoint(sac_run, tmp_path):
    spec = f"sac:{sac_run / 'best.zip'}"
    out = tmp_path / "eval.json"
    assert cli(["evaluate", "--policy", spec, "--scenario", "nominal", "--json", str(out)]) == 0
    from ftfc_gym.evaluation import evaluate

    record, _ = evaluate(spec, scenario="nominal", progress=False)
    cli_nmae = json.loads(out.read_text())["episodes"][0]["metrics"]["nmae_mean"]
    assert cli_nmae == record["episodes"][0]["metrics"]["nmae_mean"]


@pytest.mark.slow
def test_an_axis_mixed_model_flies_through_the_factory(tmp_path):
    wrapper = [{"ftfc_gym.envs.wrappers.ScaledObservationAction": {
        "action_scale": 0.25, "action_mixing": "axes"}}]
    out = tmp_path / "axes"
    train("sac", RATE, backend="sbx", scenario="random-rate", env_kwargs=SHORT, timesteps=80,
          seed=1, out_dir=out, hyperparams={**TINY_OFF, "env_wrapper": wrapper},
          checkpoint_every=1000, eval_every=10_000, eval_episodes=0, verbose=False)
    env = gym.make(RATE)
    try:
        policy = make_policy(f"sac:{out / 'model.zip'}", env)
        assert policy.model.action_space.shape == (3,)
        obs, _ = env.reset(seed=0)
        action, _ = policy.predict(obs)
        assert action.shape == env.action_space.shape
    finally:
        env.close()


@pytest.mark.slow
def test_rl_policy_needs_no_state_in_a_plain_loop(sac_run):
    """The README's quick-start loop drops predict's state: actions must not drift."""
    env = gym.make(RATE)
    try:
        policy = make_policy(f"sac:{sac_run / 'best.zip'}", env)
        obs, _ = env.reset(seed=0)
        first, _ = policy.predict(obs)
        again, _ = policy.predict(obs, state=None)
        np.testing.assert_array_equal(first, again)
        for _ in range(20):
            action, _ = policy.predict(obs)
            obs, *_ = env.step(action)
        policy.reset()
    finally:
        env.close()


@pytest.mark.slow
@pytest.mark.parametrize("content,match", [
    (None, "no such checkpoint"),
    (b"", "empty file"),
    (b"not a zip at all", "not a zip file"),
    ("truncate", "not a zip file|corrupt"),
    ("random-zip", "not a Stable-Baselines3"),
])
def test_bad_checkpoints_fail_with_one_line_and_status_2(tmp_path, sac_run, capsys, content,
                                                         match):
    path = tmp_path / "model.zip"
    if content == "truncate":
        data = (sac_run / "best.zip").read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif content == "random-zip":
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("hello.txt", "hi")
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(CheckpointError, match=match):
        check_policy_spec(f"sac:{path}")
    assert cli(["evaluate", "--policy", f"sac:{path}", "--scenario", "nominal"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "Traceback" not in err[0]


@pytest.mark.slow
def test_a_checkpoint_of_another_algorithm_or_space_is_refused(sac_run, tmp_path):
    with pytest.raises(CheckpointError, match="a sac model, loaded as ppo"):
        check_policy_spec(f"ppo:{sac_run / 'best.zip'}")
    env = gym.make(RATE, fdi_mode="none")  # no FDI report: the model needs it
    try:
        with pytest.raises(CheckpointError, match="does not have"):
            make_policy(f"sac:{sac_run / 'best.zip'}", env)
    finally:
        env.close()
    d = tmp_path / "a_directory"
    d.mkdir()
    with pytest.raises(CheckpointError, match="is a directory"):
        check_policy_spec(f"sac:{d}")


@pytest.mark.slow
def test_rl_zoo3_normalized_checkpoints_are_refused(sac_run, tmp_path):
    run = tmp_path / "zoo"
    run.mkdir()
    (run / "model.zip").write_bytes((sac_run / "best.zip").read_bytes())
    (run / "vecnormalize.pkl").write_bytes(b"stats")
    with pytest.raises(CheckpointError, match="normalize: true"):
        check_policy_spec(f"sac:{run / 'model.zip'}")


def test_roll_axis_drives_ailerons_and_spoilers_the_same_way():
    """The flight spoilers are on the roll axis with the sign that rolls the aircraft the way
    the ailerons do (measured on the plant, not assumed), one wing's panels at a time."""
    from ftfc_gym.aircraft.effectors import effector

    env = gym.make(RATE, scenario="nominal", scaled={"action_scale": 0.3,
                                                    "action_mixing": "axes"})
    try:
        t = env.get_wrapper_attr("transform")
        raw = env.unwrapped
        groups = [effector(n).group for n in t.effectors]
        assert "spoiler" in groups
        roll_rate = {}
        for only in ("aileron", "spoiler"):
            env.reset(seed=0)
            trim = raw.trim_action()
            a = t.env_action(np.array([1.0, 0.0, 0.0]),
                             {"trim_action": trim, "last_action": trim})
            raised = {effector(n).side for n, g, x, x0 in zip(t.effectors, groups, a, trim,
                                                              strict=True)
                      if g == "spoiler" and x > x0}
            assert raised == {-1}  # one wing's spoilers, the other's stay retracted
            a = np.where([g in ("aileron", "spoiler") and g != only for g in groups], trim, a)
            for _ in range(25):
                obs, *_ = raw.step(a)
            roll_rate[only] = float(obs["state"][0])
        assert roll_rate["aileron"] < -1e-3 and roll_rate["spoiler"] < -1e-3, roll_rate
    finally:
        env.close()


def test_previous_offset_integrates_the_network_output_as_a_rate():
    from ftfc_gym.envs.layout import observation_layout

    lay = observation_layout("attitude")
    t = ObservationActionTransform.from_layout(
        lay, TransformConfig(action_offset="previous", action_scale=0.04))
    n = len(t.effectors)
    trim = np.linspace(-0.5, 0.5, n)
    obs = {"trim_action": trim, "last_action": trim.copy()}
    u = np.full(n, 0.5)
    for _ in range(10):  # the previous action is the observation's, so nothing is stored
        obs["last_action"] = t.env_action(u, obs)
    np.testing.assert_allclose(obs["last_action"], np.clip(trim + 10 * 0.04 * 0.5, -1, 1),
                               atol=1e-5)
    for _ in range(100):  # it stops at the end of travel and comes straight back from it
        obs["last_action"] = t.env_action(np.ones(n), obs)
    np.testing.assert_allclose(obs["last_action"], 1.0)
    back = t.env_action(-np.ones(n), obs)
    np.testing.assert_allclose(back, 1.0 - 0.04, atol=1e-6)
    assert ObservationActionTransform.from_dict(t.to_dict()).config.action_offset == "previous"
    with pytest.raises(ValueError, match="previous"):
        TransformConfig(action_offset="rate")
