"""Trained RL models as ftfc-gym policies: the algorithm table, checkpoint checks and loading.

A checkpoint is a Stable-Baselines3 (or SBX, the JAX version of SB3) ``.zip``. One written by
``ftfc-gym train`` also holds ``ftfc_gym_model.json``: the observation/action transform it was
trained through (:mod:`ftfc_gym.envs.scaling`) and its training record. :class:`RLPolicy` applies
that transform, so it flies on raw env observations under SB3's ``predict`` protocol, and since
the transform reads the trim from the observation it keeps no per-episode state.

**Security.** SB3 checkpoints contain pickled Python objects, and unpickling one can run
arbitrary code. Loading replaces every pickled entry of the ``data`` member that can be rebuilt
from its JSON or the env (:mod:`.checkpoint_data`: an SB3 model then unpickles nothing, and
torch reads its weights with ``weights_only``); what still needs unpickling (an SBX model's
networks) is said on stderr, naming the file, every time. Only load files you trust. The
built-in agent names fly the package's numpy actors and unpickle nothing; a user path is
loaded only when given explicitly (``sac:PATH``).

Torch, Stable-Baselines3, sb3-contrib, SBX and JAX are imported only when a model is loaded.
"""

from __future__ import annotations

import importlib
import json
import os
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ftfc_gym.controllers.rl.versions import warn_plant_mismatch
from ftfc_gym.envs.scaling import ObservationActionTransform, TransformConfig
from ftfc_gym.errors import UserInputError

__all__ = ["ALGORITHMS", "BACKENDS", "MODEL_MEMBER", "CheckpointError", "CheckpointInfo",
           "RLPolicy", "algorithm_class", "check_checkpoint", "checkpoint_file", "load_checked",
           "load_checkpoint", "read_model_member"]

#: Back ends: ``sbx`` (JAX, the default for training) and ``sb3`` (PyTorch).
BACKENDS: tuple[str, ...] = ("sbx", "sb3")

#: Algorithm -> back end -> ``module:Class``. The one list of the RL algorithms.
ALGORITHMS: Mapping[str, Mapping[str, str]] = {
    "sac": {"sbx": "sbx:SAC", "sb3": "stable_baselines3:SAC"},
    "tqc": {"sbx": "sbx:TQC", "sb3": "sb3_contrib:TQC"},
    "crossq": {"sbx": "sbx:CrossQ", "sb3": "sb3_contrib:CrossQ"},
    "td3": {"sbx": "sbx:TD3", "sb3": "stable_baselines3:TD3"},
    "ppo": {"sbx": "sbx:PPO", "sb3": "stable_baselines3:PPO"},
}

#: The JSON member ``ftfc-gym train`` adds to a checkpoint: ``{"transform", "training"}``.
MODEL_MEMBER = "ftfc_gym_model.json"

_INSTALL = {"stable_baselines3": "pip install 'ftfc-gym[rl]'",
            "sb3_contrib": "pip install 'ftfc-gym[rl]'", "sbx": "pip install 'ftfc-gym[rl]'"}


class CheckpointError(UserInputError):
    """A checkpoint that cannot be flown: missing, not a model, or made for another env. The
    message is one line naming the file and the problem."""


def _check(name: str, value: Any, valid: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in valid:
        raise ValueError(f"unknown {name} {value!r}; valid {name}s: {list(valid)}")
    return value


def _single_thread() -> None:
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false "
                                       "intra_op_parallelism_threads=1")
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)


def algorithm_class(algorithm: str, backend: str = "sbx") -> Any:
    """The model class of ``algorithm`` on ``backend`` (imports that back end, one thread).

    Raises:
        ValueError: unknown algorithm or back end (the valid ones are named).
        ImportError: the back end is not installed (the message gives the install command).
    """
    _check("algorithm", algorithm, tuple(ALGORITHMS))
    _check("backend", backend, BACKENDS)
    module_name, _, cls = ALGORITHMS[algorithm][backend].partition(":")
    _single_thread()
    try:
        module = importlib.import_module(module_name)
    except ImportError:
        raise ImportError(f"{algorithm} on the {backend} back end needs {module_name}: "
                          f"{_INSTALL[module_name]}") from None
    return getattr(module, cls)


def read_model_member(path: str | Path) -> dict[str, Any] | None:
    """The ``ftfc_gym_model.json`` of checkpoint ``path`` (``None`` if it has none)."""
    with zipfile.ZipFile(path) as archive:
        if MODEL_MEMBER not in archive.namelist():
            return None
        data = json.loads(archive.read(MODEL_MEMBER).decode("utf-8"))
    if not isinstance(data, dict):
        raise CheckpointError(f"{path}: {MODEL_MEMBER} is not a JSON object")
    return data


@dataclass(frozen=True)
class CheckpointInfo:
    """What :func:`check_checkpoint` found: the file, the algorithm and back end it was
    trained with, its stored transform (``None`` for a plain SB3/SBX or rl-zoo3 file), the
    wrapper configuration of an rl-zoo3 run (``None`` otherwise) and the training record."""

    path: Path
    algorithm: str
    backend: str
    transform: ObservationActionTransform | None
    training: Mapping[str, Any]
    zoo_wrapper: TransformConfig | None = None


_WRAPPER = "ftfc_gym.envs.wrappers.ScaledObservationAction"

_FDI_KEY = "fdi"
"""The observation key of the FDI report (:mod:`ftfc_gym.envs.layout`)."""


def _zoo_config(path: Path) -> Mapping[str, Any] | None:
    """The hyperparameters rl-zoo3 saved beside its model (``<run>/<ENV>/config.yml``), read
    without executing any YAML tag other than rl-zoo3's ``OrderedDict``."""
    import yaml

    cfg = path.with_suffix("") / "config.yml"
    if not cfg.is_file():
        return None

    class _Loader(yaml.SafeLoader):
        pass

    def _ordered(loader: Any, node: Any) -> dict[str, Any]:
        pairs = loader.construct_sequence(node.value[0], deep=True) if node.value else []
        return {str(k): v for k, v in pairs}

    _Loader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
                            _ordered)
    try:
        data = yaml.load(cfg.read_text(encoding="utf-8"), Loader=_Loader)  # noqa: S506
    except yaml.YAMLError as exc:
        raise CheckpointError(f"{path}: unreadable rl-zoo3 config {cfg} ({exc})") from None
    return data if isinstance(data, Mapping) else None


def _zoo_wrapper(path: Path, config: Mapping[str, Any]) -> TransformConfig | None:
    wrapper = config.get("env_wrapper")
    if wrapper is None:
        return None
    entries = wrapper if isinstance(wrapper, list) else [wrapper]
    names = [e if isinstance(e, str) else next(iter(e), None) for e in entries]
    if names != [_WRAPPER]:
        raise CheckpointError(f"{path}: trained by rl-zoo3 through env_wrapper {names}; "
                              f"ftfc-gym flies models trained through {_WRAPPER} only")
    kwargs = {} if isinstance(entries[0], str) else dict(entries[0][_WRAPPER] or {})
    return TransformConfig.from_dict(kwargs)


def _sb3_data(path: Path) -> dict[str, Any]:
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        if "data" not in names:
            raise CheckpointError(f"{path}: not a Stable-Baselines3/SBX checkpoint (the zip has "
                                  f"no 'data' member; members: {names[:5]})")
        try:
            data = json.loads(archive.read("data").decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise CheckpointError(f"{path}: its 'data' member is not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise CheckpointError(f"{path}: its 'data' member is not a JSON object")
    return data


def _declared_class(data: Mapping[str, Any]) -> tuple[str, str] | None:
    """(module, class name) of the policy class a checkpoint's ``data`` names, if readable."""
    entry = data.get("policy_class")
    if isinstance(entry, Mapping):
        module = str(entry.get("__module__", ""))
        return module, str(entry.get("__name__", entry.get(":type:", "")))
    return None


def checkpoint_file(path: str | Path) -> Path:
    """The file a checkpoint path names: ``path`` itself, or ``path`` with ``.zip`` appended
    when only that exists (SB3's ``save("runs/x")`` writes ``runs/x.zip``). Nothing is
    checked: see :func:`check_checkpoint`."""
    path = Path(path)
    zipped = path.with_suffix(".zip")
    return zipped if not path.exists() and zipped.exists() else path


def _readable_zip(path: Path) -> Path:
    """``path`` if it is a non-empty zip file, else :class:`CheckpointError` saying what it
    is."""
    if not path.exists():
        raise CheckpointError(f"{path}: no such checkpoint file")
    if path.is_dir():
        raise CheckpointError(f"{path}: is a directory; give the model's .zip file")
    if path.stat().st_size == 0:
        raise CheckpointError(f"{path}: empty file, not a checkpoint")
    if not zipfile.is_zipfile(path):
        raise CheckpointError(f"{path}: not a zip file (corrupt or truncated checkpoint)")
    return path


MAX_JSON_MEMBER_BYTES = 64 * 2**20
"""Largest ``data`` or ``ftfc_gym_model.json`` member read at any compression, bytes
uncompressed (project bound: the shipped agents' ``data`` is under 3 MB)."""
MAX_MEMBER_BYTES = 1024 * 2**20
"""Largest other member (weights), and largest ``data`` member that compresses no more than
:data:`MAX_LARGE_DATA_RATIO` (an SBX model's networks live in ``data``: a default SBX CrossQ
holds 87 MB there), bytes uncompressed (project bound)."""
MAX_LARGE_DATA_RATIO = 50
"""Largest ratio of uncompressed to compressed size of a ``data`` member past
:data:`MAX_JSON_MEMBER_BYTES` (project bound: pickled parameters in base64 compress about
1.4 times, SB3 stores ``data`` uncompressed, and a zip bomb compresses hundreds of times)."""


def _member_limit(info: zipfile.ZipInfo) -> int:
    """The most bytes member ``info`` may inflate to (:data:`MAX_JSON_MEMBER_BYTES`,
    :data:`MAX_MEMBER_BYTES`, :data:`MAX_LARGE_DATA_RATIO`)."""
    if info.filename == MODEL_MEMBER:
        return MAX_JSON_MEMBER_BYTES
    if info.filename == "data":
        modest = info.file_size <= MAX_LARGE_DATA_RATIO * max(info.compress_size, 1)
        return MAX_MEMBER_BYTES if modest else MAX_JSON_MEMBER_BYTES
    return MAX_MEMBER_BYTES


def _check_member_sizes(path: Path, archive: zipfile.ZipFile) -> None:
    """Refuse, from the zip's directory and before anything is decompressed, a member whose
    declared size passes its bound (reads stop at the declared size, so it bounds memory)."""
    for info in archive.infolist():
        limit = _member_limit(info)
        if info.file_size > limit:
            raise CheckpointError(f"{path}: member {info.filename!r} inflates to "
                                  f"{info.file_size} bytes, over the bound of {limit}; not "
                                  "a checkpoint ftfc-gym reads")


def _read_members(path: Path) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The SB3 ``data`` member and the ``ftfc_gym_model.json`` member (``None`` if absent) of
    the zip ``path``, after a size check and a CRC check of every member (each member is
    decompressed in full, in blocks, so a corrupt deflate or LZMA stream is found here)."""
    import lzma
    import zlib

    try:
        with zipfile.ZipFile(path) as archive:
            _check_member_sizes(path, archive)
            bad = archive.testzip()
        if bad is not None:
            raise CheckpointError(f"{path}: corrupt zip member {bad!r}")
        return _sb3_data(path), read_model_member(path)
    # zipfile raises NotImplementedError for a compression method it lacks and RuntimeError
    # for an encrypted member: both mean the file is no checkpoint this loader can read
    except (zipfile.BadZipFile, OSError, EOFError, zlib.error, lzma.LZMAError,
            NotImplementedError, RuntimeError) as exc:
        raise CheckpointError(f"{path}: corrupt or truncated checkpoint "
                              f"({type(exc).__name__}: {exc})") from None


def _refuse_vecnormalize(path: Path) -> None:
    """Refuse an rl-zoo3 model saved with ``vecnormalize.pkl`` beside it."""
    for pkl in (path.parent / "vecnormalize.pkl", path.with_suffix("") / "vecnormalize.pkl"):
        if pkl.exists():
            raise CheckpointError(
                f"{path}: trained with observation normalisation ({pkl} beside it, rl-zoo3's "
                f"'normalize: true'), which ftfc-gym does not apply; train with "
                f"env_wrapper ftfc_gym.envs.wrappers.ScaledObservationAction instead")


def _info_from_member(path: Path, algorithm: str, backend: str, member: Mapping[str, Any]
                      ) -> CheckpointInfo:
    """What a checkpoint written by ``ftfc-gym train`` says of itself (its training record
    names the algorithm and back end; its transform is stored)."""
    training = dict(member.get("training") or {})
    stored = training.get("algorithm")
    if stored is not None and stored != algorithm:
        raise CheckpointError(f"{path}: a {stored} model, loaded as {algorithm}; use "
                              f"{stored}:{path}")
    backend = str(training.get("backend", backend))
    _check("backend", backend, BACKENDS)
    try:
        transform = ObservationActionTransform.from_dict(member["transform"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: unreadable transform in {MODEL_MEMBER} ({exc})"
                              ) from None
    return CheckpointInfo(path, algorithm, backend, transform, training)


def _info_from_plain(path: Path, algorithm: str, backend: str,
                     declared: tuple[str, str] | None) -> CheckpointInfo:
    """What a plain SB3/SBX or rl-zoo3 checkpoint tells: an rl-zoo3 run's wrapper
    configuration, and the algorithm its policy class's module names."""
    zoo = _zoo_config(path)
    if zoo is not None:
        if zoo.get("normalize"):
            raise CheckpointError(f"{path}: trained with rl-zoo3's 'normalize: true', "
                                  f"which ftfc-gym does not apply; train with env_wrapper "
                                  f"{_WRAPPER} instead")
        zoo_wrapper = _zoo_wrapper(path, zoo)
        if zoo_wrapper is not None:
            return CheckpointInfo(path, algorithm, backend, None, {"rl_zoo3": True},
                                  zoo_wrapper)
    if declared is not None:
        found = [f for f in declared[0].split(".") if f in ALGORITHMS]
        if found and found[-1] != algorithm:
            raise CheckpointError(f"{path}: a {found[-1]} model, loaded as {algorithm}; "
                                  f"use {found[-1]}:{path}")
    return CheckpointInfo(path, algorithm, backend, None, {})


def check_checkpoint(algorithm: str, path: str | Path) -> CheckpointInfo:
    """Check, without unpickling anything, that ``path`` is a checkpoint of ``algorithm``.

    Args:
        algorithm: a key of :data:`ALGORITHMS`.
        path: the checkpoint (``.zip`` may be left off: :func:`checkpoint_file`).

    Raises:
        ValueError: unknown algorithm.
        CheckpointError: missing file, a directory, an empty, corrupt or truncated zip, no SB3
            model inside, a model of another algorithm, or an rl-zoo3 model trained with
            ``normalize: true`` (its ``vecnormalize.pkl`` is not applied here).
    """
    _check("algorithm", algorithm, tuple(ALGORITHMS))
    path = _readable_zip(checkpoint_file(path))
    data, member = _read_members(path)
    _refuse_vecnormalize(path)
    declared = _declared_class(data)
    backend = "sbx" if declared and declared[0].startswith("sbx") else "sb3"
    if member is not None:
        return _info_from_member(path, algorithm, backend, member)
    return _info_from_plain(path, algorithm, backend, declared)


def _space_shape(space: Any) -> Any:
    spaces = getattr(space, "spaces", None)
    if isinstance(spaces, Mapping):
        return {k: tuple(v.shape) for k, v in spaces.items()}
    return tuple(getattr(space, "shape", ()) or ())


class RLPolicy:
    """A trained model as an ftfc-gym policy: SB3's ``predict`` signature on raw env
    observations, the stored transform applied inside. Stateless between steps (the trim
    comes from the observation), so ``state`` is passed through untouched and :meth:`reset`
    has nothing to clear.

    Attributes:
        model: the SB3/SBX model.
        transform: the bound transform (``None``: the model sees raw observations).
        algorithm, backend: what it was trained with.
        metadata: the training record stored in the checkpoint (empty for plain files).
        observation_sizes: the observation keys the transform reads -> their channel counts
            in the env's layout, checked on every ``predict`` (``None``: not checked).
    """

    def __init__(self, model: Any, transform: ObservationActionTransform | None, algorithm: str,
                 backend: str, metadata: Mapping[str, Any] | None = None,
                 observation_sizes: Mapping[str, int] | None = None) -> None:
        self.model = model
        self.transform = transform
        self.algorithm = algorithm
        self.backend = backend
        self.metadata = dict(metadata or {})
        self.observation_sizes = dict(observation_sizes) if observation_sizes else None

    @property
    def sees_fdi(self) -> bool | None:
        """Whether the model's observation holds the FDI report (a channel of the ``fdi`` key
        in its transform, or an ``fdi`` key in its dict observation space); ``None`` when its
        observation does not say (a flat space without a transform)."""
        if self.transform is not None:
            return any(key == _FDI_KEY for key, _ in self.transform.channels)
        spaces = getattr(getattr(self.model, "observation_space", None), "spaces", None)
        return _FDI_KEY in spaces if isinstance(spaces, Mapping) else None

    @property
    def config(self) -> dict[str, Any]:
        """Provenance: algorithm, back end, transform configuration, training record and,
        when the model's observation says, ``use_fdi`` (:attr:`sees_fdi`, the key the
        benchmark card reads)."""
        out: dict[str, Any] = {
            "algorithm": self.algorithm, "backend": self.backend,
            "transform": None if self.transform is None else self.transform.config.to_dict(),
            "training": self.metadata}
        sees_fdi = self.sees_fdi
        if sees_fdi is not None:
            out["use_fdi"] = sees_fdi
        return out

    def reset(self) -> None:
        """Nothing to reset: the policy keeps no per-episode state."""

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The env action for ``observation`` (a raw env observation, or a batch) and
        ``state`` unchanged."""
        if self.transform is None:
            action, _ = self.model.predict(observation, deterministic=deterministic)
            return np.asarray(action, dtype=np.float32), state
        if self.observation_sizes is not None:
            _check_observation(observation, self.observation_sizes, f"{self.algorithm} policy")
        action, _ = self.model.predict(self.transform.observation(observation),
                                       deterministic=deterministic)
        return self.transform.env_action(action, observation), state


def load_checkpoint(algorithm: str, path: str | Path, env: Any = None) -> RLPolicy:
    """Check and load a checkpoint as a policy: :func:`check_checkpoint`, then
    :func:`load_checked`.

    Args:
        algorithm: a key of :data:`ALGORITHMS`.
        path: the ``.zip``. Loading may unpickle part of it (said on stderr): only load
            files you trust.
        env: the env it will fly; the transform is bound to its layout and the model's spaces
            are checked against it.

    Raises:
        CheckpointError: see :func:`check_checkpoint` and :func:`load_checked`.
    """
    return load_checked(check_checkpoint(algorithm, path), env)


def _bound_transform(info: CheckpointInfo, env: Any) -> ObservationActionTransform | None:
    """The checkpoint's transform (rebuilt from the env's layout for an rl-zoo3 run), bound to
    ``env``'s layout when an env is given."""
    transform = info.transform
    if info.zoo_wrapper is not None:
        if env is None:
            raise CheckpointError(f"{info.path}: an rl-zoo3 model is loaded for an env (its "
                                  f"scaling is rebuilt from the env's layout)")
        transform = ObservationActionTransform.from_layout(env.unwrapped.layout,
                                                           info.zoo_wrapper)
    if transform is not None and env is not None:
        try:
            transform.bind(env.unwrapped.layout)
        except ValueError as exc:
            raise CheckpointError(f"{info.path}: {exc}") from None
    if env is not None:
        _check_control_step(info, env)
    return transform


def _check_control_step(info: CheckpointInfo, env: Any) -> None:
    """Refuse an env whose control step is not the one the model was trained at (its training
    record's ``control_dt``; the envs' default when the record has keywords without it; not
    checked for a model without a training record). A model that moves its surfaces by
    increments per step (``action_offset: previous``) would otherwise act five times as fast
    at 0.02 s as trained at 0.1 s, with nothing said."""
    from ftfc_gym.envs.layout import CONTROL_DT_S

    kwargs = info.training.get("env_kwargs") if isinstance(info.training, Mapping) else None
    if not isinstance(kwargs, Mapping):
        return
    trained = kwargs.get("control_dt", CONTROL_DT_S)
    flown = getattr(getattr(env, "unwrapped", env), "control_dt", None)
    if not isinstance(trained, (int, float)) or not isinstance(flown, (int, float)):
        return
    if abs(float(trained) - float(flown)) > 1e-9:
        raise CheckpointError(f"{info.path}: the model was trained at a control step of "
                              f"{float(trained):g} s; this env steps every {float(flown):g} s "
                              f"(make the env with control_dt={float(trained):g})")


def _warn_unpickling(path: Path, entries: tuple[str, ...]) -> None:
    """One line on stderr, every time a user's checkpoint is unpickled."""
    import sys

    print(f"ftfc-gym: warning: unpickling checkpoint {path} ({', '.join(entries)} of its "
          "'data'; a pickle can run code: only load files you trust)", file=sys.stderr)


def _model_spaces(transform: ObservationActionTransform | None, env: Any) -> dict[str, Any]:
    """The observation and action spaces the model flies in: the bound transform's, else the
    env's (empty without an env)."""
    if transform is not None and env is not None:
        return {"observation_space": transform.observation_space(),
                "action_space": transform.action_space()}
    if env is None:
        return {}
    return {"observation_space": env.observation_space, "action_space": env.action_space}


def _unpickled_model(info: CheckpointInfo, spaces: dict[str, Any]) -> Any:
    """The SB3/SBX model of a checked checkpoint. Every pickled entry of ``data`` is replaced
    through SB3's ``custom_objects`` where it can be rebuilt from its JSON or the env
    (:mod:`.checkpoint_data`), and SB3 loads torch weights with ``weights_only``; what still
    needs unpickling (an SBX model's networks, a policy class of another package) is said on
    stderr, naming the file, every time."""
    from ftfc_gym.controllers.rl.checkpoint_data import replacements

    cls = algorithm_class(info.algorithm, info.backend)
    try:
        custom = replacements(cls, _sb3_data(info.path), spaces)
    except ValueError as exc:
        raise CheckpointError(f"{info.path}: {exc}") from None
    if custom.unpickled:
        _warn_unpickling(info.path, custom.unpickled)
    try:
        return cls.load(str(info.path), device="cpu", custom_objects=custom.objects)
    except Exception as exc:  # noqa: BLE001 - a bad pickle can raise anything
        raise CheckpointError(f"{info.path}: cannot load as {info.algorithm} on {info.backend} "
                              f"({type(exc).__name__}: {str(exc).splitlines()[0][:200]})"
                              ) from None


def _check_spaces(info: CheckpointInfo, model: Any,
                  transform: ObservationActionTransform | None, env: Any) -> None:
    """Refuse a model whose observation or action space does not fit ``env`` (through
    ``transform`` when there is one)."""
    want_obs = (_space_shape(transform.observation_space()) if transform
                else _space_shape(env.observation_space))
    want_act = ((transform.action_size,) if transform
                else _space_shape(env.action_space))
    have_obs, have_act = _space_shape(model.observation_space), _space_shape(
        model.action_space)
    if have_obs != want_obs:
        raise CheckpointError(f"{info.path}: the model's observation space {have_obs} does "
                              f"not fit this env's {want_obs} (another task, effector set "
                              f"or FDI mode?)")
    if have_act != want_act:
        raise CheckpointError(f"{info.path}: the model's action space {have_act} does not "
                              f"fit this env's {want_act}")


def _observation_sizes(transform: ObservationActionTransform | None, env: Any
                       ) -> dict[str, int] | None:
    """The keys a bound transform reads from ``env``'s observations (its channels' keys and
    the trim offset's) -> their channel counts in the env's layout (``None`` without both)."""
    layout = getattr(getattr(env, "unwrapped", None), "layout", None)
    if transform is None or layout is None:
        return None
    keys = {k for k, _ in transform.channels} | {"trim_action"}
    return {k: len(layout.keys[k]) for k in sorted(keys) if k in layout.keys}


def _check_observation(observation: Any, sizes: Mapping[str, int], name: str) -> None:
    """Refuse an observation that is no mapping, lacks a key of ``sizes`` or gives one another
    channel count, naming the key (the transform's indexing raised a bare ``IndexError``)."""
    if not isinstance(observation, Mapping):
        raise TypeError(f"{name}: expects a dict observation of the ftfc-gym layout with keys "
                        f"{sorted(sizes)}, got {type(observation).__name__}")
    for key, size in sizes.items():
        if key not in observation:
            raise ValueError(f"{name}: the observation has no {key!r} key; it reads "
                             f"{sorted(sizes)}")
        shape = np.shape(observation[key])
        if len(shape) not in (1, 2) or shape[-1] != size:
            raise ValueError(f"{name}: observation key {key!r} has shape {shape}; the layout "
                             f"gives it {size} channels")


def load_numpy_actor(info: CheckpointInfo, actor_path: str | Path, env: Any = None) -> RLPolicy:
    """A checked checkpoint flown by its numpy actor (:mod:`.numpy_actor`): the same
    deterministic actions as the model's (within float32 rounding), without unpickling the
    checkpoint or importing torch or JAX.

    Args:
        info: what :func:`check_checkpoint` found for the checkpoint the actor was taken from.
        actor_path: the actor's ``.npz`` (read without unpickling).
        env: the env it will fly (as for :func:`load_checked`).

    Raises:
        CheckpointError: an actor file that does not read, or that does not fit the env.
    """
    from ftfc_gym.controllers.rl.numpy_actor import NumpyActor

    transform = _bound_transform(info, env)
    try:
        actor = NumpyActor.load(actor_path)
    except ValueError as exc:
        raise CheckpointError(str(exc)) from None
    if env is not None and transform is not None:
        want = (int(np.prod(_space_shape(transform.observation_space()))), transform.action_size)
        if (actor.observation_size, actor.action_size) != want:
            raise CheckpointError(f"{actor_path}: the actor takes {actor.observation_size} and "
                                  f"gives {actor.action_size} values; this env needs {want}")
    training = {**dict(info.training), "inference": "numpy"}
    warn_plant_mismatch(info.path, info.training, env)
    return RLPolicy(actor, transform, info.algorithm, info.backend, training,
                    _observation_sizes(transform, env))


def load_checked(info: CheckpointInfo, env: Any = None) -> RLPolicy:
    """Load a checkpoint that :func:`check_checkpoint` has checked (``info`` is its answer;
    the file is not checked again) as a policy for ``env``.

    Args:
        info: what :func:`check_checkpoint` found. Loading may unpickle part of ``info.path``
            (said on stderr): only load files you trust.
        env: the env it will fly (``None``: no env, the model sees raw observations or its
            stored transform unbound); the transform is bound to its layout and the model's
            spaces are checked against it.

    Raises:
        CheckpointError: a transform that does not fit the env's layout, a file that does not
            unpickle as its algorithm, or a model whose observation or action space does not
            fit ``env``.
        ImportError: the back end the model was trained with is not installed.
    """
    transform = _bound_transform(info, env)
    model = _unpickled_model(info, _model_spaces(transform, env))
    if env is not None:
        _check_spaces(info, model, transform, env)
    warn_plant_mismatch(info.path, info.training, env)
    return RLPolicy(model, transform, info.algorithm, info.backend, info.training,
                    _observation_sizes(transform, env))
