"""Unit factors of the assessment (from :mod:`ftfc_gym.units`, the package root's dependency-free
table; the assessment imports no other part of ftfc_gym)."""

from ftfc_gym.units import FT, KT

__all__ = ["FT", "KT"]
