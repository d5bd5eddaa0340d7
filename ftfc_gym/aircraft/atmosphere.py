"""International Standard Atmosphere (troposphere and lower stratosphere), for catalogue maths.

The plant itself uses JSBSim's atmosphere; this module only turns a flight condition's
altitude and Mach or calibrated airspeed into density, speed of sound and dynamic pressure so
that conditions can be described before a plant exists. ISA 1976 constants.
"""

from __future__ import annotations

import math

from ftfc_gym.units import FT, G0, ISA_SEA_LEVEL_DENSITY, KT

_T0 = 288.15  # K
_P0 = 101325.0  # Pa
_RHO0 = ISA_SEA_LEVEL_DENSITY  # kg/m^3
_LAPSE = 0.0065  # K/m
_R = 287.05287  # J/(kg K)
_G0 = G0  # m/s^2
_GAMMA = 1.4
_H_TROP = 11000.0  # m


def isa(altitude_m: float) -> tuple[float, float, float]:
    """Temperature (K), pressure (Pa) and density (kg/m^3) at geopotential altitude (m)."""
    if altitude_m < -2000.0 or altitude_m > 20000.0:
        raise ValueError(f"altitude {altitude_m} m outside the supported -2000..20000 m")
    if altitude_m <= _H_TROP:
        t = _T0 - _LAPSE * altitude_m
        p = _P0 * (t / _T0) ** (_G0 / (_LAPSE * _R))
    else:
        t = _T0 - _LAPSE * _H_TROP
        p11 = _P0 * (t / _T0) ** (_G0 / (_LAPSE * _R))
        p = p11 * math.exp(-_G0 * (altitude_m - _H_TROP) / (_R * t))
    return t, p, p / (_R * t)


def speed_of_sound(altitude_m: float) -> float:
    """Speed of sound (m/s) at altitude (m)."""
    t, _, _ = isa(altitude_m)
    return math.sqrt(_GAMMA * _R * t)


def mach_from_vcas(vcas_ms: float, altitude_m: float) -> float:
    """Mach number from calibrated airspeed (m/s) at altitude (m), subsonic."""
    a0 = math.sqrt(_GAMMA * _R * _T0)
    qc = _P0 * ((1.0 + 0.2 * (vcas_ms / a0) ** 2) ** 3.5 - 1.0)
    _, p, _ = isa(altitude_m)
    return math.sqrt(5.0 * ((qc / p + 1.0) ** (1.0 / 3.5) - 1.0))


def vcas_from_mach(mach: float, altitude_m: float) -> float:
    """Calibrated airspeed (m/s) from Mach at altitude (m), subsonic: the inverse of
    :func:`mach_from_vcas` (impact pressure ``qc = p ((1 + 0.2 M^2)^3.5 - 1)`` read at
    sea-level pressure)."""
    _, p, _ = isa(altitude_m)
    qc = p * ((1.0 + 0.2 * mach * mach) ** 3.5 - 1.0)
    a0 = math.sqrt(_GAMMA * _R * _T0)
    return a0 * math.sqrt(5.0 * ((qc / _P0 + 1.0) ** (1.0 / 3.5) - 1.0))


def dynamic_pressure(mach: float, altitude_m: float) -> float:
    """Dynamic pressure (Pa) at Mach and altitude (m)."""
    _, p, _ = isa(altitude_m)
    return 0.5 * _GAMMA * p * mach * mach


def true_airspeed(mach: float, altitude_m: float) -> float:
    """True airspeed (m/s)."""
    return mach * speed_of_sound(altitude_m)


__all__ = ["isa", "speed_of_sound", "mach_from_vcas", "vcas_from_mach", "dynamic_pressure",
           "true_airspeed",
           "FT", "KT"]
