"""Tests of ftfc_gym.assessment on synthetic trajectories with known answers."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ftfc_gym.assessment import (
    AssessmentError,
    AssessmentLimits,
    CriteriaError,
    Event,
    MissingChannelError,
    Trajectory,
    TrajectoryError,
    assess,
    load_criteria,
    render_markdown_table,
)
from ftfc_gym.assessment import metrics as m
from ftfc_gym.assessment.criteria import Criterion, criteria_for_task

DEG = math.pi / 180.0
KT = 1852.0 / 3600.0
FT = 0.3048
DT = 0.1


def level_flight(duration: float = 60.0, events=(), **channels) -> Trajectory:
    """A steady, wings-level cruise at 6000 m, 150 m/s CAS/EAS; keyword channels override."""
    t = np.arange(0.0, duration + DT / 2, DT)
    ones = np.ones_like(t)
    base = {
        "p": 0.0, "q": 0.0, "r": 0.0, "phi": 0.0, "theta": 2.0 * DEG, "psi": 0.0,
        "heading": 0.0, "alpha": 2.0 * DEG, "beta": 0.0, "gamma": 0.0, "vtas": 200.0,
        "vcas": 150.0, "mach": 0.65, "qbar": 0.5 * 1.225 * 150.0**2, "altitude": 6000.0,
        "nz": 1.0, "vertical_speed": 0.0,
    }
    data = {k: v * ones for k, v in base.items()}
    for k, v in channels.items():
        data[k] = v(t) if callable(v) else np.asarray(v, dtype=float) * ones
    return Trajectory(time=t, channels=data, events=tuple(events), meta={"scenario": "test"})


# ---------------------------------------------------------------- trajectory


def test_channel_error_lists_available_channels():
    traj = level_flight()
    with pytest.raises(KeyError) as info:
        traj.channel("ref/q")
    assert isinstance(info.value, MissingChannelError)
    assert "ref/q" in str(info.value) and "'alpha'" in str(info.value)


def test_dt_duration_slice_and_tracked_states():
    traj = level_flight(duration=10.0, events=[Event(5.0, "fault_onset", "x")],
                        **{"ref/q": 0.0})
    assert traj.dt == pytest.approx(DT)
    assert traj.duration == pytest.approx(10.0)
    assert traj.tracked_states() == ("q",)
    part = traj.slice(2.0, 4.0)
    assert part.time[0] == pytest.approx(2.0) and part.time[-1] == pytest.approx(4.0)
    assert part.events == ()
    assert traj.slice(4.0, 6.0).events[0].kind == "fault_onset"
    with pytest.raises(TrajectoryError, match="no samples"):
        traj.slice(20.0, 30.0)


def test_round_trip_through_json_keeps_data_and_nan():
    traj = level_flight(duration=2.0, events=[Event(1.0, "termination", "crash")],
                        **{"ref/phi": lambda t: 0.1 * t})
    alpha = np.array(traj.channel("alpha"))
    alpha[3] = np.nan
    traj = Trajectory(traj.time, {**traj.channels, "alpha": alpha}, traj.events, traj.meta)
    text = json.dumps(traj.to_dict(), allow_nan=False)
    back = Trajectory.from_dict(json.loads(text))
    assert back.names == traj.names
    np.testing.assert_allclose(back.channel("ref/phi"), traj.channel("ref/phi"))
    assert np.isnan(back.channel("alpha")[3])
    assert back.events == traj.events and back.meta["scenario"] == "test"
    with pytest.raises(TrajectoryError, match="valid keys"):
        Trajectory.from_dict({**traj.to_dict(), "extra": 1})


@pytest.mark.parametrize("values", [
    np.array([0.1, -0.0, 1e300, np.nan, np.inf, -np.inf]),
    np.array([0.25, 3.0], dtype=np.float32),
    np.array([1, -2, 3]), np.array([3, 4], dtype=np.uint8),
    np.array([True, False]), np.zeros(0),
    np.array([[1.0, np.nan], [2.0, 3.0]]),  # 2-D: the element-wise path
])
def test_jsonable_arrays_convert_as_element_by_element(values):
    """The 1-D numeric fast path gives the list the element-wise conversion gives: the same
    Python types and values, non-finite floats as None."""
    from ftfc_gym.assessment.trajectory import _jsonable

    fast = _jsonable(values)
    slow = [_jsonable(v) for v in values.tolist()]
    assert json.dumps(fast, allow_nan=False) == json.dumps(slow, allow_nan=False)
    flat = lambda x: [y for v in x for y in (flat(v) if isinstance(v, list) else [v])]  # noqa: E731
    assert [type(v) for v in flat(fast)] == [type(v) for v in flat(slow)]


def test_structure_errors_name_the_channel():
    with pytest.raises(TrajectoryError, match="'q' has 3 samples but time has 4"):
        Trajectory(np.arange(4.0), {"q": np.zeros(3)})
    with pytest.raises(TrajectoryError, match="strictly increasing"):
        Trajectory(np.array([0.0, 1.0, 1.0]), {})
    with pytest.raises(TrajectoryError, match="valid kinds"):
        Event(1.0, "crash")


def test_nan_in_channel_raises_naming_the_channel():
    traj = level_flight(alpha=lambda t: np.where(t > 3.0, np.nan, 0.03))
    with pytest.raises(TrajectoryError, match=r"channel 'alpha'.*non-finite.*t=3\.1"):
        traj.validate()
    with pytest.raises(TrajectoryError, match="'alpha'"):
        assess(traj, "rate")


# ---------------------------------------------------------------- metrics


def test_nmae_of_known_offset():
    amp, offset = 4.0 * DEG, 0.2 * DEG
    ref = lambda t: amp * np.sin(2 * np.pi * t / 10.0)  # noqa: E731
    traj = level_flight(q=lambda t: ref(t) - offset, **{"ref/q": ref})
    span = np.ptp(traj.channel("ref/q"))
    assert span == pytest.approx(2 * amp, rel=1e-3)
    report = assess(traj, "rate")
    assert report.metrics["nmae/q"] == pytest.approx(offset / span)
    assert report.metrics["rmse/q"] == pytest.approx(offset)
    assert report.metrics["max_error/q"] == pytest.approx(offset)
    assert report.metrics["nmae_mean"] == pytest.approx(offset / span)
    assert report.result("tracking_nmae").passed  # 1.25 % <= 10 %


def test_constant_reference_uses_the_floor():
    traj = level_flight(beta=0.5 * DEG, **{"ref/beta": 0.0})
    report = assess(traj, "attitude")
    # floor for beta is 2 deg (project default): 0.5 / 2 = 25 %
    assert m.NMAE_FLOORS["beta"] == pytest.approx(2.0 * DEG)
    assert report.metrics["nmae/beta"] == pytest.approx(0.25)
    assert not report.result("tracking_nmae").passed
    override = assess(traj, "attitude", floors={"beta": 5.0 * DEG})
    assert override.metrics["nmae/beta"] == pytest.approx(0.1)
    with pytest.raises(KeyError, match="no default nMAE floor for state 'x'"):
        m.nmae_floor("x")


def test_recovery_time_of_decaying_error():
    onset, e0, tau, band = 10.0, 5.0 * DEG, 4.0, m.RECOVERY_BANDS["q"]

    def q(t):
        return np.where(t >= onset, e0 * np.exp(-(t - onset) / tau), 0.0)

    traj = level_flight(q=q, events=[Event(onset, "fault_onset", "elevator stuck")],
                        **{"ref/q": 0.0})
    expected = tau * math.log(e0 / band)  # 6.44 s
    rec = m.recovery_time(traj.time, m.tracking_error(traj, "q"), onset, band)
    assert rec is not None and abs(rec - expected) <= DT
    report = assess(traj, "rate")
    assert report.metrics["fault_onset_s"] == onset
    assert abs(report.metrics["recovery_time_s"] - expected) <= DT
    res = report.result("fault_recovery_time")
    assert res.passed and abs(res.value - expected) <= DT


def test_recovery_never_and_not_applicable():
    stuck = level_flight(q=2.0 * DEG, events=[Event(10.0, "fault_onset")], **{"ref/q": 0.0})
    report = assess(stuck, "rate")
    assert report.metrics["recovery_time_s"] is None
    res = report.result("fault_recovery_time")
    assert res.value is None and not res.passed
    nominal = assess(level_flight(**{"ref/q": 0.0}), "rate")
    assert "fault_recovery_time" in nominal.not_applicable
    assert "recovery_time_s" not in nominal.metrics
    assert m.recovery_time(np.arange(5.0), np.zeros(5), 2.0, 0.1) == 0.0


def test_control_activity_and_saturation_time():
    t = np.arange(0.0, 10.05, DT)
    cmd = np.where(t >= 5.0, 0.1, 0.0)  # one step of 0.1 rad
    pos = np.clip(0.05 * t, -0.2, 0.2)  # reaches +0.2 rad at t = 4 s
    traj = level_flight(duration=10.0, **{"cmd/rudder_upper": cmd, "pos/rudder_upper": pos,
                                          "cmd/engine_1": 0.5})
    assert m.control_activity({"a": cmd, "b": np.full_like(t, 0.5)}) == pytest.approx(0.01)
    limits = AssessmentLimits(effector_limits={"rudder_upper": (-0.2, 0.2), "missing": (0, 1)})
    report = assess(traj, "rate", criteria=[], limits=limits)
    assert report.metrics["control_activity"] == pytest.approx(0.01)
    # saturated from t = 3.98 s (0.5 % of travel) to the end: samples 4.0..9.9 hold 0.1 s each
    assert report.metrics["saturation_time_s/rudder_upper"] == pytest.approx(6.0)
    assert "saturation_time_s/missing" not in report.metrics


def test_settling_and_overshoot_of_an_altitude_step():
    h0, dh, tau = 6000.0, 300.0, 8.0
    ref = lambda t: np.where(t >= 5.0, h0 + dh, h0)  # noqa: E731

    def h(t):  # second-order-like response with 10 % overshoot decaying
        s = np.clip(t - 5.0, 0.0, None)
        return h0 + dh * (1.0 - np.exp(-s / tau) * np.cos(s / tau * 2.0))

    traj = level_flight(duration=120.0, altitude=h, vertical_speed=0.0,
                        **{"ref/altitude": ref})
    crit = {c.name: c for c in load_criteria()}
    report = assess(traj, "altitude_change", criteria=[crit["altitude_overshoot"],
                                                       crit["altitude_settling_time"]])
    over = report.result("altitude_overshoot").value
    y = traj.channel("altitude")
    assert over == pytest.approx(np.max(y) - (h0 + dh))
    band = 50 * FT
    outside = np.flatnonzero(np.abs(y - (h0 + dh)) > band)
    assert report.result("altitude_settling_time").value == pytest.approx(
        traj.time[outside[-1] + 1] - 5.0)


def test_heading_overshoot_wraps_across_north():
    # turn right from 350 deg to 10 deg, overshooting to 13 deg
    ref = lambda t: np.where(t >= 1.0, 10.0 * DEG, 350.0 * DEG)  # noqa: E731

    def hdg(t):
        x = np.interp(t, [0.0, 1.0, 20.0, 30.0, 60.0], [350.0, 350.0, 373.0, 370.0, 370.0])
        return np.mod(x * DEG, 2 * math.pi)

    traj = level_flight(heading=hdg, **{"ref/heading": ref})
    crit = next(c for c in load_criteria() if c.name == "heading_overshoot")
    report = assess(traj, "heading_change", criteria=[crit])
    assert report.result("heading_overshoot").value == pytest.approx(3.0 * DEG)
    assert report.passed


# ---------------------------------------------------------------- criteria and reports


def test_shipped_criteria_have_sources_and_cover_tasks():
    crits = load_criteria()
    assert len({c.name for c in crits}) == len(crits)
    for c in crits:
        assert c.source.strip()
    by_name = {c.name: c for c in crits}
    assert by_name["nz_max"].limit == 2.5 and by_name["nz_min"].limit == -1.0
    assert by_name["bank_max"].limit == pytest.approx(45 * DEG)
    assert by_name["airspeed_max_vmo"].limit == pytest.approx(375 * KT)
    assert by_name["glideslope_deviation"].gate_height == pytest.approx(1000 * FT)
    for task in ("rate", "attitude", "altitude_change", "heading_change", "approach"):
        cats = {c.category for c in criteria_for_task(crits, task)}
        assert {"envelope", "survival"} <= cats


def test_level_flight_passes_and_limit_from_uses_caller_limits():
    traj = level_flight(**{"ref/q": 0.0})
    report = assess(traj, "rate")
    assert report.passed, report.failed
    assert report.metrics["constraint_violation_steps"] == 0
    strict = assess(traj, "rate", limits={"alpha_stall_warning_rad": 1.0 * DEG})
    assert strict.failed == ("alpha_max",)
    assert strict.result("alpha_max").limit == pytest.approx(1.0 * DEG)
    assert strict.metrics["constraint_violation_steps"] == traj.n_samples
    with pytest.raises(ValueError, match="valid keys"):
        AssessmentLimits.from_dict({"alpha_max": 0.2})


def test_constraint_violation_steps_counts_samples():
    # nz above 2.5 g at 10.0..11.0 s (11 samples), bank beyond 45 deg at 10.7..11.2 s
    # (6 samples), 4 of them shared
    def within(t, a, b):
        return (t >= a - 1e-6) & (t <= b + 1e-6)

    traj = level_flight(nz=lambda t: np.where(within(t, 10.0, 11.0), 2.8, 1.0),
                        phi=lambda t: np.where(within(t, 10.7, 11.2), 50 * DEG, 0.0),
                        **{"ref/q": 0.0})
    report = assess(traj, "rate")
    assert set(report.failed) == {"nz_max", "bank_max"}
    assert report.metrics["constraint_violation_steps"] == 11 + 6 - 4


def test_episode_ending_early():
    traj = level_flight(duration=20.0, events=[Event(20.0, "termination", "nz limit")],
                        nz=lambda t: 1.0 + 0.05 * t, **{"ref/q": 0.0})
    report = assess(traj, "rate")
    assert report.metrics["survived"] is False
    assert report.metrics["duration_s"] == pytest.approx(20.0)
    assert not report.result("survived").passed
    assert report.result("nz_max").value == pytest.approx(2.0)  # over what exists
    assert report.result("nz_max").passed
    assert not report.passed and report.failed == ("survived",)
    truncated = level_flight(duration=20.0, events=[Event(20.0, "truncation")])
    assert truncated.survived


def test_missing_channel_for_a_criterion_is_a_clear_error():
    traj = level_flight(altitude_agl=200.0, **{"ref/altitude": 6000.0})
    with pytest.raises(AssessmentError, match="glideslope_deviation.*'glideslope_dev'"):
        assess(traj, "approach", criteria=[c for c in load_criteria()
                                           if c.name == "glideslope_deviation"],
               limits=None)


def test_approach_criteria_gated_by_height():
    def agl(t):
        return 600.0 - 3.0 * t  # 600 m down to 420 m at 60 s, then below the 1000 ft gate

    kwargs = {"altitude_agl": agl, "glideslope_dev": 0.2 * DEG, "localiser_dev": 0.0,
              "vertical_speed": -3.0, "ref/vcas": 150.0}
    high = assess(level_flight(**kwargs), "approach")
    assert "glideslope_deviation" in high.not_applicable
    low = assess(level_flight(duration=120.0, **kwargs), "approach")
    assert low.result("glideslope_deviation").passed
    # a 0.5 deg excursion above the gate does not count, one below it does
    gs_above = lambda t: np.where(t < 30.0, 0.5 * DEG, 0.2 * DEG)  # noqa: E731
    gs_below = lambda t: np.where(t > 110.0, 0.5 * DEG, 0.2 * DEG)  # noqa: E731
    ok = assess(level_flight(duration=120.0, **{**kwargs, "glideslope_dev": gs_above}),
                "approach")
    bad = assess(level_flight(duration=120.0, **{**kwargs, "glideslope_dev": gs_below}),
                 "approach")
    assert ok.result("glideslope_deviation").passed
    assert not bad.result("glideslope_deviation").passed


YAML_ONE = """
version: 1
criteria:
  - name: gentle_bank
    metric: max_abs
    params: {channel: phi}
    limit_deg: 10
    comparison: "<="
    applies_to: [rate]
    category: envelope
    source: project default (test)
"""


def test_user_supplied_criteria_file(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(YAML_ONE)
    crits = load_criteria(path)
    assert [c.name for c in crits] == ["gentle_bank"]
    assert crits[0].limit == pytest.approx(10 * DEG) and crits[0].display_unit == "deg"
    traj = level_flight(phi=lambda t: 12 * DEG * np.sin(t / 5.0), **{"ref/q": 0.0})
    report = assess(traj, "rate", criteria=crits)
    assert [r.name for r in report.criteria] == ["gentle_bank"]
    assert not report.passed
    assert report.result("gentle_bank").value == pytest.approx(12 * DEG, rel=1e-3)
    assert assess(traj, "heading_change", criteria=crits).criteria == ()


def test_unknown_yaml_key_lists_valid_keys(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(YAML_ONE.replace("limit_deg: 10", "limt_deg: 10"))
    with pytest.raises(CriteriaError, match=r"unknown key\(s\) \['limt_deg'\].*valid keys.*"
                                            r"'limit_from'"):
        load_criteria(path)
    path.write_text(YAML_ONE.replace("metric: max_abs", "metric: maximum"))
    with pytest.raises(CriteriaError, match=r"unknown metric 'maximum'.*'max_abs'"):
        load_criteria(path)
    path.write_text(YAML_ONE + "extras: 1\n")
    with pytest.raises(CriteriaError, match=r"top-level key\(s\) \['extras'\].*'criteria'"):
        load_criteria(path)
    path.write_text(YAML_ONE.replace("{channel: phi}", "{chanel: phi}"))
    with pytest.raises(CriteriaError, match=r"unknown parameter\(s\) \['chanel'\].*'channel'"):
        load_criteria(path)
    path.write_text(YAML_ONE.replace("[rate]", "[cruise]"))
    with pytest.raises(CriteriaError, match="valid task types"):
        load_criteria(path)


def test_criterion_requires_source_and_one_limit():
    with pytest.raises(CriteriaError, match="'source' is required"):
        Criterion("x", "max", "<=", ("all",), "", limit=1.0, params={"channel": "nz"})
    with pytest.raises(CriteriaError, match="exactly one"):
        Criterion("x", "max", "<=", ("all",), "s", params={"channel": "nz"})


def test_report_to_dict_is_json_serialisable():
    traj = level_flight(q=2.0 * DEG, events=[Event(5.0, "fault_onset"),
                                             Event(60.0, "termination")],
                        **{"ref/q": 0.0, "cmd/elevator_left_inboard": 0.0})
    report = assess(traj, "rate")
    data = report.to_dict()
    text = json.dumps(data, allow_nan=False)
    back = json.loads(text)
    assert set(back) >= {"metrics", "criteria", "passed"}
    assert back["passed"] is False
    assert back["metrics"]["constraint_violation_steps"] == 0
    assert isinstance(back["metrics"]["n_samples"], int)
    for entry in back["criteria"]:
        assert set(entry) == {"name", "value", "limit", "passed", "source", "display_unit",
                              "value_display", "limit_display"}
    rec = next(e for e in back["criteria"] if e["name"] == "fault_recovery_time")
    assert rec["value"] is None and rec["passed"] is False


def test_markdown_table_marks_and_metrics():
    good = assess(level_flight(**{"ref/q": 0.0}), "rate")
    bad = assess(level_flight(nz=3.0, **{"ref/q": 0.0}), "rate")
    text = render_markdown_table([("NDI+MPC", good), ("SAC | v2", bad)], show_values=True)
    lines = text.splitlines()
    assert lines[0].startswith("| policy | passed | nMAE %")
    assert "nz_max" in lines[0] and "fault_recovery_time" in lines[0]
    row_good, row_bad = lines[2], lines[3]
    assert row_good.startswith("| NDI+MPC | ✓ |") and "n/a" in row_good
    assert row_bad.startswith("| SAC \\| v2 | ✗ |") and "✗ 3" in row_bad
    assert "14 CFR 25.337(b)" in text and "value <= 45 deg" in text


def test_assessment_imports_no_other_ftfc_gym_subpackage():
    import ast
    from pathlib import Path

    import ftfc_gym.assessment as pkg

    root = Path(pkg.__file__).parent
    for path in root.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                # the package root's dependency-free utilities: config helper, unit table
                if name.startswith("ftfc_gym") and name not in ("ftfc_gym._config",
                                                                 "ftfc_gym.units"):
                    assert name.startswith("ftfc_gym.assessment"), (path.name, name)


def test_trajectory_data_is_read_only():
    traj = level_flight(duration=1.0)
    with pytest.raises(ValueError):
        traj.channel("q")[0] = 1.0
    with pytest.raises(TypeError):
        traj.channels["q"] = np.zeros(traj.n_samples)  # type: ignore[index]


def test_hold_deviation_during_a_manoeuvre_ignores_what_came_before():
    """Regression: a heading change's altitude hold is judged during the turn, so an excursion
    before the turn starts (e.g. levelling off from a climb) does not fail it."""
    from ftfc_gym.assessment.evaluators import CRITERION_METRICS

    t = np.linspace(0.0, 60.0, 601)
    alt = 1000.0 + np.where(t < 20.0, 40.0 * np.sin(np.pi * t / 20.0), 5.0)
    heading_ref = np.where(t < 20.0, 0.0, 0.5)
    traj = Trajectory(t, {"altitude": alt, "heading": heading_ref, "ref/heading": heading_ref})
    hold = CRITERION_METRICS["hold_deviation"]
    assert hold.evaluate(traj, {"channel": "altitude"}) == pytest.approx(40.0, abs=0.1)
    assert hold.evaluate(traj, {"channel": "altitude", "during": "heading"}) == pytest.approx(5.0)


def test_recovery_time_ignores_a_later_manoeuvre():
    """Regression: a reference manoeuvre flown long after the fault (the runaway scenario's
    second doublet) is not part of the recovery; the error must stay in band for the hold time."""
    from ftfc_gym.assessment.metrics import RECOVERY_HOLD_S, recovery_time

    t = np.linspace(0.0, 40.0, 4001)
    err = np.where((t >= 10.0) & (t < 12.0), 1.0, 0.0)  # fault transient 10-12 s
    err = err + np.where((t >= 24.0) & (t < 25.0), 1.0, 0.0)  # a later manoeuvre's lag
    assert recovery_time(t, err, 10.0, 0.1) == pytest.approx(2.0, abs=0.02)
    # a transient that comes back within the hold time is not yet a recovery
    flicker = np.where((t >= 10.0) & (t < 11.0), 1.0, 0.0) + np.where(
        (t >= 11.0 + RECOVERY_HOLD_S / 2) & (t < 13.0 + RECOVERY_HOLD_S / 2), 1.0, 0.0)
    assert recovery_time(t, flicker, 10.0, 0.1) == pytest.approx(3.0 + RECOVERY_HOLD_S / 2,
                                                                  abs=0.02)
    assert recovery_time(t, np.ones_like(t), 10.0, 0.1) is None


def test_shipped_criteria_parsed_once_and_user_files_read_fresh(tmp_path):
    """The shipped file is parsed once per process (campaign time); a user's file is read on
    every call, so an edit between calls is seen."""
    assert load_criteria() is load_criteria()
    shipped = (Path(__file__).parents[1] / "ftfc_gym" / "assessment" / "data" / "criteria.yaml")
    user = tmp_path / "mine.yaml"
    user.write_text(shipped.read_text(encoding="utf-8"), encoding="utf-8")
    first = load_criteria(user)
    assert [c.name for c in first] == [c.name for c in load_criteria()]
    user.write_text("criteria: [\n", encoding="utf-8")
    with pytest.raises(CriteriaError, match="not valid YAML"):
        load_criteria(user)


def test_criterion_json_gives_the_display_unit_beside_si():
    """A criterion's JSON carries its value and limit in SI and in the unit reports show."""
    import math

    from ftfc_gym.assessment.report import CriterionResult

    d = CriterionResult("bank_max", math.radians(30.0), math.radians(60.0), True, "src",
                        display_unit="deg").to_dict()
    assert d["display_unit"] == "deg"
    assert d["value_display"] == pytest.approx(30.0) and d["limit_display"] == pytest.approx(60.0)
    assert d["value"] == pytest.approx(math.radians(30.0))
    none = CriterionResult("settle", None, 5.0, False, "src", display_unit="s").to_dict()
    assert none["value_display"] is None and none["limit_display"] == 5.0


def test_the_like_for_like_nmae_floors_at_10_deg_on_the_attitude_task():
    """nmae_dvk_mean is Dally & van Kampen's nMAE: the same mean over pitch, bank and sideslip
    with a 10 deg floor (ours: 5 deg, and 2 deg for sideslip), so a 1 deg sideslip error costs
    a fifth of what it costs in nmae_mean when the reference barely moves."""
    import math

    import numpy as np

    from ftfc_gym.assessment.metrics import summary_metrics
    from ftfc_gym.assessment.trajectory import Trajectory

    t = np.linspace(0.0, 10.0, 101)
    one = math.radians(1.0)
    ch = {"theta": 0 * t, "ref/theta": 0 * t, "phi": 0 * t, "ref/phi": 0 * t,
          "beta": 0 * t + one, "ref/beta": 0 * t}
    m = summary_metrics(Trajectory(time=t, channels=ch))
    assert m["nmae/beta"] == pytest.approx(0.5)  # 1 deg over our 2 deg floor
    assert m["nmae_dvk_mean"] == pytest.approx(0.1 / 3)  # 1 deg over 10 deg, mean of three
    rate_only = summary_metrics(Trajectory(time=t, channels={"p": 0 * t, "ref/p": 0 * t}))
    assert "nmae_dvk_mean" not in rate_only


def test_relative_settling_time_is_when_values_stay_near_their_final_value():
    from ftfc_gym.assessment.metrics import relative_settling_time

    t = np.arange(0.0, 10.0, 0.5) + 100.0
    v = np.where(t < 104.0, 2.0, 1.0)
    v[t == 106.0] = 1.2  # one more excursion past the 10 % band
    assert relative_settling_time(t, v, 0.1) == pytest.approx(106.5)
    assert relative_settling_time(t, np.ones_like(t), 0.1) == pytest.approx(100.0)
    assert relative_settling_time(t, np.zeros_like(t), 0.1) is None
