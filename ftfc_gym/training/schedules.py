"""Learning-rate schedules of the hyperparameter files, in rl-zoo3's notation.

rl-zoo3 writes a linearly decaying value as the string ``"lin_<initial>"`` (for
``learning_rate`` and PPO's ``clip_range``): the value is ``initial`` at the start of the
training and falls linearly to zero at its last step. ``ftfc-gym train`` reads the same
notation, so a file that uses it trains the same way in both tools. The file and every record
keep the string; :func:`algorithm_kwargs` turns it into a :class:`LinearSchedule` only when the
algorithm is built.

Stable-Baselines3 (and SBX) call a schedule with the *progress remaining*, 1 at the first step
and 0 at the last of the ``total_timesteps`` given to ``learn``; ``ftfc-gym train`` resumes with
the whole training's total, so a resumed run continues the same line.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["SCHEDULE_KEYS", "LinearSchedule", "algorithm_kwargs", "parse_linear"]

SCHEDULE_KEYS: tuple[str, ...] = ("learning_rate", "clip_range")
"""Algorithm keywords that may be written as ``"lin_<initial>"``."""

_PREFIX = "lin_"


@dataclass(frozen=True)
class LinearSchedule:
    """``initial * progress_remaining``: ``initial`` at the first step, 0 at the last.

    Attributes:
        initial: the value at the start (> 0, finite): a learning rate, or a clip range.
    """

    initial: float

    def __post_init__(self) -> None:
        v = self.initial
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                or v <= 0.0:
            raise ValueError(f"a linear schedule's initial value must be a number > 0, got "
                             f"{self.initial!r}")

    def __call__(self, progress_remaining: float) -> float:
        """The value at ``progress_remaining`` (1 at the start, 0 at the end)."""
        return self.initial * float(progress_remaining)


def parse_linear(value: Any) -> LinearSchedule | None:
    """The schedule ``value`` writes (``"lin_3e-4"``), or ``None`` if it is no such string.

    Raises:
        ValueError: a ``"lin_"`` string whose initial value is not a number > 0.
    """
    if not (isinstance(value, str) and value.startswith(_PREFIX)):
        return None
    tail = value[len(_PREFIX):]
    try:
        initial = float(tail)
    except ValueError:
        raise ValueError(f"{value!r}: a linear schedule is 'lin_<initial value > 0>', e.g. "
                         f"'lin_3e-4'") from None
    return LinearSchedule(initial)


def algorithm_kwargs(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """A deep copy of the algorithm keywords ``kwargs`` with every ``"lin_<x>"`` of
    :data:`SCHEDULE_KEYS` replaced by its :class:`LinearSchedule` (the algorithms add keys to
    ``policy_kwargs``, so the caller's mapping is never handed over)."""
    out = copy.deepcopy(dict(kwargs))
    for key in SCHEDULE_KEYS:
        schedule = parse_linear(out.get(key))
        if schedule is not None:
            out[key] = schedule
    return out
