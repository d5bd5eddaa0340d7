"""A benchmark that separates controllers.

The tracking criterion that fails trim hold, the FC1 weight round trip, the attitude outer loop's
target, spread over seeds, and the benchmark card's separating-scenario count from a compare
run.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ftfc_gym.assessment import load_criteria
from ftfc_gym.assessment import metrics as m
from ftfc_gym.evaluation.benchmark_card import (
    CARD_POLICIES,
    card_markdown,
    cell_differences,
    cell_stats,
    metric_stats,
    separating_scenarios,
    separation_targets,
    spread_table,
    sweep_policies,
    write_card,
)
from ftfc_gym.evaluation.compare import (
    CAMPAIGN_DISTURBANCES,
    compare,
    default_env_id,
    evaluate,
    fixed_scenarios,
)
from ftfc_gym.evaluation.episode import fly_episode
from ftfc_gym.evaluation.records import EvaluationJob

_CATEGORY = {c.name: c.category for c in load_criteria()}


def _fly(policy: str, scenario: str, seed: int = 0, **env_kwargs):
    job = EvaluationJob(policy=policy, env_id=default_env_id(scenario), scenario=scenario,
                        seed=seed, env_kwargs=env_kwargs)
    return fly_episode(job, keep_trajectory=False)


# ------------------------------------------------------------------------ the criterion
def test_hold_error_ratio_is_one_for_hold_zero_for_tracking_and_ignores_the_record_length():
    t = np.arange(0.0, 60.0, 0.02)
    ref = np.where((t > 2.0) & (t < 6.0), 0.04, 0.0) - np.where((t >= 6.0) & (t < 10.0), 0.04, 0)
    hold = np.zeros_like(ref)
    assert m.hold_error_ratio(ref, hold) == pytest.approx(1.0)
    assert m.hold_error_ratio(ref, ref) == 0.0
    lagged = np.interp(t - 0.3, t, ref)  # a 0.3 s delay
    short = t < 20.0
    r_long, r_short = m.hold_error_ratio(ref, lagged), m.hold_error_ratio(ref[short],
                                                                           lagged[short])
    assert 0.0 < r_long < 0.5 and r_long == pytest.approx(r_short)
    # nMAE of trim hold shrinks with the record's length; the ratio does not
    floor = m.nmae_floor("q")
    assert m.nmae(ref, hold, floor) < 0.5 * m.nmae(ref[short], hold[short], floor)
    with pytest.raises(ValueError, match="does not move"):
        m.hold_error_ratio(np.zeros(5), np.zeros(5))


@pytest.mark.parametrize("scenario", fixed_scenarios())
def test_zero_fails_every_scenario_with_a_reference(scenario):
    """Trim hold must fail every fixed scenario (each has a reference), and on a tracking or
    manoeuvre criterion, not only on the envelope."""
    ep = _fly("zero", scenario).episode
    failed = [c["name"] for c in ep["criteria"] if c.get("passed") is False]
    assert not ep["passed"]
    assert any(_CATEGORY[n] in ("tracking", "manoeuvre") for n in failed), failed
    if "tracking_beats_hold" in _CATEGORY and any(
            c["name"] == "tracking_beats_hold" for c in ep["criteria"]):
        ratio = next(c["value"] for c in ep["criteria"] if c["name"] == "tracking_beats_hold")
        assert ratio > 0.9  # about 1: trim hold follows none of the manoeuvre


# ------------------------------------------------------------------------ FC1 weight bug
def test_fc1_weight_survives_its_unit_round_trip():
    from ftfc_gym.aircraft.geometry import LB
    from ftfc_gym.aircraft.mass import LIGHT_CASE, mass_properties

    w = LIGHT_CASE[0]
    kg32 = float(np.float32(w * LB))  # the mass as the fdi observation carries it
    back = kg32 / LB
    assert back < w  # the round trip loses a little (to 564,031.995 lb)
    a, b = mass_properties(back), mass_properties(w)
    assert a.mass_kg == pytest.approx(b.mass_kg) and np.allclose(a.inertia_kgm2, b.inertia_kgm2)
    with pytest.raises(ValueError, match="below the lightest supported"):
        mass_properties(w - 10.0)


def test_conventional_flies_the_approach():
    """It crashed at the first step: the weight from the fdi key was below the light case."""
    rec = _fly("conventional", "approach", duration_s=10.0)
    assert rec.episode["length_s"] == pytest.approx(10.0)
    assert rec.trajectory is None and rec.episode["metrics"]["survived"]


# ------------------------------------------------------------------------ attitude loop
#: The project's target for ndi-mpc on nominal-attitude (mean nMAE of pitch, bank, sideslip).
ATTITUDE_TARGET = 0.05


@pytest.mark.slow
def test_ndi_mpc_attitude_tracking_on_one_seed():
    """ndi-mpc on nominal-attitude (the scenario as defined: calm), seed 0, meets the project's
    target: the attitude reference model keeps the bank reversals within the ailerons'
    authority (before it, the linear loop behind the command filter overshot them by up to
    15 deg: 13.6 % mean nMAE)."""
    ep = _fly("ndi-mpc", "nominal-attitude").episode
    assert ep["metrics"]["survived"]
    assert ep["metrics"]["nmae_mean"] <= ATTITUDE_TARGET, ep["metrics"]["nmae_mean"]


@pytest.mark.slow
def test_ndi_mpc_attitude_loop_takes_out_gusts_in_light_turbulence():
    """In the campaigns' light turbulence the sideslip error is the gusts the sideslip loop
    does not take out. With the rate task's 0.5 s yaw-rate reference model behind it, and a
    0.2 s sideslip filter, that loop amplified them near 1.5 rad/s: seed 0 scored 15.4 %
    sideslip and 8.3 % mean nMAE. The attitude task's own time constants and the 0.05 s
    filter take a third of it out (10.5 % and 6.7 %; the 5 % target is not met in
    turbulence, docs/controllers.md)."""
    ep = _fly("ndi-mpc", "nominal-attitude", **CAMPAIGN_DISTURBANCES).episode
    assert ep["metrics"]["survived"]
    assert ep["metrics"]["nmae/beta"] < 0.12, ep["metrics"]["nmae/beta"]
    assert ep["metrics"]["nmae_mean"] < 0.075, ep["metrics"]["nmae_mean"]


# ------------------------------------------------------------------------ spread
@pytest.mark.slow
def test_campaign_seeds_give_different_flights():
    record, _ = evaluate("zero", scenario="nominal", episodes=2, seed=0,
                         env_kwargs={"duration_s": 4.0}, progress=False)
    eps = record["episodes"]
    assert record["provenance"]["env_kwargs"] == {**CAMPAIGN_DISTURBANCES, "duration_s": 4.0}
    assert eps[0]["metrics"]["rmse/q"] != eps[1]["metrics"]["rmse/q"]
    calm, _ = evaluate("zero", scenario="nominal", episodes=2, seed=0,
                       env_kwargs={"duration_s": 4.0}, progress=False, disturbances=False)
    c = calm["episodes"]
    assert c[0]["metrics"]["rmse/q"] == c[1]["metrics"]["rmse/q"]


def test_metric_stats_and_interval():
    s = metric_stats([1.0, 2.0, 3.0, None])
    assert s.n == 3 and s.missing == 1 and s.mean == pytest.approx(2.0)
    assert s.std == pytest.approx(1.0)
    assert s.ci95 == pytest.approx(4.303 / math.sqrt(3))  # Student's t, 2 degrees of freedom
    one = metric_stats([0.5])
    assert one.std == 0.0 and one.ci95 is None
    assert metric_stats([None]).mean is None


def _record(policy: str, scenario: str, passed: list[bool], nmae: list[float]) -> dict:
    eps = [{"seed": k, "passed": p, "metrics": {"nmae_mean": v},
            "criteria": [] if p else [{"name": "tracking_nmae", "passed": False}]}
           for k, (p, v) in enumerate(zip(passed, nmae, strict=True))]
    cfg = {"mpc": {"use_fdi": True}} if policy == "ndi-mpc" else {}
    return {"policy": policy, "scenario": scenario, "episodes": eps,
            "provenance": {"policy": {"config": cfg}, "assessment_task": "rate",
                           "env_kwargs": {}}}


def test_the_card_flies_every_policy_and_sweeps_those_of_the_rate_task_with_the_report():
    from ftfc_gym.controllers.agents import AGENTS, shipped_agents
    from ftfc_gym.controllers.policy_spec import BUILTINS

    assert set(CARD_POLICIES) == (set(BUILTINS) - {"ndi-pinv-id"}) | set(shipped_agents())
    assert len(set(CARD_POLICIES)) == len(CARD_POLICIES)
    swept = sweep_policies()
    assert set(BUILTINS) - {"ndi-pinv-id"} <= set(swept)
    for name in shipped_agents():
        flies_the_swept_scenarios = (AGENTS[name].env_id == "ftfc_gym/B747-RateTracking-v1"
                                     and AGENTS[name].sees_fdi)
        assert (name in swept) == flies_the_swept_scenarios, name
    assert {"sac-rate-faults-nofdi", "ppo-rate-nofdi", "sac-attitude"}.isdisjoint(swept)
    assert list(swept) == [p for p in CARD_POLICIES if p in swept]  # the card's order


def test_card_matrix_pass_rates_and_separation(tmp_path):
    results = [_record("conventional", "a", [False, False, True], [0.2, 0.3, 0.1]),
               _record("ndi-mpc", "a", [True, True, True], [0.01, 0.02, 0.03]),
               _record("conventional", "b", [True] * 3, [0.01] * 3),
               _record("ndi-mpc", "b", [True, True, False], [0.01, 0.01, 0.2]),
               _record("sac:agent.zip", "a", [True, True, True], [0.05] * 3),
               _record("sac:agent.zip", "b", [False] * 3, [0.5] * 3)]
    assert cell_stats(results[0]).pass_rate == pytest.approx(1 / 3)
    assert separating_scenarios(results, "ndi-mpc", "conventional") == ["a"]
    assert separating_scenarios(results, "conventional", "ndi-mpc") == []
    md = card_markdown(results, sees_fdi={"sac:agent.zip": False})
    assert "| a | ~ 1/3 · 20.0 ± 10.0 % | ✓ 3/3 · 2.0 ± 1.0 % |" in md
    assert "`ndi-mpc`: yes" in md and "`conventional`: no" in md
    assert "`sac:agent.zip`: no" in md
    assert "`ndi-mpc` passes, `conventional` fails: 1 (a)" in md
    t = separation_targets(results)
    assert t.separating == ("a",) and t.fault_tolerant_fails == () and not t.met
    assert t.summary() in md and "on 1 scenario(s) (target >= 6)" in t.summary()
    rl = separation_targets(results, "sac:agent.zip", "conventional")
    assert rl.separating == ("a",) and rl.fault_tolerant_fails == ("b",)
    with pytest.raises(ValueError, match="not in the results"):
        separation_targets(results, "ndi-pinv")
    diff = cell_differences(results, "ndi-mpc", "conventional")
    assert diff["a"][0] == pytest.approx(2 / 3) and diff["a"][1] == pytest.approx(-0.18)
    assert "| `ndi-mpc` | 2/3 (67 %)" in spread_table([results[3]])
    files = write_card(results, tmp_path)
    assert [f.name for f in files] == ["card.md", "card.png", "card.json"]
    assert all(f.stat().st_size > 0 for f in files)


@pytest.mark.slow
def test_separating_count_from_a_compare_run(tmp_path):
    """The count is computed from what a compare run wrote (its results.json), not typed: fly
    a scenario where the campaign found conventional failing and ndi-mpc passing
    (rudder-hardover) and one where both pass (engine-failure)."""
    from ftfc_gym.evaluation.benchmark_card import load_results

    compare(["conventional", "ndi-mpc"], list(SEPARATING_PROBE), tmp_path, episodes=1,
            plots=False, progress=False)
    results = load_results(tmp_path)
    passed = {(r["scenario"], r["policy"]): r["episodes"][0]["passed"] for r in results}
    sep = separating_scenarios(results, "ndi-mpc", "conventional")
    assert sep == [s for s in SEPARATING_PROBE
                   if passed[(s, "ndi-mpc")] and not passed[(s, "conventional")]]
    targets = separation_targets(results)
    assert list(targets.separating) == sep
    assert list(targets.fault_tolerant_fails) == [s for s in SEPARATING_PROBE
                                                  if not passed[(s, "ndi-mpc")]]
    assert targets.summary() in (tmp_path / "card.md").read_text()
    assert "engine-failure" not in sep and passed[("engine-failure", "ndi-mpc")]
    card = (tmp_path / "card.md").read_text()
    line = f"`ndi-mpc` passes, `conventional` fails: {len(sep)}"
    assert (line in card) == bool(sep)


#: Scenarios of the compare-run count (chosen from the measured campaign, docs/card.md).
SEPARATING_PROBE: tuple[str, ...] = ("rudder-hardover", "engine-failure")


def test_every_scenario_no_policy_passes_carries_its_feasibility_label(tmp_path):
    """The card lists each scenario that every policy fails in every episode with its
    feasibility label (given, or derived from the trim), and says so where none exists."""
    from ftfc_gym.evaluation.benchmark_card import card_markdown, feasibility_label

    results = [_record("ndi-mpc", "nominal", [True, True], [0.02, 0.02]),
               _record("zero", "nominal", [False, False], [0.2, 0.2]),
               _record("ndi-mpc", "a-both", [False, False], [0.3, 0.3]),
               _record("zero", "a-both", [False, False], [0.4, 0.4]),
               _record("ndi-mpc", "b-jam", [False, False], [0.3, 0.3]),
               _record("zero", "b-jam", [False, False], [0.4, 0.4]),
               _record("ndi-mpc", "c-new", [False, False], [0.3, 0.3]),
               _record("zero", "c-new", [False, False], [0.4, 0.4])]
    margins = {a: {"margin": m} for a, m in (("roll", 0.9), ("pitch", 0.35), ("yaw", 0.6))}
    feasibility = {
        "a-both": {"trim": "none", "result": {"feasible": False, "margins": margins},
                   "label": "shown infeasible"},
        "b-jam": {"trim": "banked -5 deg", "result": {"feasible": True, "margins": margins}}}
    md = card_markdown(results, feasibility=feasibility)
    section = md.split("Scenarios no policy passes")[1].split("Which policies")[0]
    assert "nominal" not in section
    assert "- a-both: shown infeasible (trim: none)" in section
    assert "- b-jam: open challenge (trim: banked -5 deg, smallest margin 0.35)" in section
    assert "- c-new: no feasibility analysis" in section
    assert feasibility_label(None) == "no feasibility analysis"


def test_card_refuses_a_feasibility_file_that_is_not_the_analysis(tmp_path, capsys):
    from ftfc_gym.cli.main import main

    bad = tmp_path / "f.json"
    bad.write_text('{"rows": []}')
    assert main(["card", "--results", str(tmp_path), "--feasibility", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--feasibility" in err and "benchmarks/feasibility.py" in err


def _sweep_json(policy, scenario, over, bp, last, rng, rule="a value passes when all 1 "
                "episode(s) pass every criterion"):
    return {"policy": policy, "scenario": scenario, "over": over, "points": [],
            "breaking_point": bp, "last_passing": last, "range": list(rng),
            "passing_rule": rule, "non_monotone": [], "complete": True}


def test_the_card_shows_breaking_points_and_lowest_airspeeds_from_sweep_files(tmp_path):
    from ftfc_gym.evaluation.benchmark_card import card_markdown, load_sweeps

    folder = tmp_path / "sweeps"
    folder.mkdir()
    docs = {"a.json": _sweep_json("ndi-mpc", "elevator-loe-70", "severity", 0.62, 0.6,
                                  (0, 1)),
            "b.json": _sweep_json("zero", "elevator-loe-70", "severity", 0.0, None, (0, 1)),
            "c.json": _sweep_json("ndi-mpc", "el-al-1862-approach", "airspeed", 226.0,
                                  228.0, (300, 180), "a value passes when all 2 episode(s) "
                                  "survive inside the flight envelope"),
            "d.json": _sweep_json("zero", "el-al-1862-approach", "airspeed", 300.0, None,
                                  (300, 180))}
    for name, d in docs.items():
        (folder / name).write_text(json.dumps(d))
    (folder / "breaking_points.json").write_text('{"parameter": "severity"}')  # not a sweep
    sweeps = load_sweeps([folder])
    assert len(sweeps) == 4
    md = card_markdown([_record("ndi-mpc", "nominal", [True], [0.02])], sweeps=sweeps)
    severity = md.split("## Breaking points: failure severity")[1].split("## ")[0]
    assert "| elevator-loe-70 | 0.62 | 0.00 |" in severity
    airspeed = md.split("## Lowest airspeed passed")[1].split("## ")[0]
    assert "| el-al-1862-approach | 228 kt (fails at 226) | fails at the easiest (300 kt) |" \
        in airspeed
    assert "survive inside the flight envelope" in airspeed and "300 to 180" in airspeed


def test_card_refuses_a_sweep_file_that_is_not_a_sweep(tmp_path, capsys):
    from ftfc_gym.cli.main import main

    bad = tmp_path / "s.json"
    bad.write_text('{"rows": []}')
    assert main(["card", "--results", str(tmp_path), "--sweeps", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--sweeps" in err and "ftfc-gym sweep" in err
    assert main(["card", "--results", str(tmp_path), "--sweeps", str(tmp_path / "no")]) == 2
    assert "no such file" in capsys.readouterr().err
