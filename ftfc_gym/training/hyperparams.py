"""The RL hyperparameter files: rl-zoo3's format, read for ``ftfc-gym train``.

One YAML file per algorithm in ``ftfc_gym/training/hyperparams/<algo>.yml``, each mapping an env
ID to its settings, exactly as rl-zoo3's ``hyperparams/<algo>.yml``: so the same file trains
with ``python -m rl_zoo3.train ... -conf <file>``. Keys that are not keyword arguments of the
algorithm class (rl-zoo3's special keys): ``n_timesteps``, ``policy``, ``n_envs``,
``env_wrapper`` (here always :class:`~ftfc_gym.envs.wrappers.ScaledObservationAction`, whose
keywords become the :class:`~ftfc_gym.envs.scaling.TransformConfig`) and ``normalize`` (must be
false: the wrapper's fixed scaling replaces running statistics); and ftfc-gym's own ``caps``
(the CAPS smoothness regulariser, :mod:`ftfc_gym.training.caps`; SBX SAC only, and not a key
rl-zoo3 knows, so it is given as an override rather than written in the shipped files).
``learning_rate`` and ``clip_range`` may be rl-zoo3's linear schedule ``"lin_<initial>"``
(:mod:`ftfc_gym.training.schedules`); the settings keep the string.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ftfc_gym.controllers.rl.policy import ALGORITHMS, algorithm_class
from ftfc_gym.envs.scaling import TransformConfig
from ftfc_gym.training.caps import CapsConfig
from ftfc_gym.training.hyperparam_checks import check_hyperparams

__all__ = ["HYPERPARAMS_DIR", "WRAPPER_NAME", "TrainingSettings", "hyperparams_file",
           "load_settings"]

HYPERPARAMS_DIR = Path(__file__).with_name("hyperparams")
"""Folder of the shipped ``<algo>.yml`` files."""

WRAPPER_NAME = "ftfc_gym.envs.wrappers.ScaledObservationAction"
"""The ``env_wrapper`` every entry names."""

_SPECIAL = ("n_timesteps", "policy", "n_envs", "env_wrapper", "normalize", "caps")


@dataclass(frozen=True)
class TrainingSettings:
    """One env ID's entry of a hyperparameter file, split into its parts.

    Attributes:
        algorithm: the algorithm (a key of :data:`~ftfc_gym.controllers.rl.policy.ALGORITHMS`).
        env_id: the entry's env ID.
        n_timesteps: the default training budget, env steps.
        policy: the policy name (``MlpPolicy``: the wrapper's observation is a flat vector).
        n_envs: environments feeding the learner.
        transform: the wrapper's scaling and action mapping.
        kwargs: keyword arguments of the algorithm class.
        source: the file it came from.
        caps: the CAPS smoothness regulariser of the actor, or ``None`` (off).
    """

    algorithm: str
    env_id: str
    n_timesteps: int
    policy: str
    n_envs: int
    transform: TransformConfig
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""
    caps: CapsConfig | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (for records and model cards)."""
        return {"algorithm": self.algorithm, "env_id": self.env_id,
                "n_timesteps": self.n_timesteps, "policy": self.policy, "n_envs": self.n_envs,
                "transform": self.transform.to_dict(), "kwargs": dict(self.kwargs),
                "source": self.source,
                "caps": None if self.caps is None else self.caps.to_dict()}


def hyperparams_file(algorithm: str) -> Path:
    """The shipped file of ``algorithm``."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}; valid algorithms: "
                         f"{list(ALGORITHMS)}")
    return HYPERPARAMS_DIR / f"{algorithm}.yml"


def _wrapper_config(value: Any, where: str) -> TransformConfig:
    entries = value if isinstance(value, list) else [value]
    if len(entries) != 1:
        raise ValueError(f"{where}: env_wrapper must name exactly {WRAPPER_NAME}, got {value!r}")
    entry = entries[0]
    kwargs: dict[str, Any]
    if isinstance(entry, str):
        name, kwargs = entry, {}
    elif isinstance(entry, Mapping) and len(entry) == 1:
        name, given = next(iter(entry.items()))
        kwargs = dict(given or {})
    else:
        raise ValueError(f"{where}: cannot read env_wrapper {entry!r}")
    if name != WRAPPER_NAME:
        raise ValueError(f"{where}: env_wrapper {name!r} is not supported; ftfc-gym trains "
                         f"through {WRAPPER_NAME}")
    return TransformConfig.from_dict(kwargs)


def _kwarg_names(algorithm: str, backend: str) -> list[str]:
    cls = algorithm_class(algorithm, backend)
    params = inspect.signature(cls.__init__).parameters
    return [n for n in params if n not in ("self", "policy", "env", "seed", "device", "verbose",
                                           "_init_setup_model", "tensorboard_log")]


def load_settings(algorithm: str, env_id: str, backend: str = "sbx",
                  overrides: Mapping[str, Any] | None = None,
                  path: str | Path | None = None) -> TrainingSettings:
    """The settings of ``algorithm`` on ``env_id`` from ``path`` (default: the shipped file),
    with ``overrides`` applied key by key (``policy_kwargs`` merges by key).

    Raises:
        ValueError: an unknown algorithm, an env ID the file has no entry for, or a key that is
            neither special nor a keyword of the algorithm class on ``backend`` (the valid
            keys are named), or a value out of its range
            (:func:`~ftfc_gym.training.hyperparam_checks.check_hyperparams`).
    """
    import yaml

    path = Path(path) if path is not None else hyperparams_file(algorithm)
    if not path.is_file():
        raise ValueError(f"no hyperparameter file {str(path)!r}")
    with open(path, encoding="utf-8") as f:
        table = yaml.safe_load(f)
    if not isinstance(table, Mapping):
        raise ValueError(f"{path}: expected a mapping env ID -> settings (rl-zoo3's format)")
    if env_id not in table:
        raise ValueError(f"{path}: no entry for env ID {env_id!r}; entries: {list(table)}")
    entry = dict(table[env_id] or {})
    for key, value in dict(overrides or {}).items():
        if key == "policy_kwargs" and isinstance(value, Mapping):
            entry[key] = {**dict(entry.get(key) or {}), **dict(value)}
        else:
            entry[key] = value
    where = f"{path}: {env_id}"
    if entry.get("normalize"):
        raise ValueError(f"{where}: normalize: true is not supported (the wrapper's fixed "
                         f"scaling replaces VecNormalize's running statistics)")
    transform = _wrapper_config(entry.get("env_wrapper", WRAPPER_NAME), where)
    kwargs = {k: v for k, v in entry.items() if k not in _SPECIAL}
    valid = _kwarg_names(algorithm, backend)
    unknown = sorted(set(kwargs) - set(valid))
    if unknown:
        raise ValueError(f"{where}: unknown {algorithm} ({backend}) hyperparameter(s) {unknown};"
                         f" valid keys: {sorted([*_SPECIAL, *valid])}")
    check_hyperparams(kwargs, where, overridden=set(dict(overrides or {})))
    n_envs = entry.get("n_envs", 1)
    n_timesteps = entry.get("n_timesteps", 100_000)
    for name, value in (("n_envs", n_envs), ("n_timesteps", n_timesteps)):
        if isinstance(value, bool) or not isinstance(value, int | float) or value < 1 \
                or int(value) != value:
            raise ValueError(f"{where}: {name} must be an integer >= 1, got {value!r}")
    policy = str(entry.get("policy", "MlpPolicy"))
    caps = None
    if entry.get("caps") is not None:
        caps = CapsConfig.from_value(entry["caps"], where)
        if (algorithm, backend) != ("sac", "sbx"):
            raise ValueError(f"{where}: caps is available for algorithm 'sac' on backend "
                             f"'sbx', got {algorithm!r} on {backend!r}")
    return TrainingSettings(algorithm, env_id, int(n_timesteps), policy, int(n_envs), transform,
                            kwargs, settings_source(path), caps)


def settings_source(path: str | Path) -> str:
    """How a record names the hyperparameter file ``path``: a shipped file by its place in
    the package (``ftfc_gym/training/hyperparams/sac.yml``, the same on every machine), any
    other file as it was given."""
    p = Path(path)
    try:
        inside = p.resolve().relative_to(HYPERPARAMS_DIR.resolve())
    except ValueError:
        return str(path)
    return f"ftfc_gym/training/hyperparams/{inside.as_posix()}"
