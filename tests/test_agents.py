"""The shipped RL agents: every recipe is shipped with its card, loads from the package only,
flies identically through the CLI and the API, and reproduces the reference episode its card
states."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym.envs  # noqa: F401
from ftfc_gym.controllers.agents import (
    AGENTS,
    AGENTS_DIR,
    agent_path,
    shipped_agents,
    shipped_contract,
)
from ftfc_gym.controllers.registry import list_policies, make_policy
from ftfc_gym.evaluation.records import EvaluationJob
from ftfc_gym.evaluation.runner import run_episode

CARD_KEYS = {"name", "algorithm", "backend", "env_id", "scenario", "env_kwargs", "sees_fdi",
             "command", "training", "learning_curve", "evaluation", "quality_bars",
             "reference_episode", "checkpoint_timesteps"}


def _card(name: str) -> dict:
    return json.loads((AGENTS_DIR / name / "card.json").read_text())


def _card_env_kwargs(card: dict) -> dict:
    """The keywords that fly a card's reference episode: the plant its evaluation was flown
    on, then the card's own."""
    return {"plant_version": card["evaluation_plant"]["plant_version"],
            **card["reference_episode"]["env_kwargs"]}


def test_every_recipe_is_shipped_with_its_card():
    assert shipped_agents() == tuple(AGENTS)
    for name in AGENTS:
        folder = AGENTS_DIR / name
        for f in ("model.zip", "card.json", "card.md", "learning_curve.png"):
            assert (folder / f).is_file(), f"{name}: {f} missing"
        card = _card(name)
        assert CARD_KEYS <= set(card), CARD_KEYS - set(card)
        assert card["command"].startswith("ftfc-gym train ")
        # "a few MB at most"; the 128x128 SAC checkpoints with their optimiser
        # state compact to about 3.0 MB, the PPO one to 0.7 MB
        assert (folder / "model.zip").stat().st_size < 4_000_000, "agents stay a few MB"
        assert card["model_bytes"] == (folder / "model.zip").stat().st_size
        versions = card["training"]["versions"]
        assert versions["gymnasium"] != "not installed"


def test_list_says_which_agents_see_the_fdi_report():
    rows = {p["name"]: p for p in list_policies()}
    assert rows["sac-rate-faults"]["sees_fdi"] and not rows["sac-rate-faults-nofdi"]["sees_fdi"]


@pytest.mark.slow
@pytest.mark.parametrize("name", shipped_agents())
def test_agent_reproduces_its_cards_reference_episode(name):
    card = _card(name)
    ref = card["reference_episode"]
    rec = run_episode(EvaluationJob(policy=name, env_id=card["env_id"],
                                    scenario=ref["scenario"], seed=ref["seed"],
                                    env_kwargs=_card_env_kwargs(card)))
    assert math.isclose(rec.episode["metrics"]["nmae_mean"], ref["nmae_mean"], rel_tol=0,
                        abs_tol=1e-6)


@pytest.mark.parametrize("name", shipped_agents())
def test_agent_loads_from_the_package_and_is_deterministic(name):
    """By name a shipped agent flies its numpy actor: the same actions every time, and the
    checkpoint's own model's within float32 rounding (the model computes in float32)."""
    recipe = AGENTS[name]
    env = gym.make(recipe.env_id, **{k: v for k, v in recipe.env_kwargs.items()
                                     if k == "fdi_mode"}, **shipped_contract(name))
    try:
        by_name = make_policy(name, env)
        again = make_policy(name, env)
        by_path = make_policy(f"{recipe.algorithm}:{agent_path(name)}", env)
        assert by_name.config["training"]["inference"] == "numpy"
        assert "inference" not in by_path.config["training"]
        obs, _ = env.reset(seed=7)
        for _ in range(5):
            a, _ = by_name.predict(obs)
            np.testing.assert_array_equal(a, again.predict(obs)[0])
            np.testing.assert_allclose(a, by_path.predict(obs)[0], rtol=0, atol=2e-5)
            obs, *_ = env.step(a)
    finally:
        env.close()


def test_rate_faults_agent_beats_trim_hold_on_nominal_by_its_cards_margin():
    card = _card("sac-rate-faults")
    nominal = next(r for r in card["evaluation"] if r["scenario"] == "nominal")
    zero = card["zero_nominal_nmae"]
    rec = run_episode(EvaluationJob(policy="sac-rate-faults", env_id=card["env_id"],
                                    scenario="nominal", seed=0,
                                    env_kwargs=_card_env_kwargs(card)))
    zero_rec = run_episode(EvaluationJob(policy="zero", env_id=card["env_id"],
                                         scenario="nominal", seed=0,
                                         env_kwargs=_card_env_kwargs(card)))
    margin = zero - nominal["nmae_mean"]
    measured = zero_rec.episode["metrics"]["nmae_mean"] - rec.episode["metrics"]["nmae_mean"]
    assert margin > 0, f"the card says the agent does not beat zero ({margin:.4f})"
    assert measured > 0.5 * margin


def test_a_cards_command_pins_the_settings_the_agent_was_trained_with():
    """Regression: a card's command named only the recipe, so after the hyperparameter files
    changed (axis-mixed expo action) it would have trained something else than the agent."""
    import shlex

    from ftfc_gym.cli.train import parse_assignments
    from ftfc_gym.envs.scaling import TransformConfig
    from ftfc_gym.training.hyperparams import load_settings
    from ftfc_gym.training.model_cards import pinned_hyperparams

    recipe = AGENTS["sac-rate-nominal"]
    now = load_settings(recipe.algorithm, recipe.env_id, recipe.backend).to_dict()
    assert pinned_hyperparams(now, recipe) == []
    old = json.loads(json.dumps(now))
    old["transform"] = TransformConfig(action_scale=0.25).to_dict()
    old["kwargs"]["gamma"] = 0.98
    opts = pinned_hyperparams(old, recipe)
    values = parse_assignments(opts[1::2], "hyperparam")
    again = load_settings(recipe.algorithm, recipe.env_id, recipe.backend, values)
    assert again.transform == TransformConfig(action_scale=0.25)
    assert again.kwargs["gamma"] == 0.98
    # every shipped card's command parses and names the settings its agent was trained with
    for name in shipped_agents():
        card = json.loads((AGENTS_DIR / name / "card.json").read_text())
        args = shlex.split(card["command"])
        trained = card["training"]["settings"]
        pins = [args[i + 1] for i, a in enumerate(args) if a == "--hyperparam"]
        got = load_settings(AGENTS[name].algorithm, AGENTS[name].env_id, AGENTS[name].backend,
                            parse_assignments(pins, "hyperparam"))
        assert got.transform == TransformConfig.from_dict(trained["transform"]), name


def test_shipping_a_fine_tuned_run_is_refused_in_one_line_before_anything_is_copied(
        tmp_path, monkeypatch, capsys):
    """Cards of fine-tuned runs (``--init-from``) are not supported: the card's one command
    from scratch would not train what the run trained, so shipping one is refused (it wrote a
    wrong command once the recipe-level fine-tuning was removed)."""
    import ftfc_gym.training.model_cards as cards
    from ftfc_gym.cli.agents import main
    from ftfc_gym.training.hyperparams import load_settings

    recipe = AGENTS["sac-rate-nominal"]
    settings = load_settings(recipe.algorithm, recipe.env_id, recipe.backend,
                             recipe.hyperparams).to_dict()
    run, record = _run_folder(tmp_path, recipe.name, init_from=str(tmp_path / "parent"),
                              init_record={"trained_timesteps": 1000, "settings": settings})
    package = tmp_path / "package"
    package.mkdir()
    monkeypatch.setattr(cards, "AGENTS_DIR", package)  # the real package stays untouched
    with pytest.raises(ValueError, match="fine-tuned run.*cards of fine-tuned runs are not "
                                         "supported") as err:
        cards.ship_agent(recipe.name, run)
    assert str(run) in str(err.value) and "\n" not in str(err.value)
    assert not any(package.iterdir()), "nothing may be copied before the refusal"
    assert main(["ship", recipe.name, "--run", str(run)]) == 2
    out = capsys.readouterr().err.strip().splitlines()
    assert len(out) == 1 and "not supported" in out[0]
    # the same record without init_from gives one command from scratch
    del record["init_from"], record["init_record"]
    cmd = cards._card_command(recipe, record, run)
    assert "--init-from" not in cmd and "\n" not in cmd
    assert "--timesteps 1500" in cmd


def _ship_refused(tmp_path, monkeypatch, name, record, match):
    """Ship a run folder holding ``record`` as ``name``: refused matching ``match``, with
    nothing copied into the (patched) package folder."""
    import ftfc_gym.training.model_cards as cards

    run = tmp_path / "run"
    run.mkdir()
    (run / "best.zip").write_bytes(b"not read")
    (run / "train.json").write_text(json.dumps(record))
    package = tmp_path / "package"
    package.mkdir()
    monkeypatch.setattr(cards, "AGENTS_DIR", package)
    with pytest.raises(ValueError, match=match):
        cards.ship_agent(name, run)
    assert not any(package.iterdir()), "nothing may be copied before the refusal"


def test_shipping_a_run_trained_with_other_env_kwargs_is_refused(tmp_path, monkeypatch):
    """Regression: ``ship`` compared algorithm, back end, env ID and scenario, not the env
    keywords, so a run without the FDI report could ship as an agent that sees it."""
    recipe = AGENTS["sac-rate-faults"]
    record = {"algorithm": recipe.algorithm, "backend": recipe.backend, "env_id": recipe.env_id,
              "scenario": recipe.scenario, "trained_timesteps": 1500,
              "env_kwargs": {**recipe.env_kwargs, "fdi_mode": "none",
                             "scenario": recipe.scenario}}
    _ship_refused(tmp_path, monkeypatch, recipe.name, record,
                  r"trained with env kwargs .*'fdi_mode': 'none'.*the recipe of "
                  r"'sac-rate-faults' has")


def test_the_survival_bar_applies_to_every_fault_trained_rate_agent():
    from ftfc_gym.training.model_cards import _bars

    table = [{"scenario": "nominal", "nmae_mean": 0.02, "survived": 5, "held": 5,
              "episodes": 5},
             {"scenario": "rudder-hardover", "nmae_mean": 0.1, "survived": 2, "held": 2,
              "episodes": 3}]
    for name, recipe in AGENTS.items():
        bars = [b["bar"] for b in _bars(recipe, table, 0.1)]
        fault_trained = recipe.task == "rate" and recipe.scenario == "random-faults"
        assert any(b.startswith("survives") for b in bars) == fault_trained, name


def test_the_attitude_agent_is_held_to_the_8_percent_target_with_the_anchors_figure():
    from ftfc_gym.training.model_cards import _bars

    row = {"scenario": "nominal-attitude", "nmae_mean": 0.2539, "nmae_dvk_mean": 0.1114,
           "survived": 5, "held": 5, "episodes": 5}
    (bar,) = _bars(AGENTS["sac-attitude"], [row], None)
    assert bar["bar"] == "nMAE <= 8 % on nominal-attitude, mean over 5 seeds"
    assert not bar["met"]
    assert bar["measured"] == "25.39 %; 11.14 % under Dally & van Kampen's definition"
    (bar,) = _bars(AGENTS["sac-attitude"], [{**row, "nmae_mean": 0.079}], None)
    assert bar["met"]
    assert not [b for b in _bars(AGENTS["sac-rate-faults"], [row], None)
                if "nominal-attitude" in b["bar"]]  # a rate agent: not its bar


def test_the_attitude_agent_flies_at_the_control_step_it_was_trained_at():
    from ftfc_gym.controllers.agents import shipped_contract
    from ftfc_gym.controllers.rl.policy import CheckpointError

    contract = shipped_contract("sac-attitude")
    step = AGENTS["sac-attitude"].env_kwargs["control_dt"]
    assert contract["control_dt"] == step
    env = gym.make(AGENTS["sac-attitude"].env_id, duration_s=1.0, **contract)
    assert env.unwrapped.control_dt == step
    env.close()
    other = {k: v for k, v in contract.items() if k != "control_dt"}
    env = gym.make(AGENTS["sac-attitude"].env_id, duration_s=1.0, **other)
    try:
        with pytest.raises(CheckpointError, match="control step"):
            make_policy("sac-attitude", env)
    finally:
        env.close()


def _report(**passed: bool):
    from ftfc_gym.assessment.criteria import load_criteria
    from ftfc_gym.assessment.report import CriterionResult, Report

    category = {c.name: c.category for c in load_criteria()}
    return Report("rate", {}, tuple(CriterionResult(n, 0.0, 0.0, ok, "", category=category[n])
                                    for n, ok in passed.items()))


def test_an_episode_holds_only_without_termination_and_inside_the_envelope():
    from ftfc_gym.assessment.criteria import load_criteria
    from ftfc_gym.training.model_cards import kept_envelope

    env = {c.name for c in load_criteria() if c.category == "envelope"}
    assert {"bank_max", "pitch_max", "nz_max", "alpha_max"} <= env
    assert "tracking_nmae" not in env and "survived" not in env
    assert kept_envelope(_report(bank_max=True, tracking_nmae=False), terminated=False)
    # regression: ppo-rate-nofdi "survived" rudder-hardover at 63 deg bank and rolling
    assert not kept_envelope(_report(bank_max=False, tracking_nmae=True), terminated=False)
    assert not kept_envelope(_report(bank_max=True), terminated=True)


def test_the_survival_bar_is_missed_by_an_agent_that_survives_in_an_upset():
    from ftfc_gym.training.model_cards import _bars

    rows = [{"scenario": "nominal", "nmae_mean": 0.02, "survived": 5, "held": 5,
             "episodes": 5},
            {"scenario": "rudder-hardover", "nmae_mean": 0.26, "survived": 3, "held": 0,
             "episodes": 3},
            {"scenario": "hydraulic-loss-1-4", "nmae_mean": 0.05, "survived": 2, "held": 2,
             "episodes": 3}]
    bar = next(b for b in _bars(AGENTS["ppo-rate-nofdi"], rows, 0.1)
               if b["bar"].startswith("survives"))
    assert not bar["met"]
    assert bar["measured"] == ("departed in ['hydraulic-loss-1-4']; left the flight envelope in "
                               "['rudder-hardover']")
    held = [{**r, "survived": r["episodes"], "held": r["episodes"]} for r in rows]
    bar = next(b for b in _bars(AGENTS["ppo-rate-nofdi"], held, 0.1)
               if b["bar"].startswith("survives"))
    assert bar["met"] and bar["measured"] == "all held"


def test_refresh_rewrites_the_evaluation_and_keeps_the_training(tmp_path, monkeypatch):
    import shutil

    from ftfc_gym.training import model_cards as cards

    name = "ppo-rate-nofdi"
    shutil.copytree(AGENTS_DIR / name, tmp_path / name)
    before = _card(name)
    new = {"evaluation": [{"scenario": "nominal", "episodes": 5, "passed": 4, "survived": 5,
                           "held": 5, "nmae_mean": 0.02, "nmae_worst": 0.03}],
           "evaluation_seeds": [0, 1, 2], "zero_nominal_nmae": 0.1, "quality_bars": [],
           "reference_episode": before["reference_episode"]}
    calls = []
    monkeypatch.setattr(cards, "AGENTS_DIR", tmp_path)
    monkeypatch.setattr(cards, "_evaluation",
                        lambda n, seeds, sc, workers: calls.append((n, seeds)) or new)
    cards.refresh_card(name, workers=1)
    after = json.loads((tmp_path / name / "card.json").read_text())
    assert calls == [(name, tuple(before["evaluation_seeds"]))]
    assert after["evaluation"] == new["evaluation"]
    assert after["training"] == before["training"] and after["command"] == before["command"]
    md = (tmp_path / name / "card.md").read_text()
    assert "| scenario | passed | survived | held |" in md and "| nominal | 4/5 | 5/5 | 5/5 |" in md
    with pytest.raises(ValueError, match="no shipped agent 'nosuch'"):
        cards.refresh_card("nosuch")


def test_card_lists_segments_and_says_when_they_ran_different_code():
    from ftfc_gym.training.model_cards import _segments_markdown

    old = {"segment": 0, "start_step": 0, "end_step": 100, "wall_s": 120.0}
    a = {"segment": 1, "start_step": 100, "end_step": 200, "wall_s": 60.0,
         "code": {"revision": "a" * 40, "dirty": False}}
    b = {**a, "segment": 2, "start_step": 200, "end_step": 300,
         "code": {"revision": "b" * 40, "dirty": True}}
    one = "\n".join(_segments_markdown([a]))
    assert "`aaaaaaaaaa`" in one and "different code" not in one
    mixed = "\n".join(_segments_markdown([old, a, b]))
    assert "| 0 | 0-100 | 2 min | not recorded |" in mixed
    assert "`bbbbbbbbbb` (uncommitted changes)" in mixed
    assert "different code" in mixed


def test_card_table_is_the_same_with_two_workers():
    from ftfc_gym.training.model_cards import evaluate_agent_table

    args = ("zero", "ftfc_gym/B747-RateTracking-v1", "rate", None, (0, 1), ["aileron-stuck"])
    one = evaluate_agent_table(*args, workers=1)
    two = evaluate_agent_table(*args, workers=2)
    assert one == two
    assert one[0]["episodes"] == 2 and one[0]["nmae_mean"] > 0.0


@pytest.mark.parametrize("argv", [["ship", "nosuch", "--run", "x"],
                                  ["ship", "ppo-rate", "--run", "/nonexistent"],
                                  ["ship", "ppo-rate", "--run", "x", "--workers", "0"],
                                  ["train", "--agents", "nosuch", "--stages", "100"],
                                  ["train", "--agents", "ppo-rate", "--stages", "abc"],
                                  ["train", "--agents", "ppo-rate", "--stages", ","],
                                  ["refresh", "nosuch"], ["refresh", ","],
                                  ["refresh", "ppo-rate", "--workers", "0"]])
def test_agents_cli_bad_input_is_one_line_and_status_2(argv, capsys):
    # regression: these raised a traceback
    from ftfc_gym.cli.agents import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "error:" in err


def _record(recipe, settings, steps=1500):
    return {"algorithm": recipe.algorithm, "backend": recipe.backend, "env_id": recipe.env_id,
            "scenario": recipe.scenario, "trained_timesteps": steps, "settings": settings,
            "env_kwargs": {**recipe.env_kwargs, "scenario": recipe.scenario}}


def test_a_recipes_hyperparams_reach_its_command_and_its_card_once(tmp_path):
    import dataclasses
    import shlex

    import ftfc_gym.training.model_cards as cards
    from ftfc_gym.cli.train import parse_assignments
    from ftfc_gym.training.agents import recipe_command
    from ftfc_gym.training.hyperparams import load_settings

    over = {"learning_rate": "lin_3e-4", "policy_kwargs": {"net_arch": [64, 64]}}
    recipe = dataclasses.replace(AGENTS["sac-rate-faults"], hyperparams=over)
    cmd = recipe_command(recipe, tmp_path / "run")
    pins = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--hyperparam"]
    assert parse_assignments(pins, "hyperparam") == over
    trained = load_settings(recipe.algorithm, recipe.env_id, recipe.backend, over).to_dict()
    card = shlex.split(cards._card_command(recipe, _record(recipe, trained), tmp_path / "run"))
    pins = [card[i + 1] for i, a in enumerate(card) if a == "--hyperparam"]
    keys = [p.partition("=")[0] for p in pins]
    assert sorted(keys) == sorted(set(keys)) == ["learning_rate", "policy_kwargs"]
    again = load_settings(recipe.algorithm, recipe.env_id, recipe.backend,
                          parse_assignments(pins, "hyperparam"))
    assert again.to_dict()["kwargs"] == trained["kwargs"]


def test_shipping_a_run_trained_with_other_hyperparams_than_its_recipe_is_refused(
        tmp_path, monkeypatch):
    """The ship check compared the env keywords, not the hyperparameters: a run trained with
    a ``--hyperparam`` the recipe does not give could ship under the recipe's name, and
    ``agents train`` would then train something else than the card's agent."""
    from ftfc_gym.training.hyperparams import load_settings

    recipe = AGENTS["sac-rate-nominal"]
    settings = load_settings(recipe.algorithm, recipe.env_id, recipe.backend,
                             {**recipe.hyperparams, "gamma": 0.98}).to_dict()
    _ship_refused(tmp_path, monkeypatch, recipe.name, _record(recipe, settings),
                  r"other hyperparameters than the recipe of 'sac-rate-nominal' "
                  r"\(gamma: run 0.98, recipe 0.99\)")


def test_every_shipped_agent_was_trained_with_its_recipes_settings():
    """``agents train`` runs the recipe's command: it trains the card's agent only if the
    recipe (the package's file plus the recipe's ``hyperparams``) is what the run trained."""
    from pathlib import Path

    from ftfc_gym.training.model_cards import _check_recipe_settings

    for name in shipped_agents():
        _check_recipe_settings(name, AGENTS[name], _card(name)["training"], Path(name))


def test_every_shipped_agent_was_trained_with_its_recipes_env_kwargs():
    """A recipe whose env keywords (noise, FDI mode, reward) changed without a new run being
    shipped would train something else than its card's agent."""
    from pathlib import Path

    from ftfc_gym.training.model_cards import _check_recipe_env_kwargs

    for name in shipped_agents():
        card = _card(name)
        _check_recipe_env_kwargs(name, AGENTS[name], card["training"], Path(name))
        trained = {k: v for k, v in card["training"]["env_kwargs"].items() if k != "scenario"}
        assert trained == json.loads(json.dumps(dict(AGENTS[name].env_kwargs))), name
        assert card["env_kwargs"] == trained, name


def test_the_rate_recipes_reward_weighs_small_errors_three_times_and_never_pays_to_die():
    """The rate-task SAC recipes' two-scale tracking reward against the env's default: three
    times the cost per deg/s below 1 deg/s, half between 1 and 5, the same worst step."""
    from ftfc_gym.envs.rewards import DEFAULT_REWARD, StepData, resolve_reward

    terms = resolve_reward(AGENTS["sac-rate-faults"].env_kwargs["reward"])

    def step_reward(spec, err_deg_s: float, action_jump: float = 0.0) -> float:
        data = StepData(("p", "q", "r"), 3)
        fns = [t.bind(data) for t in spec]
        data.err_values = [math.radians(err_deg_s)] * 3
        data.action_values = [action_jump - 1.0] * 3
        data.prev_action_values = [-1.0] * 3
        return sum(f() for f in fns)

    def slope(spec, lo: float, hi: float) -> float:
        return (step_reward(spec, lo) - step_reward(spec, hi)) / (hi - lo)

    assert slope(terms, 0.1, 0.5) == pytest.approx(3 * slope(DEFAULT_REWARD, 0.1, 0.5))
    assert slope(terms, 2.0, 4.0) == pytest.approx(0.5 * slope(DEFAULT_REWARD, 2.0, 4.0))
    worst = step_reward(terms, 90.0, action_jump=2.0)
    assert worst == pytest.approx(step_reward(DEFAULT_REWARD, 90.0, action_jump=2.0))
    assert worst == pytest.approx(-0.1)  # survival 1 - tracking 1 - control rate 0.1


def test_the_card_names_the_training_reward():
    from ftfc_gym.training.model_cards import _reward_markdown

    assert _reward_markdown({"sensor_noise": True}).startswith("the env's default")
    text = _reward_markdown(AGENTS["sac-rate-faults"].env_kwargs)
    assert text == ("survival 1; tracking_error 0.5; tracking_fine 0.5 (scales p 1, q 1, r 1); "
                    "control_rate 0.1")


def test_the_queue_trains_each_recipe_stage_by_stage_capped_at_its_budget(tmp_path,
                                                                          monkeypatch, capsys):
    import subprocess

    from ftfc_gym.cli.agents import main

    calls = []
    monkeypatch.setattr(subprocess, "call", lambda cmd: calls.append(cmd) or 0)
    assert main(["train", "--agents", "ppo-rate,sac-attitude", "--stages", "1000,5000000",
                 "--root", str(tmp_path), "--checkpoint-every", "500"]) == 0
    runs = [(c[c.index("--out") + 1], int(c[c.index("--timesteps") + 1])) for c in calls]
    assert runs == [(str(tmp_path / "ppo-rate"), 1000), (str(tmp_path / "sac-attitude"), 1000),
                    (str(tmp_path / "ppo-rate"), AGENTS["ppo-rate"].timesteps),
                    (str(tmp_path / "sac-attitude"), AGENTS["sac-attitude"].timesteps)]
    assert all(c[-2:] == ["--checkpoint-every", "500"] for c in calls)
    assert capsys.readouterr().out.count("[queue] ftfc-gym train ") == 4


@pytest.mark.parametrize("stages", [[], [0], [1.5], [True]])
def test_the_queue_refuses_a_bad_stage_before_anything_trains(stages, monkeypatch):
    import subprocess

    from ftfc_gym.training.agents import run_queue

    monkeypatch.setattr(subprocess, "call", lambda cmd: pytest.fail("trained"))
    with pytest.raises(ValueError, match="stage"):
        run_queue(["ppo-rate"], stages, "unused")


def test_the_agents_command_line_runs_as_a_module():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "ftfc_gym.cli.agents", "table"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    rows = [line for line in done.stdout.splitlines() if line.startswith("| [")]
    assert [r.split("]")[0][3:] for r in rows] == list(shipped_agents())


def test_a_shipped_model_flies_the_contract_its_card_records(tmp_path, monkeypatch):
    """The contract comes from the model's card, so a recipe can move on to plant v1 while the
    model shipped from its older training still flies the v0 contract it was trained on."""
    import ftfc_gym.controllers.agents as agents_mod
    from ftfc_gym.controllers.agents import V0_CONTRACT

    name = "sac-rate-faults"
    folder = tmp_path / name
    folder.mkdir()
    monkeypatch.setattr(agents_mod, "AGENTS_DIR", tmp_path)
    assert shipped_contract(name) == {}  # nothing shipped: the recipe's defaults
    (folder / "model.zip").write_bytes(b"")
    with pytest.raises(ValueError, match="card.json"):
        shipped_contract(name)
    (folder / "card.json").write_text(json.dumps({"plant_version": "v0", "env_kwargs": {}}))
    assert shipped_contract(name) == dict(V0_CONTRACT)
    (folder / "card.json").write_text(json.dumps(
        {"plant_version": "v1", "env_kwargs": {"effectors": "paper", "sensor_noise": True}}))
    assert shipped_contract(name) == {"effectors": "paper"}


def test_a_card_command_pins_the_caps_its_run_trained_with():
    from ftfc_gym.cli.train import parse_assignments
    from ftfc_gym.training.hyperparams import load_settings
    from ftfc_gym.training.model_cards import pinned_hyperparams

    recipe = AGENTS["sac-attitude"]
    caps = {"temporal": 400.0, "spatial": 400.0, "sigma": 0.05}
    trained = load_settings(recipe.algorithm, recipe.env_id, recipe.backend,
                            {"caps": caps}).to_dict()
    opts = pinned_hyperparams(trained, recipe)
    assert parse_assignments(opts[1::2], "hyperparam") == {"caps": caps}
    plain = load_settings(recipe.algorithm, recipe.env_id, recipe.backend).to_dict()
    assert pinned_hyperparams(plain, recipe) == []


def _run_folder(tmp_path, name, model=b"not read", **extra):
    """A run folder of agent ``name``'s recipe (the model file unread) whose ``train.json``
    holds the recipe's record with ``extra`` on top: ``(folder, record)``."""
    from ftfc_gym.training.hyperparams import load_settings

    recipe = AGENTS[name]
    run = tmp_path / "run"
    run.mkdir()
    (run / "best.zip").write_bytes(model)
    settings = load_settings(recipe.algorithm, recipe.env_id, recipe.backend,
                             recipe.hyperparams).to_dict()
    record = {"algorithm": recipe.algorithm, "backend": recipe.backend, "env_id": recipe.env_id,
              "scenario": recipe.scenario, "trained_timesteps": 1500, "settings": settings,
              "env_kwargs": {**recipe.env_kwargs, "scenario": recipe.scenario}, **extra}
    (run / "train.json").write_text(json.dumps(record))
    return run, record


@pytest.mark.parametrize("evaluation_fails", [False, True])
def test_shipping_evaluates_the_new_model_with_its_own_contract_and_restores_on_failure(
        tmp_path, monkeypatch, evaluation_fails):
    """Regression: shipping a plant-v1 run over an agent whose card said v0 evaluated the new
    model with the old card's contract (the paper's 11 surfaces), every episode failed, and
    the package was left with the new model beside the old card; and the numpy actor the
    evaluation flies was the old model's."""
    import ftfc_gym.controllers.agents as agents
    import ftfc_gym.training.model_cards as cards
    from ftfc_gym.controllers.agents import V0_CONTRACT, shipped_contract

    name = "sac-rate-faults"
    run, _ = _run_folder(tmp_path, name, b"the new model", plant_version="v1",
                         observation_regime="sensors")
    package = tmp_path / "package"
    (package / name).mkdir(parents=True)
    old = {"model.zip": b"the old model", "actor.npz": b"the old actor",
           "card.json": json.dumps({"name": name, "plant_version": "v0"}).encode(),
           "card.md": b"# old card"}
    for fname, data in old.items():
        (package / name / fname).write_bytes(data)
    monkeypatch.setattr(cards, "AGENTS_DIR", package)
    monkeypatch.setattr(agents, "AGENTS_DIR", package)
    monkeypatch.setattr(cards, "compact_model_zip", lambda path, replace=None: None)
    monkeypatch.setattr(cards, "_portable_member", lambda model_zip, run, name: {})
    monkeypatch.setattr(cards, "read_model_member", lambda path: {})
    monkeypatch.setattr(cards, "_write_actor", lambda folder, algorithm: (
        folder / "actor.npz").write_bytes(b"the new actor"))
    assert shipped_contract(name) == dict(V0_CONTRACT)
    seen = []

    def evaluation(agent, seeds, scenarios, workers):
        seen.append(shipped_contract(agent))
        if evaluation_fails:
            raise RuntimeError("every episode failed")
        return {"evaluation": [], "evaluation_plant": {}}

    monkeypatch.setattr(cards, "_evaluation", evaluation)
    monkeypatch.setattr(cards, "_write_card", lambda folder, card: (folder / "card.json")
                        .write_text(json.dumps(cards.jsonable(card))))
    if evaluation_fails:
        with pytest.raises(RuntimeError, match="every episode failed"):
            cards.ship_agent(name, run)
        files = {p.name: p.read_bytes() for p in (package / name).iterdir()}
        assert files == old  # the previous model and card, nothing added
    else:
        cards.ship_agent(name, run)
        assert (package / name / "model.zip").read_bytes() == b"the new model"
        assert (package / name / "actor.npz").read_bytes() == b"the new actor"
        assert json.loads((package / name / "card.json").read_text())["plant_version"] == "v1"
    assert seen == [{}]  # the v1 run's contract: the envs' defaults, not the v0 one


def test_the_agents_table_names_each_agents_plant_and_the_docs_hold_it_as_generated():
    from pathlib import Path

    from ftfc_gym.controllers.agents import shipped_agents
    from ftfc_gym.training.agents import agents_table

    table = agents_table()
    for name in shipped_agents():
        card = json.loads((AGENTS_DIR / name / "card.json").read_text())
        row = next(line for line in table.splitlines() if line.startswith(f"| [{name}]"))
        assert f"| plant {card.get('plant_version', 'v0')} |" in row, row
    marker = "<!-- agents: generated by ftfc-gym agents table -->"
    doc = (Path(__file__).parents[1] / "docs" / "rl-baselines.md").read_text()
    assert doc.split(marker)[1].strip() == table.strip(), "regenerate: ftfc-gym agents table"


def test_a_shipped_record_names_the_cards_folder_not_the_run_folder(tmp_path):
    """Regression: a run trained with ``--out`` an absolute folder shipped that folder in its
    card's training record and in the model's own record."""
    import zipfile

    import ftfc_gym.training.model_cards as cards
    from ftfc_gym.controllers.rl.policy import MODEL_MEMBER

    run = tmp_path / "runs" / "rate"
    record = {"command": f"ftfc-gym train --out {run} --seed 0",
              "segments": [{"out": str(run.resolve())}], "timesteps": 5}
    portable = cards._portable(record, run, "sac-rate-faults")
    assert portable == {"command": "ftfc-gym train --out results/agents/sac-rate-faults --seed 0",
                        "segments": [{"out": "results/agents/sac-rate-faults"}], "timesteps": 5}
    model = tmp_path / "model.zip"
    with zipfile.ZipFile(model, "w") as archive:
        archive.writestr("data", "weights")
        archive.writestr(MODEL_MEMBER, json.dumps({"training": record}))
    cards.compact_model_zip(model, cards._portable_member(model, run, "sac-rate-faults"))
    with zipfile.ZipFile(model) as archive:
        assert archive.read("data") == b"weights"
        assert json.loads(archive.read(MODEL_MEMBER)) == {"training": portable}


def test_an_agent_card_gives_its_contract_a_v0_card_the_v0_contract(tmp_path, monkeypatch):
    """Every shipped agent is on plant v1, so the v0 branch is tested on a card written here:
    a v0 card (or one that names no plant) flies the paper's surfaces and the privileged
    observation; a v1 card its own contract keys and nothing else of its keywords."""
    import ftfc_gym.controllers.agents as agents

    monkeypatch.setattr(agents, "AGENTS_DIR", tmp_path)
    folder = tmp_path / "sac-attitude"
    folder.mkdir()
    (folder / "model.zip").write_bytes(b"")
    for card, contract in (
            ({"plant_version": "v0"}, dict(agents.V0_CONTRACT)),
            ({}, dict(agents.V0_CONTRACT)),
            ({"plant_version": "v1", "env_kwargs": {"control_dt": 0.1, "sensor_noise": True}},
             {"control_dt": 0.1}),
            ({"plant_version": "v1"}, {})):
        (folder / "card.json").write_text(json.dumps(card))
        assert agents.shipped_contract("sac-attitude") == contract
    (folder / "card.json").unlink()
    with pytest.raises(ValueError, match="shipped without its card.json"):
        agents.shipped_contract("sac-attitude")
