"""A policy spec is parsed once into a frozen, typed spec, and each kind goes to its own check
and its own loader: built-in controllers, shipped agents, checkpoints and user objects."""

from __future__ import annotations

import dataclasses
import shutil

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym
import ftfc_gym.envs  # noqa: F401  registers the IDs
from ftfc_gym.controllers import policy_spec, registry
from ftfc_gym.controllers.agents import AGENTS, agent_path, shipped_contract
from ftfc_gym.controllers.policy_spec import (
    BUILTINS,
    POLICY_NAMES,
    AgentSpec,
    BuiltinSpec,
    CheckpointSpec,
    ObjectSpec,
    PolicyKind,
    PolicySpec,
    UnknownPolicyError,
    parse_policy_spec,
)
from ftfc_gym.controllers.registry import check_policy_spec, make_policy, policy_file
from ftfc_gym.controllers.rl.policy import ALGORITHMS, RLPolicy
from ftfc_gym.evaluation.policies import policy_configuration
from ftfc_gym.evaluation.provenance import policy_fingerprint

RATE = "ftfc_gym/B747-RateTracking-v1"
AGENT = "sac-rate-faults"

FORMS = [
    ("ndi-mpc", BuiltinSpec, PolicyKind.BUILTIN, "ndi-mpc"),
    (AGENT, AgentSpec, PolicyKind.AGENT, AGENT),
    ("sac:runs/a/best.zip", CheckpointSpec, PolicyKind.CHECKPOINT, "sac:best.zip"),
    ("PPO:runs/b.zip", CheckpointSpec, PolicyKind.CHECKPOINT, "ppo:b.zip"),
    ("my_policies:factories.make", ObjectSpec, PolicyKind.OBJECT,
     "my_policies:factories.make"),
]


@pytest.fixture
def rate_env():
    env = gym.make(RATE, duration_s=1.0, **shipped_contract(AGENT))  # the agent's contract
    yield env
    env.close()


@pytest.fixture
def fresh_parse(monkeypatch):
    """The texts the parser really reads (cache misses) from here on."""
    seen: list[str] = []
    real = policy_spec._parse_text

    def counting(text):
        seen.append(text)
        return real(text)

    policy_spec._parse_once.cache_clear()
    monkeypatch.setattr(policy_spec, "_parse_text", counting)
    yield seen
    policy_spec._parse_once.cache_clear()


# ------------------------------------------------------------------------------ the parse
@pytest.mark.parametrize("text,cls,kind,label", FORMS)
def test_each_form_parses_into_its_frozen_kind(text, cls, kind, label):
    spec = parse_policy_spec(text)
    assert type(spec) is cls and isinstance(spec, PolicySpec)
    assert spec.kind is kind and spec.kind == kind.value and spec.label == label
    assert spec.text == text
    assert parse_policy_spec(spec) is spec  # a parsed spec passes through
    assert parse_policy_spec(f"  {text} ") == spec
    field = dataclasses.fields(spec)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(spec, field, "other")


def test_the_parts_of_each_kind():
    ckpt = parse_policy_spec("TQC:runs/x")
    assert (ckpt.algorithm, ckpt.path, ckpt.text) == ("tqc", "runs/x", "TQC:runs/x")
    assert CheckpointSpec("td3", "m.zip").text == "td3:m.zip"
    obj = parse_policy_spec("pkg.mod:obj.attr")
    assert (obj.module, obj.attribute) == ("pkg.mod", "obj.attr")
    agent = parse_policy_spec(AGENT)
    assert agent.recipe is AGENTS[AGENT] and agent.algorithm == "sac"
    assert agent.path == agent_path(AGENT)
    assert parse_policy_spec("zero").controller is BUILTINS["zero"]
    assert POLICY_NAMES == (*BUILTINS, *AGENTS)


@pytest.mark.parametrize("make,words", [
    (lambda: parse_policy_spec(""), ["empty policy spec", "ndi-mpc", "module:attribute"]),
    (lambda: parse_policy_spec(5), ["got int 5", "sac:PATH"]),
    (lambda: parse_policy_spec("sac:"), ["'sac:'", "checkpoint path"]),
    (lambda: parse_policy_spec("ndi-mcp"), ["'ndi-mcp'", "valid policies", "Did you mean"]),
    (lambda: BuiltinSpec("pid"), ["'pid'", "ndi-mpc", "conventional"]),
    (lambda: AgentSpec("sac-x"), ["'sac-x'", AGENT]),
    (lambda: CheckpointSpec("a2c", "m.zip"), ["'a2c'", *ALGORITHMS]),
    (lambda: ObjectSpec("", "Policy"), ["':Policy'", "module:attribute"]),
])
def test_a_bad_spec_names_the_value_and_the_valid_choices(make, words):
    with pytest.raises(UnknownPolicyError) as info:
        make()
    for word in words:
        assert word in str(info.value)


def test_the_builtin_table_names_importable_policy_classes():
    import importlib

    for name, controller in BUILTINS.items():
        module, _, cls = controller.policy_class.partition(":")
        assert callable(getattr(importlib.import_module(module), cls).from_env), name
        assert controller.description, name


# ------------------------------------------------------------------------ one parse per call
def test_a_spec_is_parsed_once_per_evaluate_call(fresh_parse, tmp_path):
    """The checks, the episode's loader, its provenance record and the store's key all use
    the one parse."""
    record, records = ftfc_gym.evaluate("zero", scenario="nominal", workers=1, progress=False,
                                        env_kwargs={"duration_s": 1.0}, results_dir=tmp_path)
    assert fresh_parse == ["zero"]
    assert records[0].provenance["policy"]["kind"] == "builtin"


def test_a_spec_is_parsed_once_per_cli_evaluate(fresh_parse, capsys):
    from ftfc_gym.cli.main import main

    assert main(["evaluate", "--policy", "zero", "--scenario", "nominal", "--workers", "1"]) == 0
    assert fresh_parse == ["zero"]
    assert "zero seed 0" in capsys.readouterr().out


# ------------------------------------------------------------------- one loader per kind
@pytest.mark.parametrize("text,cls,kind,label", FORMS)
def test_each_kind_goes_to_its_own_loader(monkeypatch, text, cls, kind, label):
    called: list[tuple[str, object]] = []
    for name in ("_load_builtin", "_load_agent", "_load_checkpoint", "_load_object"):
        monkeypatch.setattr(registry, name,
                            lambda spec, env, config, name=name: called.append((name, spec)))
    make_policy(text, env=None)
    loader = {BuiltinSpec: "_load_builtin", AgentSpec: "_load_agent",
              CheckpointSpec: "_load_checkpoint", ObjectSpec: "_load_object"}[cls]
    assert called == [(loader, parse_policy_spec(text))]


@pytest.mark.parametrize("text,cls,kind,label", FORMS)
def test_each_kind_goes_to_its_own_check(monkeypatch, text, cls, kind, label):
    called: list[tuple[str, object]] = []
    monkeypatch.setattr(registry, "_checked_model", lambda spec: called.append(("model", spec)))
    monkeypatch.setattr(registry, "_import_object", lambda spec: called.append(("object", spec)))
    assert check_policy_spec(text) is parse_policy_spec(text)
    want = {BuiltinSpec: [], AgentSpec: ["model"], CheckpointSpec: ["model"],
            ObjectSpec: ["object"]}[cls]
    assert [c[0] for c in called] == want
    assert all(c[1] is parse_policy_spec(text) for c in called)


def test_every_kind_builds_its_policy(rate_env, tmp_path):
    from ftfc_gym.controllers.baselines import ZeroPolicy

    assert type(make_policy("zero", rate_env)) is ZeroPolicy
    assert type(make_policy("ftfc_gym.controllers.baselines:ZeroPolicy", rate_env)) is ZeroPolicy
    agent = make_policy(AGENT, rate_env)
    shutil.copy(agent_path(AGENT), tmp_path / "model.zip")
    own = make_policy(f"sac:{tmp_path / 'model'}", rate_env)  # ".zip" may be left off
    assert type(agent) is RLPolicy and type(own) is RLPolicy
    obs, _ = rate_env.reset(seed=0)
    # by name the numpy actor, by path the SBX model: equal within float32 rounding
    np.testing.assert_allclose(agent.predict(obs)[0], own.predict(obs)[0], rtol=0, atol=2e-5)
    with pytest.raises(ValueError, match="trained model: it takes no configuration"):
        make_policy(AGENT, rate_env, {"horizon": 3})


def test_loading_a_checkpoint_checks_its_file_once(monkeypatch, rate_env):
    checks: list[str] = []
    real = registry.check_checkpoint

    def counting(algorithm, path):
        checks.append(algorithm)
        return real(algorithm, path)

    monkeypatch.setattr(registry, "check_checkpoint", counting)
    make_policy(AGENT, rate_env)
    assert checks == ["sac"]


def test_a_missing_agent_file_names_the_shipped_ones(monkeypatch, tmp_path):
    missing = tmp_path / "absent.zip"
    monkeypatch.setattr(AgentSpec, "path", property(lambda self: missing))
    with pytest.raises(UnknownPolicyError, match=f"agent '{AGENT}' is not shipped.*shipped"):
        check_policy_spec(AGENT)


# ------------------------------------------------------------------ files and provenance
def test_policy_file_is_the_agents_or_the_checkpoints(tmp_path):
    (tmp_path / "m.zip").write_bytes(b"x")
    assert policy_file(AGENT) == agent_path(AGENT)
    assert policy_file(f"td3:{tmp_path / 'm'}") == tmp_path / "m.zip"
    assert policy_file("zero") is None and policy_file("pkg:obj") is None


@pytest.mark.parametrize("algorithm", list(ALGORITHMS))
def test_every_algorithms_checkpoint_is_fingerprinted(tmp_path, algorithm):
    """Regression: only sac, ppo and td3 checkpoints were fingerprinted, so a tqc or crossq
    file replaced at the same path kept its stored episodes."""
    from ftfc_gym.evaluation.records import EvaluationJob
    from ftfc_gym.evaluation.store import ResultStore

    path = tmp_path / "model.zip"
    path.write_bytes(b"first model")
    spec = f"{algorithm.upper()}:{path}"
    job = EvaluationJob(spec, RATE)
    store = ResultStore(tmp_path)
    first, first_file = policy_fingerprint(spec), store.path(job)
    assert len(first) == 16
    path.write_bytes(b"second model")
    assert policy_fingerprint(spec) not in ("", first)
    assert store.path(job) != first_file


def test_fingerprints_of_the_other_kinds():
    assert policy_fingerprint("zero") == "" and policy_fingerprint(AGENT) == ""
    assert len(policy_fingerprint("ftfc_gym.controllers.baselines:ZeroPolicy")) == 16
    assert policy_fingerprint("no_such_module_xyz:Policy") == ""
    assert policy_fingerprint("ndi-mcp") == ""  # no spec: nothing to fingerprint


@pytest.mark.parametrize("name", ["sac-rate-faults", "sac-rate-faults-nofdi"])
def test_an_agents_record_says_whether_it_sees_the_fdi_report(name):
    """The benchmark card's "FDI report" line reads ``use_fdi`` from the record."""
    from ftfc_gym.evaluation.benchmark_card import fdi_use

    sees = AGENTS[name].sees_fdi
    env = gym.make(RATE, duration_s=1.0, fdi_mode="oracle" if sees else "none",
                   **shipped_contract(name))
    try:
        policy = make_policy(name, env)
    finally:
        env.close()
    prov = policy_configuration(name, policy)
    assert prov["kind"] == "agent" and type(prov["kind"]) is str
    assert prov["checkpoint"] == str(agent_path(name).resolve()) and len(prov["sha256"]) == 64
    assert prov["config"]["use_fdi"] is sees
    results = [{"policy": name, "provenance": {"policy": prov}}]
    assert fdi_use(results, name) == ("yes" if sees else "no")
