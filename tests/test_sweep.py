"""ftfc-gym sweep: the bisection, the graded scenario, the refusals, resuming, one real sweep."""

from __future__ import annotations

import json
import math

import pytest

from ftfc_gym.aircraft.plant_model import DEFAULT_PLANT_VERSION
from ftfc_gym.cli.main import main
from ftfc_gym.envs.scenarios import get_scenario
from ftfc_gym.evaluation import sweep as sw

DEG = math.pi / 180.0


# ------------------------------------------------------------------ bisection
def test_bisection_finds_a_monotone_threshold_within_the_tolerance():
    calls: list[float] = []

    def passes(v: float) -> bool:
        calls.append(v)
        return v < 0.37

    r = sw.bisect_breaking_point(passes, 0.0, 1.0, tolerance=0.02, max_evaluations=12)
    assert r["last_passing"] < 0.37 <= r["breaking_point"]
    assert r["resolution"] <= 0.02 and r["non_monotone"] == []
    assert len(calls) == len(set(calls)) <= 12  # no value flown twice, bounded


def test_bisection_reports_passing_values_beyond_the_breaking_point():
    r = sw.bisect_breaking_point(lambda v: not 0.4 < v < 0.6, 0.0, 1.0, tolerance=0.02,
                                 max_evaluations=12)
    assert 0.4 < r["breaking_point"] < 0.5
    assert r["non_monotone"] == [0.75, 1.0]


def test_bisection_works_downwards_and_at_the_ends():
    r = sw.bisect_breaking_point(lambda v: v > 180.0, 250.0, 100.0, tolerance=2.0,
                                 max_evaluations=10)
    assert 178.0 <= r["breaking_point"] <= 180.0 < r["last_passing"] <= 182.0
    every = sw.bisect_breaking_point(lambda v: True, 0.0, 1.0, tolerance=0.02)
    assert every["breaking_point"] is None and every["last_passing"] == 1.0
    none = sw.bisect_breaking_point(lambda v: False, 0.0, 1.0, tolerance=0.02)
    assert none["breaking_point"] == 0.0 and none["last_passing"] is None


def test_bisection_stops_at_its_budget():
    calls: list[float] = []
    sw.bisect_breaking_point(lambda v: calls.append(v) or v < 0.3333, 0.0, 1.0,
                             tolerance=1e-9, max_evaluations=7)
    assert len(calls) == 7


# ------------------------------------------------------------------ the graded scenario
@pytest.mark.parametrize(("name", "kind"), [
    ("elevator-loe-70", "loss_of_effectiveness"), ("elevator-stuck-15", "surface_stuck"),
    ("aileron-hardover", "surface_stuck"), ("rudder-hardover", "rudder_runaway"),
    ("rudders-runaway-10", "rudder_runaway"), ("stabiliser-runaway-full", "stabiliser_runaway")])
def test_severity_sets_the_failure_magnitude_whatever_its_kind(name, kind):
    sc = get_scenario(name)
    full, half = sw.scenario_at(sc, "severity", 1.0), sw.scenario_at(sc, "severity", 0.5)
    assert all(f.kind == kind for f in sw.graded_faults(half))
    assert sw.scenario_severity(half) == pytest.approx(0.5)
    assert sw.scenario_severity(full) == pytest.approx(1.0)
    assert len(half.fault_list()) == len(sc.fault_list())


def test_severity_of_the_catalogue_scenarios():
    assert sw.scenario_severity(get_scenario("elevator-loe-70")) == pytest.approx(0.7)
    assert sw.scenario_severity(get_scenario("rudders-runaway-10")) == pytest.approx(0.4)
    sc = sw.scenario_at(get_scenario("aileron-loe-30"), "severity", 0.25)
    assert {f.remaining for f in sc.fault_list()} == {0.75}


def test_ungraded_faults_stay_as_they_are():
    sc = get_scenario("rudder-hardover-engine-out")
    out = sw.scenario_at(sc, "severity", 0.3)
    kinds = [f.kind for f in out.fault_list()]
    assert "engine_failure" in kinds and "rudder_runaway" in kinds


def test_airspeed_sets_the_conditions_calibrated_airspeed():
    sc = sw.scenario_at(get_scenario("nominal"), "airspeed", 230.0)
    assert sc.flight_condition.vcas_kts == 230.0 and sc.flight_condition.mach is None
    easy, hard = sw._range(get_scenario("nominal"), "airspeed")
    assert easy > hard == 100.0


def test_the_el_al_approach_sweeps_from_300_kt_to_below_its_lowest_trimmable_speed():
    # docs/el-al-1862.md: the damaged aircraft trims down to 220 kt at flaps 10, 180 kt flaps
    # up; the undamaged one to 150 and 170 kt
    easy, hard = sw.sweep_range("el-al-1862-approach", "airspeed")
    assert easy == 300.0 and 150.0 < hard < 220.0
    easy, hard = sw.sweep_range("el-al-1862-approach-clean", "airspeed")
    assert easy == 300.0 and 170.0 <= hard < 180.0
    assert sw.sweep_range("nominal", "airspeed", (250.0, 150.0)) == (250.0, 150.0)
    assert sw.sweep_range("elevator-loe-70", "severity") == (0.0, 1.0)


@pytest.mark.parametrize(("over", "bad"), [
    ("airspeed", (150.0, 250.0)), ("airspeed", (300.0, 50.0)), ("severity", (1.0, 0.0)),
    ("severity", (0.0,)), ("airspeed", ("fast", 150.0))])
def test_a_bad_range_is_refused_naming_what_is_valid(over, bad):
    name = "elevator-loe-70" if over == "severity" else "nominal"
    with pytest.raises(sw.SweepError, match="--range.*EASY HARD"):
        sw.sweep_range(name, over, bad)


def test_the_range_and_the_start_of_each_point_reach_the_json(tmp_path, monkeypatch):
    flown: list[tuple[float, float]] = []

    def fly(policy, env_id, sc, seed, kwargs, judge="all"):
        v = sc.flight_condition.vcas_kts
        flown.append((v, seed))
        return v > 231.0, 0.02, v >= 220.0  # below 220 kt the start is no trim

    monkeypatch.setattr(sw, "_fly", fly)
    out = sw.sweep("conventional", "el-al-1862-approach", "airspeed", tmp_path / "s.json",
                   max_evaluations=10, value_range=(280.0, 200.0))
    assert out["range"] == [280.0, 200.0] and out["scenario_value"] == 260.0
    assert out["breaking_point"] <= 231.0 < out["last_passing"] <= 233.0
    points = {p["value"]: p for p in json.loads((tmp_path / "s.json").read_text())["points"]}
    assert points[280.0]["start_feasible"] is True and points[200.0]["start_feasible"] is False
    assert sw.SweepPoint(**points[200.0]).start_feasible is False


# ------------------------------------------------------------------ refusals (CLI)
@pytest.mark.parametrize(("args", "words"), [
    (["--policy", "nope", "--scenario", "elevator-loe-70", "--over", "severity"],
     ["'nope'", "ndi-mpc"]),
    (["--policy", "ndi-mpc", "--scenario", "nominal", "--over", "severity"],
     ["'nominal'", "no graded failure", "elevator-loe-70"]),
    (["--policy", "ndi-mpc", "--scenario", "elevator-loe-70", "--over", "speed"],
     ["'speed'", "severity", "airspeed"]),
    (["--policy", "ndi-mpc", "--scenario", "nosuch", "--over", "airspeed"],
     ["'nosuch'", "nominal"]),
    (["--policy", "ndi-mpc", "--scenario", "elevator-loe-70", "--over", "severity",
      "--episodes", "0"], ["--episodes 0"]),
    (["--policy", "ndi-mpc", "--scenario", "elevator-loe-70", "--over", "severity",
      "--env-kwargs", '{"nosuch": 1}'], ["nosuch"]),
    (["--policy", "ndi-mpc", "--scenario", "el-al-1862-approach", "--over", "airspeed",
      "--range", "180", "300"], ["--range", "faster then slower"]),
    (["--policy", "ndi-mpc", "--scenario", "el-al-1862-approach", "--over", "airspeed",
      "--judge", "wings"], ["'wings'", "all", "control"]),
])
def test_bad_input_exits_2_with_one_line_before_anything_flies(args, words, tmp_path,
                                                                capsys, monkeypatch):
    def refuse(*a: object, **k: object) -> None:
        raise AssertionError("a value was flown before the input check")

    monkeypatch.setattr(sw, "_evaluate_value", refuse)
    assert main(["sweep", *args, "--json", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("ftfc-gym sweep: error:")
    for w in words:
        assert w in err
    assert not (tmp_path / "s.json").exists()


# ------------------------------------------------------------------ storing and resuming
def _fake(threshold: float, flown: list[float]):
    def evaluate_value(policy, env, sc, over, v, seed, episodes, kwargs, judge="all"):
        flown.append(v)
        return sw.SweepPoint(value=v, passed=v < threshold, passes=episodes * (v < threshold),
                             episodes=episodes, nmae_mean=0.01 + v)
    return evaluate_value


def test_the_json_holds_points_and_breaking_point_and_a_rerun_resumes(tmp_path, monkeypatch):
    flown: list[float] = []
    monkeypatch.setattr(sw, "_evaluate_value", _fake(0.62, flown))
    path = tmp_path / "s.json"
    out = sw.sweep("ndi-mpc", "elevator-loe-70", "severity", path, episodes=2)
    doc = json.loads(path.read_text())
    assert doc == json.loads(json.dumps(out))
    assert 0.6 <= doc["breaking_point"] <= 0.64 and doc["complete"]
    assert doc["over"] == "severity" and doc["plant_version"] == DEFAULT_PLANT_VERSION
    assert doc["scenario_value"] == pytest.approx(0.7)
    assert all({"value", "passed", "nmae_mean"} <= set(p) for p in doc["points"])
    assert "all 2 episode(s)" in doc["passing_rule"]
    n = len(flown)
    again = sw.sweep("ndi-mpc", "elevator-loe-70", "severity", path, episodes=2)
    assert len(flown) == n and again["breaking_point"] == doc["breaking_point"]
    with pytest.raises(sw.SweepError, match="other settings"):
        sw.sweep("ndi-mpc", "elevator-loe-70", "severity", path, episodes=3)


def test_ctrl_c_keeps_the_values_flown(tmp_path, monkeypatch, capsys):
    flown: list[float] = []
    fake = _fake(0.5, flown)

    def interrupted(*a):
        if len(flown) == 2:
            raise KeyboardInterrupt
        return fake(*a)

    monkeypatch.setattr(sw, "_evaluate_value", interrupted)
    path = tmp_path / "s.json"
    assert main(["sweep", "--policy", "ndi-mpc", "--scenario", "elevator-loe-70", "--over",
                 "severity", "--json", str(path)]) == 130
    doc = json.loads(path.read_text())
    assert [p["value"] for p in doc["points"]] == flown[:2] and not doc["complete"]
    assert "resumes" in capsys.readouterr().err


def test_breaking_point_table_and_figure(tmp_path):
    sweeps = [{"policy": p, "scenario": s, "over": "severity", "breaking_point": bp,
               "last_passing": 0.5, "non_monotone": [], "scenario_value": 0.7,
               "complete": True}
              for p, s, bp in (("a", "x", 0.6), ("b", "x", None), ("a", "y", 0.2))]
    table = sw.breaking_point_table(sweeps)
    assert table["cells"]["x"]["b"]["breaking_point"] is None
    md = sw.breaking_point_markdown(table)
    assert "| x | 0.60 | passes all |" in md and "| y | 0.20 | – |" in md
    assert sw.plot_breaking_points(table, tmp_path / "bp.png").stat().st_size > 0


# ------------------------------------------------------------------ one real sweep
@pytest.mark.slow
def test_a_real_short_sweep(tmp_path):
    out = sw.sweep("conventional", "aileron-stuck", "severity", tmp_path / "s.json",
                   episodes=1, env_kwargs={"duration_s": 12.0}, max_evaluations=2)
    assert [p["value"] for p in out["points"]] == [0.0, 1.0]
    assert all(p["error"] is None and p["nmae_mean"] is not None for p in out["points"])
    assert out["points"][0]["passed"]  # the healthy aircraft passes the easy end


def test_the_breaking_points_script_writes_the_cards_table(benchmark_script, tmp_path,
                                                           monkeypatch):
    script = benchmark_script("breaking_points.py")
    flown: list[tuple[str, str]] = []

    def fake_sweep(policy, scenario, over, path, **kw):
        flown.append((policy, scenario))
        return {"policy": policy, "scenario": scenario, "over": over, "breaking_point": 0.5,
                "last_passing": 0.45, "non_monotone": [], "scenario_value": 0.7,
                "complete": True}

    monkeypatch.setattr(script, "sweep", fake_sweep)
    assert script.main(["--policies", "a,b", "--episodes", "1", "--out", str(tmp_path)]) == 0
    assert len(flown) == 2 * len(script.KINDS)
    table = json.loads((tmp_path / "breaking_points.json").read_text())
    assert table["policies"] == ["a", "b"] and set(table["scenarios"]) == set(
        script.KINDS.values())
    assert (tmp_path / "breaking_points.png").stat().st_size > 0
    assert "0.50" in (tmp_path / "breaking_points.md").read_text()


def test_control_judges_survival_inside_the_envelope_not_tracking():
    from ftfc_gym.assessment.report import CriterionResult, Report

    def report(*failed: str) -> Report:
        names = [("tracking_nmae", "tracking"), ("bank_max", "envelope"),
                 ("survived", "survival")]
        crit = tuple(CriterionResult(n, 0.0, 1.0, n not in failed, "test", category=c)
                     for n, c in names)
        return Report("rate", {}, crit)

    tracking_lost = report("tracking_nmae")
    assert not sw.judged_passed(tracking_lost, "all")
    assert sw.judged_passed(tracking_lost, "control")
    assert not sw.judged_passed(report("bank_max"), "control")
    assert not sw.judged_passed(report("survived"), "control")
    assert sw.judged_passed(report(), "all") and sw.judged_passed(report(), "control")


def test_the_judge_reaches_the_json_and_a_rerun_with_another_is_refused(tmp_path,
                                                                        monkeypatch):
    judges: list[str] = []

    def evaluate_value(policy, env, sc, over, v, seed, episodes, kwargs, judge="all"):
        judges.append(judge)
        return sw.SweepPoint(value=v, passed=v > 240.0, passes=int(v > 240.0), episodes=1)

    monkeypatch.setattr(sw, "_evaluate_value", evaluate_value)
    path = tmp_path / "s.json"
    out = sw.sweep("conventional", "el-al-1862-approach", "airspeed", path, judge="control")
    assert set(judges) == {"control"} and out["judge"] == "control"
    assert "survive inside the flight envelope" in out["passing_rule"]
    with pytest.raises(sw.SweepError):
        sw.sweep("conventional", "el-al-1862-approach", "airspeed", path)
