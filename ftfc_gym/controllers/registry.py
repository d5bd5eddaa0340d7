"""The policy factory: a policy spec to an SB3-style policy for an env, one loader per kind.

A *policy spec* is a string (parsed once, by :func:`~ftfc_gym.controllers.policy_spec.
parse_policy_spec`, into a frozen :data:`~ftfc_gym.controllers.policy_spec.PolicySpec`):

* a built-in controller (``ndi-mpc``, ``ndi-pinv``, ``conventional``, ``zero``, ...:
  :data:`~ftfc_gym.controllers.policy_spec.BUILTINS`);
* a shipped RL agent (``sac-rate-faults``, ... :data:`~ftfc_gym.controllers.agents.AGENTS`):
  loads only the package's own file;
* ``<algo>:PATH`` for every algorithm of :data:`~ftfc_gym.controllers.rl.policy.ALGORITHMS`
  (``sac:runs/x/best.zip``, ``ppo:...``): a checkpoint of your own. Loading one unpickles it,
  which can run arbitrary code: only load files you trust;
* ``module:attribute`` (``attribute`` may be dotted): a user object importable from ``sys.path``
  or the current directory. Anything with ``from_env(env, config)`` is built with it; an object
  with ``predict`` is the policy; a class is instantiated with the env (or with no arguments if
  its constructor takes none); another callable is a factory called with the env (and the
  configuration, if one is given) and must return an object with ``predict``.

:func:`check_policy_spec` checks a parsed spec in the calling process, before any episode flies,
and :func:`make_policy` builds its policy; both dispatch on the spec's kind to one check and one
loader per kind, and a loader uses its check's answer (a checked checkpoint is not read twice).

Every policy follows SB3's ``predict(observation, state=None, episode_start=None,
deterministic=True) -> (action, state)``; the built-in ones also have ``reset()``, which the
runner calls at each episode start when a policy has it. The CLI and :func:`make_policy` share
this module, so a name means the same policy everywhere.
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol, assert_never, runtime_checkable

from ftfc_gym.controllers.agents import AGENTS, agent_path
from ftfc_gym.controllers.policy_spec import (
    BUILTINS,
    POLICY_NAMES,
    AgentSpec,
    BuiltinSpec,
    CheckpointSpec,
    ObjectSpec,
    PolicySpec,
    UnknownPolicyError,
    parse_policy_spec,
    valid_policy_forms,
)
from ftfc_gym.controllers.rl.numpy_actor import ACTOR_FILE
from ftfc_gym.controllers.rl.policy import (
    ALGORITHMS,
    CheckpointInfo,
    check_checkpoint,
    load_checked,
    load_numpy_actor,
)

__all__ = ["POLICY_NAMES", "Policy", "PolicySpec", "UnknownPolicyError", "check_policy_spec",
           "list_policies", "make_policy", "parse_policy_spec", "policy_env_kwargs", "policy_file",
           "policy_flies",
           "resolve_policies", "valid_policy_forms"]


@runtime_checkable
class Policy(Protocol):
    """What the runner needs of a policy: Stable-Baselines3's ``predict`` (``reset`` is
    optional for user policies; every built-in has it)."""

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[Any, Any]:
        """The action for ``observation`` and the next recurrent state."""
        ...


def list_policies() -> list[dict[str, Any]]:
    """``[{"name", "kind", "description", ...}]`` of every built-in name and the other forms
    (agents also carry ``sees_fdi``, ``task`` and ``shipped``)."""
    out: list[dict[str, Any]] = [{"name": n, "kind": "controller", "description": c.description}
                                 for n, c in BUILTINS.items()]
    out += [{"name": n, "kind": "agent", "description": r.description, "task": r.task,
             "sees_fdi": r.sees_fdi, "shipped": agent_path(n).is_file()}
            for n, r in AGENTS.items()]
    out += [{"name": f"{a}:PATH", "kind": "checkpoint",
             "description": f"your own {a.upper()} checkpoint (a pickle: only load files you "
                            f"trust)"} for a in ALGORITHMS]
    out.append({"name": "module:attribute", "kind": "object",
                "description": "an importable policy, class or factory"})
    return out


def resolve_policies(names: str | list[str] | tuple[str, ...]) -> list[str]:
    """``"all"`` (every built-in controller and every shipped agent), ``"a,b"`` or a list ->
    policy specs, in order, each once.

    Raises:
        UnknownPolicyError: a name listed twice (it would fly the same episodes twice).
    """
    items = [n.strip() for n in (names.split(",") if isinstance(names, str) else names)]
    items = [n for n in items if n]
    out: list[str] = []
    for n in items:
        expanded = ([*BUILTINS, *(a for a in AGENTS if agent_path(a).is_file())]
                    if n == "all" else [n])
        for e in expanded:
            if e in out:
                raise UnknownPolicyError(f"policy {e!r} is listed twice; give each once")
            out.append(e)
    return out


def policy_flies(spec: str | PolicySpec, task: str, fdi_mode: str) -> bool:
    """Whether a policy can fly an episode of ``task`` with FDI mode ``fdi_mode``: the
    controllers fly every episode; a shipped agent only its own task, and only with the FDI
    report if it was trained with it (its network was built for that observation layout). A
    checkpoint is checked against the env when it loads."""
    parsed = parse_policy_spec(spec)
    if not isinstance(parsed, AgentSpec):
        return True
    recipe = parsed.recipe
    return recipe.task == task and recipe.sees_fdi == (fdi_mode != "none")


def policy_env_kwargs(spec: str | PolicySpec) -> dict[str, Any]:
    """The ``gym.make`` keywords a policy needs in every env it flies: a shipped agent's
    observation and action contract, the one its model was trained on
    (:func:`~ftfc_gym.controllers.agents.shipped_contract`); nothing for the other kinds (a
    checkpoint is checked against the env when it loads)."""
    from ftfc_gym.controllers.agents import shipped_contract

    parsed = parse_policy_spec(spec)
    if isinstance(parsed, AgentSpec):
        return shipped_contract(parsed.name)
    return {}


def policy_file(spec: str | PolicySpec) -> Path | None:
    """The file a spec's policy is loaded from: the package's ``model.zip`` of an agent, the
    checkpoint file of ``<algo>:PATH`` (:meth:`CheckpointSpec.file`); ``None`` for built-ins
    and user objects. Nothing is checked: the file may be missing."""
    parsed = parse_policy_spec(spec)
    if isinstance(parsed, AgentSpec):
        return parsed.path
    if isinstance(parsed, CheckpointSpec):
        return parsed.file()
    return None


# -- checks, one per kind: each returns what its kind's loader needs --------------------------
def _agent_file(spec: AgentSpec) -> Path:
    """The agent's ``model.zip``, if this installation ships it."""
    path = spec.path
    if not path.is_file():
        raise UnknownPolicyError(f"agent {spec.name!r} is not shipped in this installation (no "
                                 f"{path}); shipped agents: "
                                 f"{[n for n in AGENTS if agent_path(n).is_file()]}")
    return path


def _checked_model(spec: AgentSpec | CheckpointSpec) -> CheckpointInfo:
    """The checkpoint of an agent or ``<algo>:PATH``, checked without unpickling it."""
    path = _agent_file(spec) if isinstance(spec, AgentSpec) else spec.path
    return check_checkpoint(spec.algorithm, path)


# -- user objects: the import is the check of an ObjectSpec; building the policy its loader ----
def _import_object(spec: ObjectSpec) -> Any:
    """The object ``spec`` names, imported (the check and the first step of its loader)."""
    target, module_name, attr = spec.text, spec.module, spec.attribute
    cwd = os.getcwd()
    if cwd not in sys.path:  # console scripts do not put the working directory on sys.path
        sys.path.append(cwd)
    try:
        obj: Any = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - a user module can fail any way on import
        raise UnknownPolicyError(
            f"policy {target!r}: cannot import module {module_name!r} "
            f"({type(exc).__name__}: {exc}); a user policy is 'module:attribute' with the "
            f"module on sys.path or in the current directory") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            names = sorted(n for n in dir(obj) if not n.startswith("_"))
            raise UnknownPolicyError(f"policy {target!r}: {module_name!r} has no attribute "
                                     f"{attr!r}; its public names: {names}") from None
    return obj


def _takes_positional(obj: Any) -> int:
    """Number of positional parameters ``obj`` can be called with (99 for ``*args``)."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return 1
    n = 0
    for p in sig.parameters.values():
        if p.kind == p.VAR_POSITIONAL:
            return 99
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD):
            n += 1
    return n


def _from_user_object(target: str, obj: Any, env: Any, config: Mapping[str, Any] | None
                      ) -> Policy:
    """The policy a user object gives for ``env`` (see the module docstring)."""
    if callable(getattr(obj, "from_env", None)):  # the controllers' own convention
        policy = obj.from_env(env, None if config is None else dict(config))
    elif inspect.isclass(obj) or not hasattr(obj, "predict"):
        if not callable(obj):
            raise TypeError(f"policy {target!r} is a {type(obj).__name__}: expected an object "
                            f"with a predict(observation, state, episode_start, deterministic) "
                            f"method, a class, or a factory callable taking the env")
        n = _takes_positional(obj)
        if config is not None:
            policy = obj(env, dict(config)) if n >= 2 else obj(env, **dict(config))
        else:
            policy = obj(env) if n >= 1 else obj()
    else:
        if config is not None:
            raise ValueError(f"policy {target!r} is a ready-made object: it takes no "
                             f"configuration (got {dict(config)})")
        policy = obj
    if not callable(getattr(policy, "predict", None)):
        raise TypeError(f"policy {target!r} produced a {type(policy).__name__} without a "
                        f"predict(observation, state, episode_start, deterministic) method")
    return policy


def check_policy_spec(spec: str | PolicySpec) -> PolicySpec:
    """Check ``spec`` in the calling process, before any episode flies: built-in names, that
    a shipped agent's file is there, that a checkpoint is a readable model of its algorithm
    (without unpickling it), that a ``module:attribute`` imports and has the attribute.

    Returns:
        The parsed spec.

    Raises:
        UnknownPolicyError, CheckpointError (both ``ValueError``): one line naming the problem.
    """
    parsed = parse_policy_spec(spec)
    match parsed:
        case BuiltinSpec():
            return parsed  # a name of the table: nothing to read or import before it flies
        case AgentSpec() | CheckpointSpec():
            _checked_model(parsed)
        case ObjectSpec():
            _import_object(parsed)
        case _:
            assert_never(parsed)
    return parsed


# -- loaders, one per kind ----------------------------------------------------------------------
def _load_builtin(spec: BuiltinSpec, env: Any, config: Mapping[str, Any] | None) -> Policy:
    """A built-in controller: its policy class's ``from_env(env, config)``."""
    module, _, name = spec.controller.policy_class.partition(":")
    policy: Policy = getattr(importlib.import_module(module), name).from_env(env, config)
    return policy


def _refuse_configuration(spec: AgentSpec | CheckpointSpec,
                          config: Mapping[str, Any] | None) -> None:
    if config:
        raise ValueError(f"policy {spec.text!r} is a trained model: it takes no "
                         f"configuration (got {dict(config)})")


def _load_agent(spec: AgentSpec, env: Any, config: Mapping[str, Any] | None) -> Policy:
    """A shipped agent: the package's checkpoint, checked once and flown by its numpy actor
    (``actor.npz`` beside it: no unpickling, no torch or JAX), or loaded when it has none."""
    _refuse_configuration(spec, config)
    info = _checked_model(spec)
    actor = spec.path.with_name(ACTOR_FILE)
    if actor.is_file():
        return load_numpy_actor(info, actor, env)
    return load_checked(info, env)


def _load_checkpoint(spec: CheckpointSpec, env: Any, config: Mapping[str, Any] | None
                     ) -> Policy:
    """``<algo>:PATH``: the user's checkpoint, checked once and loaded."""
    _refuse_configuration(spec, config)
    return load_checked(_checked_model(spec), env)


def _load_object(spec: ObjectSpec, env: Any, config: Mapping[str, Any] | None) -> Policy:
    """``module:attribute``: the user object, imported once and turned into a policy."""
    return _from_user_object(spec.text, _import_object(spec), env, config)


def make_policy(spec: str | PolicySpec, env: Any, config: Mapping[str, Any] | None = None
                ) -> Policy:
    """Build the policy ``spec`` names for ``env`` (the env it will fly).

    Args:
        spec: a policy spec (module docstring) or a parsed :data:`PolicySpec`.
        env: the Gymnasium env (its spaces and ``unwrapped.layout`` configure the policy).
        config: the configuration of a built-in controller (a mapping of its config class's
            fields), or the extra argument of a user factory. Agents and checkpoints take none.

    Raises:
        UnknownPolicyError: unknown name, unimportable module or missing attribute.
        CheckpointError: a checkpoint that is missing, corrupt, of another algorithm, or made
            for another observation or action space.
        TypeError: a user object without ``predict``.
    """
    parsed = parse_policy_spec(spec)
    match parsed:
        case BuiltinSpec():
            return _load_builtin(parsed, env, config)
        case AgentSpec():
            return _load_agent(parsed, env, config)
        case CheckpointSpec():
            return _load_checkpoint(parsed, env, config)
        case ObjectSpec():
            return _load_object(parsed, env, config)
        case _:
            assert_never(parsed)
