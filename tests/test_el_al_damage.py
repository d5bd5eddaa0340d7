"""The reconstructed El Al 1862 damage: its dependence on angle of attack and flaps, what the
fault layer does with it on each plant version, and the hydraulic systems it takes out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftfc_gym.aircraft.effectors import EFFECTORS
from ftfc_gym.aircraft.el_al_damage import (
    DAMAGED_SPAN,
    OUTER_WING_SPAN,
    ElAlDamage,
    damage_increments,
    span_area_fraction,
    span_centroid,
)
from ftfc_gym.aircraft.fault_layer import FaultLayer
from ftfc_gym.aircraft.faults import (
    SEPARATION_DCL_PER_SEVERITY,
    EngineSeparation,
    HydraulicLoss,
    el_al_1862,
)
from ftfc_gym.aircraft.plant import Plant

DEG = math.pi / 180.0


def test_the_lift_loss_grows_with_angle_of_attack():
    losses = [damage_increments(a * DEG, 0.4, 0.0)[0] for a in (0.0, 3.0, 6.0, 9.0, 12.0)]
    assert all(x < 0.0 for x in losses)
    assert all(b < a for a, b in zip(losses, losses[1:], strict=False))


def test_flaps_add_the_asymmetry_of_the_left_wing_only_flaps():
    clean = damage_increments(5.0 * DEG, 0.3, 0.0)
    flaps10 = damage_increments(5.0 * DEG, 0.3, 10.0)
    flaps20 = damage_increments(5.0 * DEG, 0.3, 20.0)
    assert flaps20[0] < flaps10[0] < clean[0] < 0.0
    assert flaps20[1] > flaps10[1] > clean[1] > 0.0  # drag rises with the lost lift
    # without the asymmetry the flapped loss is the damaged span's share of more lift only
    sym = damage_increments(5.0 * DEG, 0.3, 10.0, damage=ElAlDamage(flap_asymmetry=False))
    assert flaps10[0] < sym[0] < clean[0]


def test_the_damage_sits_on_the_right_wing_between_and_beyond_the_pylons():
    for flap in (0.0, 10.0, 20.0):
        _, _, arm = damage_increments(6.0 * DEG, 0.3, flap)
        assert span_centroid(DAMAGED_SPAN) - 1e-12 <= arm <= span_centroid(OUTER_WING_SPAN)
    assert span_area_fraction((0.0, 1.0)) == pytest.approx(0.5)
    assert 0.1 < span_area_fraction(DAMAGED_SPAN) < span_area_fraction(OUTER_WING_SPAN) < 0.3


def test_severity_scales_the_damage_and_zero_is_none():
    one = damage_increments(6.0 * DEG, 0.3, 10.0, severity=1.0)
    two = damage_increments(6.0 * DEG, 0.3, 10.0, severity=2.0)
    assert two[0] == pytest.approx(2.0 * one[0])
    assert damage_increments(6.0 * DEG, 0.3, 10.0, severity=0.0)[:2] == (0.0, 0.0)


@pytest.mark.parametrize("bad", [{"lift_loss_fraction": 1.5}, {"drag_per_lost_lift": -0.1},
                                 {"flap_asymmetry": 1}])
def test_bad_damage_parameters_name_the_value_and_the_range(bad):
    with pytest.raises(ValueError, match="valid"):
        ElAlDamage(**bad)


def test_the_reconstruction_damages_one_wing_only():
    with pytest.raises(ValueError, match="one wing"):
        EngineSeparation((2, 3), 1.0, damage_model="el-al-1862")
    with pytest.raises(ValueError, match="valid: \\['uniform', 'el-al-1862'\\]"):
        EngineSeparation((3, 4), 1.0, damage_model="smaili")


def _fly(version: str, faults, seconds: float, pitch_up: float = 0.0):
    plant = Plant(model=version)
    layer = FaultLayer(plant, faults)
    layer.clear()
    trim = plant.trim("ElAl1862")
    layer.reset(trim.engines_running)
    cmd = trim.positions.copy()
    elevators = [e.index for e in EFFECTORS if e.group == "elevator"]
    damage = []
    for k in range(int(seconds / 0.02)):
        if k * 0.02 > 0.5:
            cmd[elevators] = trim.positions[elevators] - pitch_up
        plant.set_commands(layer.apply(k * 0.02, cmd))
        plant.step(2)
        damage.append((plant["aero/ftfc/damage-dcl"], plant["aero/alpha-rad"]))
    return plant, layer, np.array(damage)


def test_v1_flies_the_reconstruction_which_follows_the_angle_of_attack():
    _, layer, damage = _fly("v1", el_al_1862(onset_s=0.0), 3.0, pitch_up=5.0 * DEG)
    dcl, alpha = damage[:, 0], damage[:, 1]
    assert np.all(dcl < 0.0)
    assert np.ptp(dcl) > 0.005  # it changes as the angle of attack does
    grew = alpha[-1] > alpha[0]
    assert (dcl[-1] < dcl[0]) == grew
    report = layer.truth(3.0)
    assert report.damage_dcl == pytest.approx(dcl[-1])
    assert report.damage_arm > 0.0


def test_v0_keeps_the_uniform_damage():
    _, layer, damage = _fly("v0", el_al_1862(onset_s=0.0), 1.0, pitch_up=5.0 * DEG)
    assert np.all(damage[:, 0] == SEPARATION_DCL_PER_SEVERITY)
    assert layer.truth(1.0).damage_dcl == SEPARATION_DCL_PER_SEVERITY


def _expected_lost(lost: set[int]) -> set[str]:
    """The surfaces (and gear) the v1 per-panel map leaves without pressure."""
    return {e.name for e in EFFECTORS if e.panel_hydraulics
            and set(e.panel_hydraulics) <= lost and e.on_hydraulic_loss != "none"}


@pytest.mark.parametrize("faults", [el_al_1862(onset_s=0.0), (HydraulicLoss((3, 4), 0.0),)],
                         ids=["separation", "hydraulic-loss-1-4"])
def test_losing_systems_3_and_4_leaves_exactly_the_maps_panels(faults):
    _, layer, _ = _fly("v1", faults, 0.1)
    not_normal = {e.name for e in EFFECTORS if e.group not in ("engine",)
                  and layer.mode(e.name) != "normal"}
    assert not_normal == _expected_lost({3, 4})
    # the map's panels, by name (so the test fails if the map changes under it)
    assert not_normal == {"aileron_right_outboard", "elevator_right_inboard",
                          "elevator_right_outboard", "flap_outboard",
                          *(f"spoiler_{k}" for k in (1, 4, 5, 6, 7, 8, 9, 12))}
    assert layer.mode("elevator_right_outboard") == "floating"
    assert layer.hydraulics == (True, True, False, False)
