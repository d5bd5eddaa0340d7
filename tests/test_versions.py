"""Versioning and provenance: the plant-source hash, the plant and observation regime every
record, card and agent card names, and the warning when an agent flies another plant version
than its training one."""

from __future__ import annotations

import ast
import json
import shutil
import warnings
from pathlib import Path
from types import SimpleNamespace

import pytest

import ftfc_gym
from ftfc_gym.aircraft import plant_sources as ps
from ftfc_gym.aircraft.plant_model import DEFAULT_PLANT_VERSION, PlantModel
from ftfc_gym.controllers.agents import AGENTS_DIR, agent_path, shipped_agents
from ftfc_gym.controllers.rl import versions as rv
from ftfc_gym.errors import UserInputError
from ftfc_gym.evaluation import EvaluationJob, run_jobs
from ftfc_gym.evaluation.benchmark_card import card_markdown
from ftfc_gym.evaluation.provenance import env_provenance, job_plant_version
from ftfc_gym.evaluation.records import VERSION_KEYS
from ftfc_gym.evaluation.runner import results_version
from ftfc_gym.evaluation.store import ResultStore
from ftfc_gym.evaluation.summary import check_plants, merge_cells
from ftfc_gym.training.run_records import check_resume, config_key

RATE = "ftfc_gym/B747-RateTracking-v1"
PACKAGE_ROOT = Path(ftfc_gym.__file__).resolve().parents[1]


def _stub_env(version: str | None, **attrs):
    model = None if version is None else PlantModel(version=version)
    return SimpleNamespace(unwrapped=SimpleNamespace(plant_model=model, **attrs))


# -- the plant-source hash ---------------------------------------------------------------------
def test_the_hash_is_stable_and_differs_between_versions():
    v0, v1 = ps.plant_sources("v0"), ps.plant_sources("v1")
    assert v0 == ps.plant_sources("v0") and v0.sha256 == ps.plant_source_hash("v0")
    assert v0.sha256 != v1.sha256
    assert len(v0.sha256) == 64 and int(v0.sha256, 16) >= 0
    assert v0.short == v0.sha256[:ps.SHORT_HASH_DIGITS]
    names = [n for n, _ in v0.files]
    assert names == sorted(names) and all(not Path(n).is_absolute() for n in names)
    assert "ftfc_gym/aircraft/data/aircraft/ftfc_b747/ftfc_b747.xml" in names
    assert "ftfc_gym/aircraft/data/aircraft/ftfc_b747_v1/ftfc_b747_v1.xml" in dict(v1.files)
    assert "jsbsim/engine/JT9D-3.xml" in names and "jsbsim/engine/direct.xml" in names
    assert {f"ftfc_gym/aircraft/{m}.py" for m in ps.PLANT_MODULES} <= set(names)


def _copy_sources(dest: Path) -> None:
    for version in ("v0", "v1"):
        for name, _ in ps.plant_sources(version).files:
            if name.startswith("ftfc_gym/"):
                target = dest / name
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy(PACKAGE_ROOT / name, target)


def test_one_changed_byte_changes_the_hash_and_the_folder_does_not(tmp_path):
    _copy_sources(tmp_path)
    assert ps.plant_sources("v0", package_root=tmp_path) == ps.plant_sources("v0")
    xml = tmp_path / "ftfc_gym/aircraft/data/aircraft/ftfc_b747_v1/ftfc_b747_v1.xml"
    data = bytearray(xml.read_bytes())
    data[-2] ^= 0x01
    xml.write_bytes(bytes(data))
    assert ps.plant_source_hash("v1") != ps.plant_sources("v1", package_root=tmp_path).sha256
    assert ps.plant_sources("v0", package_root=tmp_path).sha256 == ps.plant_source_hash("v0")
    module = tmp_path / "ftfc_gym/aircraft/fault_layer.py"
    module.write_bytes(module.read_bytes() + b"\n")
    assert ps.plant_sources("v0", package_root=tmp_path).sha256 != ps.plant_source_hash("v0")


def test_a_missing_source_or_an_unknown_version_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="ftfc_b747.xml"):
        ps.plant_sources("v0", package_root=tmp_path)
    with pytest.raises(ValueError, match=r"'v9'.*\['v0', 'v1'\]"):
        ps.plant_sources("v9")


def _aircraft_imports(module: str) -> set[str]:
    tree = ast.parse((PACKAGE_ROOT / "ftfc_gym/aircraft" / f"{module}.py").read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module == "ftfc_gym.aircraft":
                found |= {a.name for a in node.names}
            elif node.module.startswith("ftfc_gym.aircraft."):
                found.add(node.module.split(".")[2])
    return found


def test_every_aircraft_module_the_plant_modules_import_is_hashed_or_excluded_with_a_reason():
    listed = set(ps.PLANT_MODULES) | set(ps.NOT_PLANT_MODULES)
    for module in ps.PLANT_MODULES:
        missing = _aircraft_imports(module) - listed
        assert not missing, f"{module} imports {missing}: add them to PLANT_MODULES or say " \
                            "in NOT_PLANT_MODULES why the plant's hash leaves them out"
    assert not set(ps.PLANT_MODULES) & set(ps.NOT_PLANT_MODULES)


# -- what a job and an env fly -----------------------------------------------------------------
def test_a_jobs_plant_version_is_read_from_its_keywords():
    assert job_plant_version(RATE) == DEFAULT_PLANT_VERSION
    assert job_plant_version(RATE, {"plant_version": "v1"}) == "v1"
    assert job_plant_version(RATE, {"plant_version": {"version": "v1",
                                                      "windmill_dcd": 0.01}}) == "v1"
    with pytest.raises(ValueError, match="valid choices"):
        job_plant_version(RATE, {"plant_version": "v7"})


def test_env_provenance_names_the_plant_its_hash_and_the_regime():
    assert env_provenance(_stub_env("v1", observation_regime="sensors")) == {
        "plant_version": "v1", "plant_source_hash": ps.plant_source_hash("v1"),
        "observation_regime": "sensors"}
    # an env without the attribute gives every channel
    assert env_provenance(_stub_env("v0"))["observation_regime"] == "privileged"
    assert env_provenance(_stub_env(None))["plant_source_hash"] is None


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """One short stored episode of trim hold on v1."""
    root = tmp_path_factory.mktemp("results")
    job = EvaluationJob("zero", RATE, "nominal", seed=0,
                        env_kwargs={"duration_s": 0.5, "plant_version": "v1"})
    rec = run_jobs([job], workers=1, results_dir=root, progress=False)[0]
    return root, job, rec


def test_an_episode_record_names_its_plant_and_regime(flown):
    _, _, rec = flown
    assert rec.versions == {"plant_version": "v1",
                            "plant_source_hash": ps.plant_source_hash("v1"),
                            "observation_regime": rec.provenance["observation_regime"]}
    assert rec.versions["observation_regime"] in ("sensors", "privileged")
    assert set(VERSION_KEYS) <= set(rec.to_dict()["provenance"])


def test_the_store_does_not_reuse_an_episode_of_another_plant_source(flown, monkeypatch):
    root, job, _ = flown
    assert ResultStore(root, results_version()).load(job) is not None
    real = ps.plant_source_hash
    monkeypatch.setattr(ps, "plant_source_hash",
                        lambda v: "0" * 64 if v == "v1" else real(v))
    store = ResultStore(root, results_version())
    assert store.load(job) is None
    assert "the plant changed" in store.rejected[job.label]
    assert "v1:" + "0" * 64 in store.rejected[job.label]


# -- summaries and cards -----------------------------------------------------------------------
def _record(policy: str, version: str | None, sha: str | None = "a" * 64,
            regime: str = "privileged") -> dict:
    prov = {"assessment_task": "rate", "env_kwargs": {}}
    if version is not None:
        prov.update(plant_version=version, plant_source_hash=sha, observation_regime=regime)
    return {"policy": policy, "scenario": "nominal", "env_id": RATE, "provenance": prov,
            "episodes": [{"seed": 0, "passed": True, "criteria": [],
                          "metrics": {"nmae_mean": 0.02}}]}


def test_the_card_names_plant_hash_and_regime():
    text = card_markdown([_record("ndi-mpc", "v1"), _record("zero", "v1")])
    assert "Plant v1, plant-source hash `aaaaaaaaaaaa`; observation regime privileged." in text
    mixed = card_markdown([_record("ndi-mpc", "v1", regime="sensors"), _record("zero", "v1")])
    assert "observation regime per policy: `ndi-mpc` sensors, `zero` privileged" in mixed
    old = card_markdown([_record("zero", None)])
    assert "Plant version not recorded" in old


def test_results_that_mix_plant_versions_are_refused_and_mixed_sources_warned():
    with pytest.raises(UserInputError, match=r"mix plant versions: v0 \(1 cell\(s\)\), v1"):
        card_markdown([_record("ndi-mpc", "v0"), _record("zero", "v1")])
    with pytest.raises(UserInputError, match="not recorded"):
        check_plants([_record("ndi-mpc", None), _record("zero", "v1")])
    lines = check_plants([_record("ndi-mpc", "v1"), _record("zero", "v1", sha="b" * 64)])
    assert len(lines) == 1 and "2 different plant sources" in lines[0]
    assert check_plants([_record("ndi-mpc", "v1"), _record("zero", "v1")]) == []


def test_a_campaign_drops_earlier_cells_of_another_plant_version_from_its_summary():
    earlier = [_record("zero", "v0"), {**_record("indi", "v1")}]
    new = [_record("ndi-mpc", "v1")]
    with pytest.warns(UserWarning, match=r"1 earlier cell\(s\).*plant v0"):
        merged, kept = merge_cells(earlier, new)
    assert [r["policy"] for r in merged] == ["ndi-mpc", "indi"]
    assert kept == [f"indi|nominal|{RATE}"]


# -- training records and agent cards ----------------------------------------------------------
def test_a_run_does_not_resume_on_another_plant_version(tmp_path):
    legacy = {"algorithm": "sac", "env_id": RATE, "env_kwargs": {}}
    assert config_key(legacy)["plant_version"] == rv.LEGACY_PLANT_VERSION
    check_resume(legacy, {**legacy, "plant_version": "v0"}, tmp_path)
    with pytest.raises(ValueError, match="plant_version"):
        check_resume(legacy, {**legacy, "plant_version": "v1"}, tmp_path)


def test_record_plant_version_reads_the_field_the_keyword_or_the_legacy_rule():
    assert rv.record_plant_version({"plant_version": "v1", "env_kwargs": {}}) == "v1"
    assert rv.record_plant_version({"env_kwargs": {"plant_version": "v1"}}) == "v1"
    assert rv.record_plant_version({"env_kwargs": {}}) == "v0"
    assert rv.record_plant_version({}) is None  # a plain SB3 file: unknown
    assert rv.record_plant_version({"rl_zoo3": True}) is None


@pytest.mark.parametrize("name", shipped_agents())
def test_shipped_agent_cards_state_the_plant_and_regime_they_were_trained_in(name):
    """A v0 card (trained before records named the plant): plant v0, no source hash, the
    privileged regime; a later card: its record's plant, hash and regime. Every card is
    evaluated on the default plant, in the regime it was trained in."""
    card = json.loads((AGENTS_DIR / name / "card.json").read_text())
    trained = {k: card[k] for k in VERSION_KEYS}
    md = (AGENTS_DIR / name / "card.md").read_text()
    trained_row = next(ln for ln in md.splitlines() if ln.startswith("| trained on |"))
    if trained["plant_version"] == "v0":
        assert trained == {"plant_version": "v0", "plant_source_hash": None,
                           "observation_regime": "privileged"}
        assert trained_row.startswith("| trained on | plant v0, source hash not recorded")
        assert "the v0 observation contract: every channel, thrust and alphadot included" in (
            trained_row)
    else:
        record = card["training"]
        assert trained == {k: record[k] for k in VERSION_KEYS}
        assert trained["plant_source_hash"] == ps.plant_source_hash(trained["plant_version"])
        assert trained_row.startswith(f"| trained on | plant {trained['plant_version']}, "
                                      f"source hash `{trained['plant_source_hash'][:12]}`")
    assert card["evaluation_plant"] == {"plant_version": DEFAULT_PLANT_VERSION,
                                        "plant_source_hash": ps.plant_source_hash(
                                            DEFAULT_PLANT_VERSION),
                                        "observation_regime": trained["observation_regime"]}


def test_training_versions_of_a_new_record_are_its_own():
    from ftfc_gym.training.model_cards import training_versions

    rec = {"env_kwargs": {}, "plant_version": "v1", "plant_source_hash": "c" * 64,
           "observation_regime": "sensors"}
    assert training_versions(rec) == {"plant_version": "v1", "plant_source_hash": "c" * 64,
                                      "observation_regime": "sensors"}


# -- the warning -------------------------------------------------------------------------------
@pytest.mark.parametrize("name", shipped_agents())
def test_a_shipped_agent_on_another_plant_version_warns_naming_both(name):
    import ftfc_gym.agents

    trained = ftfc_gym.agents.plant_version(name)
    other = "v1" if trained == "v0" else "v0"
    with pytest.warns(rv.PlantVersionWarning) as caught:
        message = rv.warn_plant_mismatch(agent_path(name), {}, _stub_env(other))
    assert len(caught) == 1 and issubclass(caught[0].category, UserWarning)
    assert message == str(caught[0].message) == (
        f"{name} was trained on plant {trained}; this env flies plant {other}")


def test_the_warning_is_one_stderr_line_once_per_process():
    import ftfc_gym.agents

    path = agent_path("sac-attitude")
    trained = ftfc_gym.agents.plant_version("sac-attitude")
    other = "v1" if trained == "v0" else "v0"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")  # Python's own filter: once per location and text
        for _ in range(3):  # three episodes bind the agent: one warning
            rv.warn_plant_mismatch(path, {}, _stub_env(other))
    assert len(caught) == 1
    w = caught[0]
    shown = warnings.formatwarning(w.message, w.category, w.filename, w.lineno, w.line)
    assert shown == (f"ftfc-gym:0: PlantVersionWarning: sac-attitude was trained on plant "
                     f"{trained}; this env flies plant {other}\n")


def test_no_warning_on_the_training_version_or_when_a_version_is_unknown(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in shipped_agents():  # each agent on the plant its card names
            plant = json.loads((AGENTS_DIR / name / "card.json").read_text()).get(
                "plant_version", "v0")
            assert rv.warn_plant_mismatch(agent_path(name), {}, _stub_env(plant)) is None
        plain = tmp_path / "model.zip"  # a plain SB3 file: no card, no record
        assert rv.warn_plant_mismatch(plain, {}, _stub_env("v1")) is None
        assert rv.warn_plant_mismatch(plain, {"env_kwargs": {}}, _stub_env(None)) is None
        assert rv.warn_plant_mismatch(plain, {"env_kwargs": {}}, None) is None


def test_a_user_checkpoint_warns_from_its_training_record(tmp_path):
    path = tmp_path / "best.zip"
    with pytest.warns(rv.PlantVersionWarning, match=rf"{path} was trained on plant v1; this "
                                                    "env flies plant v0"):
        rv.warn_plant_mismatch(path, {"env_kwargs": {}, "plant_version": "v1"},
                               _stub_env("v0"))


_AGENT = "sac-rate-nominal"


def _other_plant(name: str) -> tuple[str, str]:
    """Agent ``name``'s training plant (its card's) and the other plant version."""
    trained = json.loads((AGENTS_DIR / name / "card.json").read_text())["plant_version"]
    return trained, "v0" if trained == "v1" else "v1"


def test_binding_a_shipped_agent_to_another_plant_warns_once():
    import gymnasium as gym

    import ftfc_gym.envs  # noqa: F401
    from ftfc_gym.controllers.agents import shipped_contract
    from ftfc_gym.controllers.registry import make_policy

    trained, other = _other_plant(_AGENT)
    env = gym.make(RATE, plant_version=other, **shipped_contract(_AGENT))  # its contract
    try:
        with pytest.warns(rv.PlantVersionWarning) as caught:
            make_policy(_AGENT, env)
        assert [str(w.message) for w in caught] == [
            f"{_AGENT} was trained on plant {trained}; this env flies plant {other}"]
    finally:
        env.close()


@pytest.mark.parametrize("name", shipped_agents())
def test_the_usual_env_of_a_shipped_agent_flies_its_training_plant(name):
    import ftfc_gym.agents

    card = json.loads((AGENTS_DIR / name / "card.json").read_text())
    assert ftfc_gym.agents.plant_version(name) == card["plant_version"]
    assert ftfc_gym.agents.env_kwargs(name)["plant_version"] == card["plant_version"]


def test_plant_fields_of_a_training_run_come_from_its_env_id_and_keywords():
    from ftfc_gym.training.run_records import plant_fields, regime_field

    assert plant_fields(RATE, {"plant_version": "v1"}) == {
        "plant_version": "v1", "plant_source_hash": ps.plant_source_hash("v1")}
    assert plant_fields(RATE, {})["plant_version"] == DEFAULT_PLANT_VERSION
    assert regime_field(_stub_env("v0", observation_regime="sensors")) == {
        "observation_regime": "sensors"}


@pytest.mark.slow  # validating a run imports the training back end
def test_a_training_record_names_its_plant(tmp_path):
    from ftfc_gym.training.train import TrainingConfig, TrainingRun

    def config(out, **env_kwargs):
        return TrainingConfig(algo="sac", env_id=RATE, backend="sbx", scenario="random-rate",
                              env_kwargs={"duration_s": 1.0, **env_kwargs}, timesteps=200,
                              seed=1, out_dir=out, verbose=False)

    record = TrainingRun(config(tmp_path / "a", plant_version="v1")).validate().record
    assert record["plant_version"] == "v1"
    assert record["plant_source_hash"] == ps.plant_source_hash("v1")


@pytest.mark.slow
def test_a_trained_checkpoint_records_plant_and_regime_and_warns_on_another_plant(tmp_path):
    from ftfc_gym.controllers.registry import make_policy
    from ftfc_gym.evaluation.episode import make_env
    from ftfc_gym.training.train import TrainingConfig, TrainingRun

    tiny = {"learning_starts": 60, "batch_size": 16, "buffer_size": 500, "train_freq": 1,
            "gradient_steps": 1, "policy_kwargs": {"net_arch": [8, 8]}}
    out = tmp_path / "run"
    TrainingRun(TrainingConfig(algo="sac", env_id=RATE, backend="sbx", scenario="random-rate",
                               env_kwargs={"duration_s": 1.0, "plant_version": "v1"},
                               timesteps=100, seed=1, out_dir=out, hyperparams=tiny,
                               eval_episodes=0, verbose=False)).run()
    record = json.loads((out / "train.json").read_text())
    assert {k: record[k] for k in VERSION_KEYS} == {
        "plant_version": "v1", "plant_source_hash": ps.plant_source_hash("v1"),
        "observation_regime": env_provenance(make_env(RATE))["observation_regime"]}
    env = make_env(RATE, "nominal", {"plant_version": "v0"})
    try:
        with pytest.warns(rv.PlantVersionWarning, match="trained on plant v1; this env flies "
                                                        "plant v0"):
            make_policy(f"sac:{out / 'model.zip'}", env)
    finally:
        env.close()


def test_ftfc_gym_card_refuses_results_of_two_plant_versions(tmp_path, capsys):
    from ftfc_gym.cli.main import main

    results = [_record("ndi-mpc", "v0"), _record("zero", "v1")]
    (tmp_path / "results.json").write_text(json.dumps(results))
    assert main(["card", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "mix plant versions: v0 (1 cell(s)), v1 (1 cell(s))" in err
    assert not (tmp_path / "card.md").exists()


@pytest.mark.slow  # two worker processes
def test_a_campaign_says_the_plant_mismatch_once_not_once_per_worker(capfd):
    """Regression: each worker process printed the agent's plant-version warning (four lines
    in the first seconds of ``agents refresh``); the parent now says it once."""
    import ftfc_gym

    trained, other = _other_plant(_AGENT)
    capfd.readouterr()
    with pytest.warns(rv.PlantVersionWarning) as caught:
        ftfc_gym.evaluate(_AGENT, scenario="nominal", episodes=3, seed=0, workers=2,
                          env_kwargs={"duration_s": 0.5, "plant_version": other},
                          progress=False)
    assert [str(w.message) for w in caught] == [
        f"{_AGENT} was trained on plant {trained}; this env flies plant {other}"]
    err = capfd.readouterr().err  # the workers' stderr
    assert "PlantVersionWarning" not in err, err
