"""The RL agents shipped with ftfc-gym: what each one is, and where its files lie.

Each agent is a folder ``ftfc_gym/controllers/agents/<name>/`` holding ``model.zip`` (an SBX or
SB3 checkpoint with its observation transform inside), ``card.json`` and ``card.md`` (its model
card) and ``learning_curve.png``. The built-in policy name ``<name>`` loads only that package
file. :data:`AGENTS` is the one table of them: the recipe that trained each (fed to
``ftfc-gym train``, see :mod:`ftfc_gym.training.agents` and ``ftfc-gym agents``) and what it
observes.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

__all__ = ["AGENTS", "AGENTS_DIR", "V0_CONTRACT", "AgentRecipe", "agent_path",
           "shipped_agents", "shipped_contract"]

AGENTS_DIR = Path(__file__).parent
"""The folder holding one sub-folder per shipped agent."""

_NOISY: Mapping[str, Any] = MappingProxyType({"sensor_noise": True, "turbulence": "light"})

V0_CONTRACT: Mapping[str, Any] = MappingProxyType({"effectors": "paper", "privileged": True})
"""The ``gym.make`` keywords that give an env the observation and action contract of the
agents trained before plant v1: the 11 surfaces of Joosten et al. as the action set (the
envs' default is now every control surface, the spoilers included) and the privileged
observation (their networks read the true thrust and angle-of-attack rate, which the default
sensor observation does not hold)."""

CONTRACT_KEYS: tuple[str, ...] = ("effectors", "privileged", "control_dt")
"""The ``gym.make`` keywords that fix an agent's observation and action contract (the control
step among them: an agent acts at the step it was trained at)."""


@dataclass(frozen=True)
class AgentRecipe:
    """How a shipped agent was trained and what it sees.

    Attributes:
        name: the built-in policy name.
        algorithm, backend: e.g. ``"sac"``, ``"sbx"``.
        env_id: the env ID it was trained on (its task).
        scenario: the training scenario distribution.
        env_kwargs: the other ``gym.make`` keywords of training (noise, turbulence, FDI mode,
            reward).
        timesteps: the training budget of the recipe, env steps.
        seed: the training seed.
        description: one line for ``ftfc-gym list``.
        hyperparams: overrides of the package's hyperparameter file
            (``ftfc_gym/training/hyperparams/<algorithm>.yml``, rl-zoo3's keys), given to
            ``ftfc-gym train`` as ``--hyperparam KEY=JSON``; empty: the file's entry as it is.

    The shipped model of an agent flies the contract it was trained on, which its model card
    records (:func:`shipped_contract`), not necessarily the recipe's current one.
    """

    name: str
    algorithm: str
    backend: str
    env_id: str
    scenario: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    timesteps: int = 1_000_000
    seed: int = 0
    description: str = ""
    hyperparams: Mapping[str, Any] = field(default_factory=dict)

    @property
    def sees_fdi(self) -> bool:
        """Whether the FDI report is in its observation."""
        return self.env_kwargs.get("fdi_mode", "oracle") != "none"

    @property
    def task(self) -> str:
        """The task of its env ID."""
        from ftfc_gym.envs import ENV_KWARGS

        return str(ENV_KWARGS[self.env_id]["task"])


_SAC_RATE: Mapping[str, Any] = MappingProxyType({
    "learning_rate": "lin_3e-4", "policy_kwargs": {"net_arch": [64, 64]}})
"""The rate-task SAC recipes' overrides of ``sac.yml`` (project defaults, measured in
``docs/rl-baselines.md``, "Runs of 2026-12-23, first"): the learning rate falls linearly from
3e-4 to zero (rl-zoo3's ``lin_``; over the last 500k steps the held-out score then moved
within about 2 points, against 7 for the constant rate), and 64-unit layers, 1.5 times faster
per env step than the file's 128 (``ftfc-gym bench train``)."""


def _rate_reward() -> list[dict[str, Any]]:
    """The rate-task SAC recipes' reward (``gym.make(..., reward=...)``, a fresh list per call):
    the env's default terms (``ftfc_gym.envs.rewards.DEFAULT_REWARD``) with the tracking
    weight split in two halves, one at the default 5 deg/s error scale and one
    (``tracking_fine``) at 1 deg/s, each clipped at 1. The worst step still costs 1 (the
    survival bonus keeps ending an episode from ever paying); an error below 1 deg/s costs
    three times as much as with the default term (and one between 1 and 5 deg/s half as
    much), so that the critic tells apart the steady errors of a few tenths of a deg/s that
    the agents trained on the default term kept (project default,
    measured in ``docs/rl-baselines.md``, "Runs of 2026-12-23, second")."""
    fine = math.radians(1.0)  # rad/s
    return [{"type": "survival", "bonus": 1.0},
            {"type": "tracking_error", "weight": 0.5},
            {"type": "tracking_error", "weight": 0.5,
             "scales": {"p": fine, "q": fine, "r": fine}, "name": "tracking_fine"},
            {"type": "control_rate", "weight": 0.1}]


def _attitude_reward() -> list[dict[str, Any]]:
    """The attitude recipe's reward (a fresh list per call): the survival bonus plus half of a
    coarse and half of a fine clipped L1 tracking term, the rate recipes' two-scale form on the
    attitude errors (Dally & van Kampen 2022's clipped L1, as scales): coarse scales 30, 30
    and 10 deg (pitch, bank, sideslip), fine ones 2, 3 and 3 deg, in rad as the run was
    trained (project defaults, measured in ``docs/log/2026-12-25-attitude-recipes.md``). The
    sideslip is weighted lighter than in their recipe (5 and 1 deg): with those scales a degree
    of sideslip cost three to six times a degree of bank (now one to three times), and the
    agents held their bank short of the reference rather than roll into the sideslip a 747's
    roll brings."""
    return [{"type": "survival", "bonus": 1.0},
            {"type": "tracking_error", "weight": 0.5, "clip": 1.0,
             "scales": {"theta": 0.5236, "phi": 0.5236, "beta": 0.1745}},
            {"type": "tracking_error", "weight": 0.5, "clip": 1.0,
             "scales": {"theta": 0.0349, "phi": 0.0524, "beta": 0.0524},
             "name": "tracking_fine"}]


_SAC_ATTITUDE: Mapping[str, Any] = MappingProxyType({
    "env_wrapper": [{"ftfc_gym.envs.wrappers.ScaledObservationAction": {
        "action_offset": "previous", "action_scale": 0.2, "action_mixing": "axes",
        "obs_clip": 10.0}}],
    "learning_rate": "lin_3e-4",
    "policy_kwargs": {"net_arch": [64, 64], "layer_norm": True},
    "gamma": 0.98})
"""The attitude recipe's overrides of ``sac.yml`` (project defaults, after Dally & van Kampen
2022, measured in ``docs/log/2026-12-25-attitude-recipes.md``): surface-rate actions (each
step moves the surfaces from where they are by at most 0.2 of their half-travel, mixed per
axis), 64x64 networks with layer-normalised critics, a linearly falling learning rate and
gamma 0.98, at the 0.1-s control step a 5-s horizon (at 0.02 s with gamma 0.99, a 2-s
horizon, the runs did not learn the bank loop; the file's 0.995 scored worse on
``nominal-attitude``)."""


_RATE = "ftfc_gym/B747-RateTracking-v1"
_ATT = "ftfc_gym/B747-AttitudeTracking-v1"

AGENTS: Mapping[str, AgentRecipe] = MappingProxyType({r.name: r for r in (
    AgentRecipe("sac-rate-faults", "sac", "sbx", _RATE, "random-faults",
                {**_NOISY, "reward": _rate_reward()}, timesteps=1_500_000,
                hyperparams=dict(_SAC_RATE),
                description="SAC (SBX) on the rate task, random faults and flight conditions, "
                            "noise and light turbulence, sees the FDI report"),
    AgentRecipe("sac-rate-faults-nofdi", "sac", "sbx", _RATE, "random-faults",
                {**_NOISY, "fdi_mode": "none", "reward": _rate_reward()}, timesteps=1_500_000,
                hyperparams=dict(_SAC_RATE),
                description="as sac-rate-faults, without the FDI report (passive fault "
                            "tolerance only)"),
    AgentRecipe("sac-rate-nominal", "sac", "sbx", _RATE, "random-rate",
                {**_NOISY, "reward": _rate_reward()}, timesteps=1_500_000,
                hyperparams=dict(_SAC_RATE),
                description="SAC (SBX) on the rate task without faults (what exposure to "
                            "faults buys), sees the FDI report"),
    AgentRecipe("ppo-rate", "ppo", "sb3", _RATE, "random-faults", dict(_NOISY),
                timesteps=3_000_000,
                description="PPO (SB3) on the rate task, random faults, sees the FDI report"),
    AgentRecipe("ppo-rate-nofdi", "ppo", "sb3", _RATE, "random-faults",
                {**_NOISY, "fdi_mode": "none"}, timesteps=2_500_000,
                description="as ppo-rate, without the FDI report (passive fault tolerance "
                            "only)"),
    AgentRecipe("sac-attitude", "sac", "sbx", _ATT, "random-attitude",
                {**_NOISY, "duration_s": 30, "control_dt": 0.1, "reward": _attitude_reward()},
                timesteps=400_000, seed=1, hyperparams=dict(_SAC_ATTITUDE),
                description="SAC (SBX) on the attitude task, random attitude references "
                            "without faults, surface-rate actions at a 0.1-s control step, "
                            "sees the FDI report"),
)})
"""Every agent recipe, by name (shipped or not yet: see :func:`shipped_agents`)."""


def agent_path(name: str) -> Path:
    """The package's ``model.zip`` of agent ``name``.

    Raises:
        ValueError: ``name`` is no agent (the valid names are listed).
    """
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; agents: {list(AGENTS)}")
    return AGENTS_DIR / name / "model.zip"


def shipped_contract(name: str) -> dict[str, Any]:
    """The ``gym.make`` keywords that give any env the observation and action contract of
    agent ``name``'s shipped model, read from its model card (``card.json``): for a model
    trained on plant v0, :data:`V0_CONTRACT`; otherwise the :data:`CONTRACT_KEYS` of its
    training keywords (none: the envs' defaults). Every evaluation flies the agent with them,
    over the campaign's keywords.

    Raises:
        ValueError: ``name`` is no agent, or its model is shipped without a card.
    """
    folder = agent_path(name).parent
    card_file = folder / "card.json"
    if not card_file.is_file():
        if agent_path(name).is_file():
            raise ValueError(f"agent {name!r} is shipped without its card.json in {folder}")
        return {}
    card = json.loads(card_file.read_text(encoding="utf-8"))
    if card.get("plant_version", "v0") == "v0":
        return dict(V0_CONTRACT)
    trained = card.get("env_kwargs") or {}
    return {k: trained[k] for k in CONTRACT_KEYS if k in trained}


def shipped_agents() -> tuple[str, ...]:
    """Names of the agents whose model file is in this installation."""
    return tuple(n for n in AGENTS if agent_path(n).is_file())
