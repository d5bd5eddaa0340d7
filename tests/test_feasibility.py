"""The trim-based feasibility analysis: a healthy aircraft trims with margins, a stuck surface
is held where it jammed, both rudders hard over cannot be trimmed out, the reconstructed El Al
damage needs far more lateral control at the approach than the undamaged aircraft, and the
trim in place balances the damage the fault layer has applied (the damaged episode start)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftfc_gym.aircraft.effectors import ENGINE_NAMES, PAPER_SURFACES
from ftfc_gym.aircraft.fault_layer import FaultLayer
from ftfc_gym.aircraft.faults import RudderHardover, SurfaceStuck, el_al_1862
from ftfc_gym.aircraft.feasibility import (
    AXES,
    FeasibilityConfig,
    analyse,
    effector_plan,
    trim_in_place,
)
from ftfc_gym.aircraft.plant import Plant
from ftfc_gym.envs.scenarios import el_al_approach_condition

DEG = math.pi / 180.0
ROLL_SURFACES = ("aileron_left_inboard", "aileron_right_inboard", "aileron_left_outboard",
                 "aileron_right_outboard")


@pytest.fixture(scope="module")
def plant() -> Plant:
    return Plant(model="v1")


def test_the_healthy_aircraft_trims_with_positive_margins(plant):
    r = analyse("FC5", None, plant=plant)
    assert r.feasible, r.reason
    assert max(abs(v) for v in r.residuals.values()) < 1e-3
    for axis in AXES:
        assert r.margins[axis].up > 0.0 and r.margins[axis].down > 0.0
        assert r.margins[axis].margin > 0.5
    assert r.saturated == ()
    assert plant.effectiveness(0) == 1.0 and plant["aero/ftfc/damage-dcl"] == 0.0  # restored


def test_a_surface_stuck_where_it_was_keeps_its_onset_position(plant):
    stuck = SurfaceStuck("elevator_left_outboard", 0.0)
    healthy = plant.trim("FC5")
    onset = healthy.position("elevator_left_outboard")
    r = analyse("FC5", (SurfaceStuck("aileron_left_inboard", 0.0, 8.0 * DEG), stuck),
                plant=plant)
    assert r.feasible, r.reason
    assert "aileron_left_inboard" not in r.free and "elevator_left_outboard" not in r.free
    assert r.positions["aileron_left_inboard"] == pytest.approx(8.0 * DEG)
    assert r.positions["elevator_left_outboard"] == pytest.approx(onset)
    # the other roll surfaces take out the jammed aileron's rolling moment
    assert r.positions["aileron_right_inboard"] < -1.0 * DEG or r.positions["spoiler_1"] > 0
    assert r.margins["roll"].margin < analyse("FC5", None, plant=plant).margins["roll"].margin


def test_both_rudders_hard_over_cannot_be_trimmed_out_wings_level(plant):
    # FC5, the rudder-hardover-both scenario: the ratio changer lets the rudders reach
    # about a third of their travel there, and that is more than the rest can balance
    r = analyse("FC5", RudderHardover(0.0, 1), plant=plant)
    assert not r.feasible
    assert "unbalanced" in r.reason
    assert abs(r.beta) > 5.0 * DEG  # it sideslips as far as it can without balancing
    healthy = plant.trim("FC5")
    plan = effector_plan(RudderHardover(0.0, 1), plant.model, healthy.condition,
                         plant["velocities/vc-kts"], healthy.positions)
    assert plan.mode["rudder_upper"] == plan.mode["rudder_lower"] == "fixed"
    assert 0.0 < plan.fixed["rudder_upper"] < 25.0 * DEG


def test_a_bad_bank_angle_is_refused_with_the_valid_range(plant):
    with pytest.raises(ValueError, match="60 deg"):
        analyse("FC5", None, plant=plant, phi_rad=2.0)
    with pytest.raises(ValueError, match="finite number > 0"):
        FeasibilityConfig(force_tolerance=0.0)


def test_the_el_al_damage_needs_far_more_lateral_control_at_the_approach(plant):
    fc = el_al_approach_condition(vcas_kts=APPROACH_KTS, flap_deg=0.0)
    damaged = analyse(fc, el_al_1862(0.0), plant=plant, free_flight_path=True)
    undamaged = analyse(fc, None, plant=plant, free_flight_path=True)
    assert damaged.feasible and undamaged.feasible
    ail_damaged = damaged.deflection_deg(ROLL_SURFACES)
    ail_undamaged = undamaged.deflection_deg(ROLL_SURFACES)
    assert ail_undamaged < 1.0
    assert ail_damaged > 5.0
    weak = min(damaged.margins["roll"].up, damaged.margins["roll"].down)
    assert weak < 0.65 * min(undamaged.margins["roll"].up, undamaged.margins["roll"].down)


APPROACH_KTS = 260.0


def test_effectors_a_policy_does_not_command_stay_at_their_onset_positions(plant):
    r = analyse("FC5", None, plant=plant, controlled=(*PAPER_SURFACES, *ENGINE_NAMES))
    assert r.feasible, r.reason
    assert not any(n.startswith("spoiler") for n in r.free)
    assert all(r.positions[f"spoiler_{k}"] == 0.0 for k in range(1, 13))
    assert set(r.free) <= {*PAPER_SURFACES, *ENGINE_NAMES}


def test_a_trim_in_place_balances_the_damage_the_fault_layer_has_applied(plant):
    faults = el_al_1862(0.0)
    healthy = plant.trim(el_al_approach_condition(vcas_kts=APPROACH_KTS))
    layer = FaultLayer(plant, faults)
    layer.reset(healthy.engines_running)
    layer.apply(0.0, healthy.positions)  # the separation, the damage, systems 3 and 4
    try:
        r, trim = trim_in_place(plant, faults, healthy, common_throttle=True)
        assert r.feasible and trim.converged, r.reason
        assert r.throttles[0] == r.throttles[1] > 0.0 == r.throttles[2] == r.throttles[3]
        assert trim.engines_running == (True, True, False, False)
        assert trim.throttle == pytest.approx(r.throttles[0])
        assert r.deflection_deg(ROLL_SURFACES) > 5.0  # it holds the damage's rolling moment
        acc = plant.accelerations_at(trim.positions)  # the plant is left at that trim
        assert float(np.max(np.abs(acc[3:]))) < 1e-3
        own = trim_in_place(plant, faults, healthy,
                            controlled=(*PAPER_SURFACES, *ENGINE_NAMES))[0]
        assert all(own.positions[f"spoiler_{k}"] == 0.0 for k in range(1, 13))
        assert own.throttles[0] != own.throttles[1]  # each engine its own throttle
    finally:
        layer.clear()
