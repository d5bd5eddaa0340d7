"""The shipped RL agents, loaded the usual way.

Each shipped agent is an SB3 or SBX checkpoint with the observation/action transform it was
trained behind. Three lines fly one under Stable-Baselines3's own tools::

    import gymnasium as gym, ftfc_gym.agents
    model = ftfc_gym.agents.load("sac-rate-faults")
    env = gym.make(ftfc_gym.agents.env_id("sac-rate-faults"),
                   **ftfc_gym.agents.env_kwargs("sac-rate-faults", scenario="nominal"))

after which ``model.predict(obs)`` and ``stable_baselines3.common.evaluation.evaluate_policy``
work unchanged: :func:`env_kwargs` returns the training env's ``gym.make`` keywords together
with ``scaled=<the checkpoint's transform>`` and ``plant_version=<its training plant>``
(:func:`plant_version`), so the env is the one the agent was trained on, behind the same
wrapper. Loading imports the agent's back end (``sbx`` with JAX, or
``stable_baselines3`` with torch) with one thread per process. To fly an agent through
ftfc-gym's own runner instead, use ``ftfc_gym.make_policy(name, env)`` on the plain env.
"""

from __future__ import annotations

from typing import Any

from ftfc_gym.controllers.agents import AGENTS, agent_path, shipped_agents, shipped_contract

__all__ = ["env_id", "env_kwargs", "load", "model_path", "names", "plant_version"]


def names() -> tuple[str, ...]:
    """The agents shipped in this installation."""
    return shipped_agents()


def _recipe(name: str) -> Any:
    if name not in AGENTS or name not in shipped_agents():
        raise ValueError(f"unknown agent {name!r}; shipped agents: {list(shipped_agents())}")
    return AGENTS[name]


def model_path(name: str) -> str:
    """The path of agent ``name``'s checkpoint (an SB3/SBX ``.zip``)."""
    _recipe(name)
    return str(agent_path(name))


def env_id(name: str) -> str:
    """The environment ID agent ``name`` was trained on."""
    return str(_recipe(name).env_id)


def plant_version(name: str) -> str:
    """The plant version agent ``name`` was trained on (its card's ``plant_version``;
    ``docs/versions.md``)."""
    from ftfc_gym.controllers.rl.policy import read_model_member
    from ftfc_gym.controllers.rl.versions import LEGACY_PLANT_VERSION, trained_plant_version

    _recipe(name)
    path = agent_path(name)
    member = read_model_member(path) or {}
    training = member.get("training")
    return trained_plant_version(path, training if isinstance(training, dict) else {}) \
        or LEGACY_PLANT_VERSION


def env_kwargs(name: str, scenario: str | None = None) -> dict[str, Any]:
    """The ``gym.make`` keywords of agent ``name``'s training env, with its transform.

    Args:
        name: a shipped agent (:func:`names`).
        scenario: the scenario to fly (a catalogue name); ``None``: the training scenario
            distribution of the agent's recipe.

    Returns:
        The recipe's keywords (sensor noise, turbulence, FDI mode, reward...), those of its
        observation and action contract (e.g. ``effectors``), ``scenario``, ``plant_version``
        (:func:`plant_version`, unless the recipe sets it) and ``scaled``: the
        observation/action transform stored in the checkpoint, so that
        ``gym.make(env_id(name), **env_kwargs(name))`` is the env behind the wrapper the model
        was trained with, on the plant it was trained on.
    """
    from ftfc_gym.controllers.rl.policy import read_model_member

    recipe = _recipe(name)
    member = read_model_member(agent_path(name)) or {}
    transform = member.get("transform", {})
    if not isinstance(transform, dict) or not isinstance(transform.get("config"), dict):
        raise ValueError(f"agent {name!r}: its checkpoint carries no observation transform")
    kwargs = {**dict(recipe.env_kwargs), **shipped_contract(name)}
    kwargs["scenario"] = scenario if scenario is not None else recipe.scenario
    kwargs.setdefault("plant_version", plant_version(name))
    kwargs["scaled"] = dict(transform)
    return kwargs


def load(name: str, env: Any = None, **kwargs: Any) -> Any:
    """Agent ``name``'s model, loaded by its own algorithm class (``sbx.SAC``, ``PPO``...).

    Args:
        name: a shipped agent (:func:`names`).
        env: an env for the model (optional; SB3's ``load`` argument).
        **kwargs: further keywords of the algorithm class's ``load``.
    """
    from ftfc_gym.controllers.rl.policy import algorithm_class

    recipe = _recipe(name)
    cls = algorithm_class(recipe.algorithm, recipe.backend)
    return cls.load(agent_path(name), env=env, **kwargs)
