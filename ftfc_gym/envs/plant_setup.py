"""Episode set-up of the plant beyond the trim: seeds, start heading, steady wind, turbulence.

One function, :func:`start_episode`, composes the named set-up steps of
:class:`~ftfc_gym.aircraft.plant.Plant` from the episode's scenario: the env never writes a
JSBSim property itself. A steady wind is *trimmed in*
(:meth:`~ftfc_gym.aircraft.plant.Plant.trim_in_steady_wind`), so the air-relative state is the
calm-air trim and the aircraft drifts with the air mass.
"""

from __future__ import annotations

from typing import Any

from ftfc_gym.aircraft.geometry import KT
from ftfc_gym.envs.disturbances import TURBULENCE_PRESETS, Disturbances

__all__ = ["start_episode"]


def start_episode(plant: Any, condition: Any, reference: Any, dist: Disturbances, seed: int
                  ) -> tuple[Any, tuple[float, float, float, float, float, float]]:
    """Seed, trim and set up ``plant`` for an episode: the trim at ``condition``, the start
    heading and position of an approach ``reference``, the steady wind trimmed in, the
    turbulence of ``dist`` (a preset of :data:`~ftfc_gym.envs.disturbances.TURBULENCE_PRESETS`).
    Returns (the :class:`~ftfc_gym.aircraft.trim.TrimResult`, the local frame of
    :meth:`~ftfc_gym.aircraft.plant.Plant.geodetic_origin`)."""
    from ftfc_gym.guidance import Approach

    plant.seed(seed)
    trim = plant.trim(condition)
    offset = (0.0, 0.0)
    if isinstance(reference, Approach):
        init = reference.initial_position()
        offset = (init["north"], init["east"])
        plant.set_heading(init["psi"])
    plant.trim_in_steady_wind(dist.wind_north, dist.wind_east, dist.wind_down)
    if dist.turbulence != "none":
        wind_kt, severity = TURBULENCE_PRESETS[dist.turbulence]
        plant.set_turbulence(wind_kt * KT, severity)
    return trim, plant.geodetic_origin(condition.altitude_m, offset)
