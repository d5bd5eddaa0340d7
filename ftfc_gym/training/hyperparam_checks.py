"""Range checks of the algorithms' hyperparameter values, before any training starts.

The algorithm classes of SB3 and SBX check few of their keyword values: a discount of 2 or a
negative learning rate trains (and diverges, or climbs the loss), a batch of 0 fails deep
inside PyTorch or JAX only once the first update runs, and a negative layer width fails inside
JAX's shape code. :func:`check_hyperparams` refuses such values with one line naming the key,
the value and the valid range. Keys it does not know are left to the algorithm class (the
unknown-key check of :func:`ftfc_gym.training.hyperparams.load_settings` runs first).

The ranges are the algorithms' definitions (Haarnoja et al. 2018 for SAC's ``tau`` and
``ent_coef``; Schulman et al. 2017 for PPO's ``clip_range`` and ``gae_lambda``; SB3's
documentation for the accepted forms of ``train_freq``, ``gradient_steps`` and ``ent_coef``,
https://stable-baselines3.readthedocs.io), not tuning advice.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping
from typing import Any

from ftfc_gym.training.schedules import parse_linear

__all__ = ["HYPERPARAM_RANGES", "check_hyperparams"]


def _real(value: Any) -> float | None:
    """``value`` as a finite float, or ``None`` (booleans and non-numbers are no numbers)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    v = float(value)
    return v if math.isfinite(v) else None


def _integer(value: Any, low: int) -> bool:
    v = _real(value)
    return v is not None and v == int(v) and v >= low


def _unit_interval(low_open: bool) -> Callable[[Any], bool]:
    def ok(value: Any) -> bool:
        v = _real(value)
        return v is not None and (v > 0.0 if low_open else v >= 0.0) and v <= 1.0
    return ok


def _positive(value: Any) -> bool:
    v = _real(value)
    return v is not None and v > 0.0


def _train_freq(value: Any) -> bool:
    if isinstance(value, list | tuple):  # SB3's (frequency, "step" | "episode")
        return len(value) == 2 and _integer(value[0], 1) and value[1] in ("step", "episode")
    return _integer(value, 1)


def _ent_coef(value: Any) -> bool:
    if isinstance(value, str):  # "auto" or "auto_<initial value>"
        if value == "auto":
            return True
        head, _, tail = value.partition("_")
        try:
            return head == "auto" and float(tail) > 0.0 and math.isfinite(float(tail))
        except ValueError:
            return False
    v = _real(value)
    return v is not None and v >= 0.0


def _positive_or_linear(value: Any) -> bool:
    """A number > 0, or rl-zoo3's linear schedule ``"lin_<number > 0>"``."""
    if isinstance(value, str):
        try:
            return parse_linear(value) is not None
        except ValueError:
            return False
    return _positive(value)


def _layers(value: Any) -> bool:
    return isinstance(value, list | tuple) and all(_integer(w, 1) for w in value)


def _net_arch(value: Any) -> bool:
    """A list of layer widths, or a mapping of such lists per network (``pi``, ``qf``, ``vf``)."""
    if isinstance(value, Mapping):
        return bool(value) and all(_layers(v) for v in value.values())
    return _layers(value)


HYPERPARAM_RANGES: Mapping[str, tuple[Callable[[Any], bool], str]] = {
    "learning_rate": (_positive_or_linear, "a number > 0 or 'lin_<number > 0>'"),
    "gamma": (_unit_interval(low_open=True), "a number in (0, 1]"),
    "tau": (_unit_interval(low_open=True), "a number in (0, 1]"),
    "gae_lambda": (_unit_interval(low_open=False), "a number in [0, 1]"),
    "clip_range": (_positive_or_linear, "a number > 0 or 'lin_<number > 0>'"),
    "batch_size": (lambda v: _integer(v, 1), "an integer >= 1"),
    "buffer_size": (lambda v: _integer(v, 1), "an integer >= 1"),
    "n_steps": (lambda v: _integer(v, 1), "an integer >= 1"),
    "n_epochs": (lambda v: _integer(v, 1), "an integer >= 1"),
    "learning_starts": (lambda v: _integer(v, 0), "an integer >= 0"),
    "gradient_steps": (lambda v: _integer(v, 1) or (_real(v) == -1.0),
                       "an integer >= 1, or -1 (as many as env steps collected)"),
    "train_freq": (_train_freq, 'an integer >= 1 or [n, "step" | "episode"]'),
    "ent_coef": (_ent_coef, 'a number >= 0, "auto" or "auto_<initial value > 0>"'),
}
"""Per key: the test a value must pass and the valid range, in words."""


def check_hyperparams(kwargs: Mapping[str, Any], where: str,
                      overridden: Collection[str] = ()) -> None:
    """Refuse out-of-range values among the algorithm keywords ``kwargs``.

    Args:
        kwargs: keyword arguments of the algorithm class (no rl-zoo3 special keys).
        where: the file and entry, for the message.
        overridden: the keys whose value came from an override (``--hyperparam``), which
            the message then says.

    Raises:
        ValueError: a value outside its range; the message names the key, the value and the
            valid range.
    """
    for key, value in kwargs.items():
        if key in HYPERPARAM_RANGES:
            ok, valid = HYPERPARAM_RANGES[key]
            if not ok(value):
                given = " (given by --hyperparam)" if key in overridden else ""
                raise ValueError(f"{where}: {key} must be {valid}, got {value!r}{given}")
    policy_kwargs = kwargs.get("policy_kwargs")
    if policy_kwargs is None:
        return
    if not isinstance(policy_kwargs, Mapping):
        raise ValueError(f"{where}: policy_kwargs must be a mapping, got {policy_kwargs!r}")
    if "net_arch" in policy_kwargs and not _net_arch(policy_kwargs["net_arch"]):
        given = " (given by --hyperparam)" if "policy_kwargs" in overridden else ""
        raise ValueError(f"{where}: policy_kwargs.net_arch must be a list of layer widths "
                         f"(integers >= 1) or a mapping of such lists, got "
                         f"{policy_kwargs['net_arch']!r}{given}")
