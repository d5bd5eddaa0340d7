"""Checkpoints: corrupt or inflating members are refused before anything is decompressed or
unpickled, a crafted pickle in ``data`` does not run, and unpickling a user's file is said."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path

import pytest

from ftfc_gym.controllers.rl.policy import CheckpointError, check_checkpoint


def _zip(path: Path, members: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> Path:
    with zipfile.ZipFile(path, "w", compression=method) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return path


def _corrupt(path: Path, member: str) -> None:
    """Flip bytes in the middle of ``member``'s compressed stream."""
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(member)
    raw = bytearray(path.read_bytes())
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    for k in range(start + 4, start + min(info.compress_size, 60)):
        raw[k] ^= 0x5A
    path.write_bytes(bytes(raw))


DATA = json.dumps({"policy_class": {":type:": "x", "__module__": "stable_baselines3.ppo"}})


@pytest.mark.parametrize("method", [zipfile.ZIP_DEFLATED, zipfile.ZIP_LZMA, zipfile.ZIP_BZIP2])
def test_a_corrupt_member_is_refused_in_one_line(tmp_path, method):
    """Regression: a corrupt LZMA or deflate member raised ``_lzma.LZMAError`` or
    ``zlib.error`` tracebacks."""
    path = _zip(tmp_path / "m.zip", {"data": DATA.encode() * 50,
                                     "policy.pth": bytes(range(256)) * 40}, method)
    _corrupt(path, "policy.pth")
    with pytest.raises(CheckpointError, match="m.zip") as err:
        check_checkpoint("ppo", path)
    assert "\n" not in str(err.value)


def test_an_inflating_member_is_refused_before_decompressing(tmp_path, monkeypatch):
    """Regression: a ``data`` member that inflates to 256 MB from 260 kB cost 562 MB of memory
    before it was refused."""
    path = _zip(tmp_path / "bomb.zip", {"data": b" " * (80 * 2**20)})
    assert path.stat().st_size < 2**20

    def no_reading(*args, **kwargs):
        raise AssertionError("a member was decompressed before the size check")

    monkeypatch.setattr(zipfile.ZipFile, "testzip", no_reading)
    monkeypatch.setattr(zipfile.ZipFile, "read", no_reading)
    with pytest.raises(CheckpointError, match="inflates to"):
        check_checkpoint("ppo", path)


class _Marker:
    """A harmless payload: unpickling it writes a marker file."""

    def __init__(self, path: str) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.write_text, (Path(self.path), "payload ran"))


def _crafted(path: Path, marker: Path, keep: tuple[str, ...] = ()) -> list[str]:
    """Put the marker payload in every pickled entry of ``path``'s ``data`` but ``keep``;
    returns the entries replaced."""
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    payload = base64.b64encode(pickle.dumps(_Marker(str(marker)))).decode()
    crafted = [k for k, v in data.items()
               if isinstance(v, dict) and ":serialized:" in v and k not in keep]
    for key in crafted:
        data[key][":serialized:"] = payload
    members["data"] = json.dumps(data).encode()
    _zip(path, members)
    return crafted


def _fly_crafted(spec: str, env, marker: Path, capsys) -> list[str]:
    """Load ``spec`` through make_policy and evaluate's parent check and act; the lines of
    stderr that say unpickling."""
    from ftfc_gym.controllers.registry import make_policy
    from ftfc_gym.evaluation.checks import check_policy_fits

    capsys.readouterr()
    policy = make_policy(spec, env)
    obs, _ = env.reset(seed=0)
    policy.predict(obs)
    check_policy_fits(spec, env.spec.id, None, {**env.spec.kwargs, "duration_s": 1.0})
    assert not marker.exists(), "the payload ran"
    return [ln for ln in capsys.readouterr().err.splitlines() if "unpickling" in ln]


@pytest.mark.slow
@pytest.mark.parametrize("source", ["shipped ppo-rate (flat, with transform)",
                                    "plain PPO (dict observation)"])
def test_a_crafted_sb3_checkpoint_runs_nothing(tmp_path, capsys, source):
    """Regression: a ``ppo:`` zip whose ``data`` carried a pickle payload ran it on
    ``make_policy`` and ``evaluate``, first in any entry, then in the spaces and the policy
    class. Every pickled entry is now rebuilt from its JSON: nothing is unpickled, so
    nothing is said."""
    pytest.importorskip("stable_baselines3")
    import shutil

    import gymnasium as gym
    from stable_baselines3 import PPO

    import ftfc_gym.envs  # noqa: F401
    from ftfc_gym.controllers.agents import agent_path, shipped_contract

    contract = shipped_contract("ppo-rate") if source.startswith("shipped") else {}  # its env
    env = gym.make("ftfc_gym/B747-RateTracking-v1", duration_s=1.0, **contract)
    path, marker = tmp_path / "p.zip", tmp_path / "marker.txt"
    if source.startswith("shipped"):
        shutil.copy(agent_path("ppo-rate"), path)
    else:
        PPO("MultiInputPolicy", env, n_steps=8, batch_size=8, device="cpu").save(path)
    crafted = _crafted(path, marker)
    assert {"observation_space", "action_space", "policy_class", "lr_schedule"} <= set(crafted)
    assert _fly_crafted(f"ppo:{path}", env, marker, capsys) == []
    env.close()


@pytest.mark.slow
def test_a_crafted_sbx_checkpoint_runs_nothing_but_its_networks_and_says_so(tmp_path, capsys):
    """An SBX model keeps its networks in the pickled ``policy`` entry, which must be
    unpickled: every other entry is replaced unread, and the unpickling is one stderr line
    naming the file, each time the file is loaded."""
    pytest.importorskip("sbx")
    import gymnasium as gym
    from sbx import SAC

    import ftfc_gym.envs  # noqa: F401

    env = gym.make("ftfc_gym/B747-RateTracking-v1", duration_s=1.0)
    SAC("MultiInputPolicy", env, buffer_size=10, policy_kwargs={"net_arch": [8]}).save(
        tmp_path / "s")
    path, marker = tmp_path / "s.zip", tmp_path / "marker.txt"
    crafted = _crafted(path, marker, keep=("policy",))
    assert {"observation_space", "action_space", "policy_class", "actor"} <= set(crafted)
    lines = _fly_crafted(f"sac:{path}", env, marker, capsys)
    assert len(lines) == 2 and all(str(path) in ln and "policy" in ln for ln in lines), lines
    env.close()


def test_a_data_member_that_inflates_moderately_is_read(tmp_path):
    """An SBX model's networks are in ``data``: a default SBX CrossQ holds 87 MB there, past
    the 64 MiB bound of a member that compresses like a bomb, and is read."""
    from ftfc_gym.controllers.rl import policy

    info = zipfile.ZipInfo("data")
    info.file_size, info.compress_size = 90 * 2**20, 60 * 2**20
    assert policy._member_limit(info) == policy.MAX_MEMBER_BYTES
    info.compress_size = 2**20
    assert policy._member_limit(info) == policy.MAX_JSON_MEMBER_BYTES
