"""The files of a run folder: model zips with their transform and record inside, checkpoints
(model, replay buffer, state) and JSON records, each written atomically.

A model ``.zip`` is the SB3 (or SBX) save file with one more member,
:data:`~ftfc_gym.controllers.rl.policy.MODEL_MEMBER`: the observation-action transform it was
trained through and its training record, which the RL policy loader reads. Every file is
written to a temporary name and then renamed over the old one, so a run stopped at any point
leaves either the old file or the new one, never half of one.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ftfc_gym.controllers.rl.policy import MODEL_MEMBER
from ftfc_gym.envs.scaling import ObservationActionTransform
from ftfc_gym.training.serialise import jsonable

__all__ = ["MODEL_FILE", "REPLAY_BUFFER_FILE", "STATE_FILE", "compact_model_zip",
           "load_checkpoint", "set_learning_rate", "write_checkpoint", "write_json",
           "write_model"]

MODEL_FILE = "model.zip"
"""The model's file name in a checkpoint folder."""
REPLAY_BUFFER_FILE = "replay_buffer.pkl"
"""The replay buffer's file name in a checkpoint folder (off-policy algorithms)."""
STATE_FILE = "state.json"
"""The checkpoint's step count and record: ``{"num_timesteps": ..., "record": {...}}``."""


def compact_model_zip(path: str | Path, replace: Mapping[str, bytes] | None = None) -> None:
    """Rewrite a model ``.zip`` with every member LZMA-compressed (in place, atomically),
    the members named in ``replace`` (name -> content) with their new content.

    SB3 and SBX store the ``data`` member uncompressed, and SBX pickles the parameters there
    twice (``policy`` and ``actor``): about 5.7 MB for a 128x128 SAC, 1.7 MB compressed. The
    loaders read any compression ``zipfile`` reads, so the model is unchanged.
    """
    path = Path(path)
    tmp = path.with_name(path.stem + ".compact.tmp.zip")
    new = dict(replace or {})
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(tmp, "w",
                                                       compression=zipfile.ZIP_LZMA) as dst:
        for info in src.infolist():
            dst.writestr(info.filename, new.get(info.filename, src.read(info.filename)))
    os.replace(tmp, path)


def write_model(model: Any, path: Path, transform: ObservationActionTransform,
                record: Mapping[str, Any]) -> None:
    """Save ``model`` (an SB3 or SBX algorithm) to ``path`` with ``transform`` and the
    training ``record`` inside (:data:`~ftfc_gym.controllers.rl.policy.MODEL_MEMBER`),
    compacted (:func:`compact_model_zip`)."""
    tmp = path.with_name(path.stem + ".tmp.zip")
    model.save(str(tmp))
    with zipfile.ZipFile(tmp, "a") as archive:
        archive.writestr(MODEL_MEMBER, json.dumps(
            {"transform": transform.to_dict(), "training": jsonable(record)}, indent=1))
    compact_model_zip(tmp)
    os.replace(tmp, path)


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` (made :func:`~ftfc_gym.training.serialise.jsonable`) to ``path`` as
    indented JSON; non-finite numbers are refused."""
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")
    os.replace(tmp, path)


def write_checkpoint(model: Any, folder: Path, state: Mapping[str, Any],
                     replay_buffer: bool) -> None:
    """Save ``model`` (and its replay buffer when ``replay_buffer``) and ``state`` (the step
    count and record, :data:`STATE_FILE`) into the checkpoint ``folder``, made if needed; the
    state is written last, so it never names a model that is not there."""
    folder.mkdir(exist_ok=True)
    model.save(str(folder / "model.tmp.zip"))
    os.replace(folder / "model.tmp.zip", folder / MODEL_FILE)
    if replay_buffer:
        model.save_replay_buffer(str(folder / "replay_buffer.tmp.pkl"))
        os.replace(folder / "replay_buffer.tmp.pkl", folder / REPLAY_BUFFER_FILE)
    write_json(folder / STATE_FILE, state)


def load_checkpoint(cls: Any, folder: Path, env: Any, custom_objects: Mapping[str, Any],
                    replay_buffer: bool) -> Any:
    """The model of the checkpoint ``folder`` loaded as ``cls`` (an SB3 or SBX algorithm class)
    on ``env``, on the CPU, with ``custom_objects`` replacing saved attributes, its replay
    buffer restored when ``replay_buffer`` and the folder has one, and its optimisers given
    the learning rate of its schedule now (:func:`set_learning_rate`)."""
    model = cls.load(str(folder / MODEL_FILE), env=env, device="cpu",
                     custom_objects=dict(custom_objects))
    if replay_buffer and (folder / REPLAY_BUFFER_FILE).exists():
        model.load_replay_buffer(str(folder / REPLAY_BUFFER_FILE))
    set_learning_rate(model)
    return model


def set_learning_rate(model: Any) -> None:
    """Give a loaded model's actor and critic optimisers the learning rate of its schedule now.

    SB3's ``load`` restores the optimiser states with the rate they were saved with; SB3 and
    SBX set the schedule's rate again at every gradient step, and this makes it immediate.
    """
    lr = float(model.lr_schedule(model._current_progress_remaining))
    policy = getattr(model, "policy", None)
    for name in ("actor_state", "qf_state", "vf_state"):  # SBX: optax inject_hyperparams
        opt_state = getattr(getattr(policy, name, None), "opt_state", None)
        hp = getattr(opt_state, "hyperparams", None)
        if isinstance(hp, dict) and "learning_rate" in hp:
            hp["learning_rate"] = lr
    for owner in (getattr(policy, "actor", None), getattr(policy, "critic", None), policy):
        for group in getattr(getattr(owner, "optimizer", None), "param_groups", ()):  # SB3
            group["lr"] = lr
