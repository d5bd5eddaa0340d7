"""Fingerprint of seeded campaign episodes: proof that a speed change of the environment step
changed no result.

    python benchmarks/fingerprint_env.py --json /tmp/fp_before.json
    python benchmarks/fingerprint_env.py --json /tmp/fp_after.json --compare /tmp/fp_before.json

Flies every policy in ``--policies`` on every scenario in ``--scenarios``, seeds ``--seeds``,
with the campaign disturbances (light turbulence, white sensor noise:
:func:`ftfc_gym.evaluation.compare.campaign_env_kwargs`), each episode cut to at most
``--max-s`` simulated seconds (later when a fault starts later, so that every fault fires). The
loop is the evaluation's (:func:`ftfc_gym.evaluation.episode.fly_episode`: deterministic
``predict``, ``reset(seed)``), and every step feeds sha256 digests of:

* ``obs``: every observation key's float32 bytes (reset and every step);
* ``action``: the policy's actions (dtype and bytes);
* ``reward``: the rewards (IEEE-754 bytes), ``terminated`` and ``truncated``;
* ``info``: the step infos (a canonical form: floats by ``float.hex``, arrays by bytes,
  other objects by ``repr``);
* ``trajectory``: the recorded trajectory's channels (bytes);
* ``report``: the assessment report (the criteria and metrics of the episode).

It prints a table (one row per episode, the digests shortened) and writes the JSON; with
``--compare`` it says, episode by episode and digest by digest, whether the two runs agree
bit for bit, and exits 1 if any does not.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import struct
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ftfc_gym.assessment import assess
from ftfc_gym.envs.scenarios import get_scenario
from ftfc_gym.evaluation.compare import campaign_env_kwargs, default_env_id
from ftfc_gym.evaluation.episode import assessment_limits, assessment_task, make_env
from ftfc_gym.evaluation.policies import make_policy

POLICIES = ("zero", "conventional", "ndi-pinv", "ndi-mpc")
SCENARIOS = ("nominal", "hydraulic-loss-1-4", "aggressive-roll-pitch-reduced-fc6",
             "nominal-attitude", "altitude-change", "el-al-1862", "aileron-loe-30",
             "engine-failure", "blind-elevator-loe")
DIGESTS = ("obs", "action", "reward", "info", "trajectory", "report")


def _canon(x: Any, h: Any) -> None:
    """Feed a canonical byte form of ``x`` into the hash ``h``."""
    if isinstance(x, dict):
        h.update(b"{")
        for k in sorted(x, key=str):
            h.update(str(k).encode() + b":")
            _canon(x[k], h)
        h.update(b"}")
    elif isinstance(x, list | tuple):
        h.update(b"[")
        for v in x:
            _canon(v, h)
        h.update(b"]")
    elif isinstance(x, bool | np.bool_):
        h.update(b"T" if x else b"F")
    elif isinstance(x, float | np.floating):
        h.update(float(x).hex().encode())
    elif isinstance(x, int | np.integer):
        h.update(b"i" + str(int(x)).encode())
    elif isinstance(x, np.ndarray):
        h.update(str(x.dtype).encode() + str(x.shape).encode())
        h.update(np.ascontiguousarray(x).tobytes())
    elif x is None or isinstance(x, str):
        h.update(repr(x).encode())
    else:
        h.update(repr(x).encode())


def _episode_seconds(scenario: str, max_s: float) -> float:
    sc = get_scenario(scenario)
    last_onset = max([float(f.onset_s) for f in sc.fault_list()], default=0.0)
    return min(sc.duration_s, max(max_s, last_onset + 10.0))


def fingerprint_episode(policy_name: str, scenario: str, seed: int, max_s: float
                        ) -> dict[str, Any]:
    """Fly one episode and return its digests, length, outcome and headline metrics."""
    duration = _episode_seconds(scenario, max_s)
    kwargs = {**campaign_env_kwargs({}, True), "duration_s": duration}
    env = make_env(default_env_id(scenario), scenario, kwargs)
    hs = {k: hashlib.sha256() for k in DIGESTS}

    def feed_obs(obs: dict[str, np.ndarray]) -> None:
        for key, arr in obs.items():
            hs["obs"].update(key.encode())
            _canon(arr, hs["obs"])

    try:
        policy = make_policy(policy_name, env, None)
        c0 = time.process_time()
        obs, info = env.reset(seed=seed)
        feed_obs(obs)
        _canon(info, hs["info"])
        if callable(getattr(policy, "reset", None)):
            policy.reset()
        state: Any = None
        episode_start = np.ones((1,), dtype=bool)
        terminated = truncated = False
        steps = 0
        while not (terminated or truncated):
            action, state = policy.predict(obs, state=state, episode_start=episode_start,
                                           deterministic=True)
            _canon(np.asarray(action), hs["action"])
            episode_start = np.zeros((1,), dtype=bool)
            obs, reward, terminated, truncated, info = env.step(action)
            feed_obs(obs)
            hs["reward"].update(struct.pack("<d??", float(reward), bool(terminated),
                                            bool(truncated)))
            _canon(info, hs["info"])
            steps += 1
        cpu = time.process_time() - c0
        traj = env.unwrapped.trajectory()
        for name in sorted(traj.channels):
            hs["trajectory"].update(name.encode())
            _canon(np.asarray(traj.channels[name]), hs["trajectory"])
        report = assess(traj, assessment_task(env), limits=assessment_limits(env))
        rd = report.to_dict()
        _canon(rd, hs["report"])
    finally:
        env.close()
    nmae = rd["metrics"].get("nmae_mean")
    return {"policy": policy_name, "scenario": scenario, "seed": seed, "duration_s": duration,
            "steps": steps, "terminated": bool(terminated), "passed": rd["passed"],
            "nmae_mean": None if nmae is None or not math.isfinite(nmae) else nmae,
            "cpu_s": cpu, **{k: h.hexdigest() for k, h in hs.items()}}


def compare(rows: list[dict[str, Any]], old: list[dict[str, Any]]) -> list[str]:
    """Lines naming every episode and digest that differs from ``old`` (empty: identical)."""
    by_key = {(r["policy"], r["scenario"], r["seed"]): r for r in old}
    bad = []
    for r in rows:
        o = by_key.get((r["policy"], r["scenario"], r["seed"]))
        if o is None:
            bad.append(f"{r['policy']} {r['scenario']} seed {r['seed']}: not in the old run")
            continue
        diff = [k for k in (*DIGESTS, "steps", "passed") if r[k] != o[k]]
        if diff:
            bad.append(f"{r['policy']} {r['scenario']} seed {r['seed']}: differs in {diff}")
    return bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--max-s", type=float, default=20.0,
                    help="longest episode, s (extended to 10 s past the last fault onset)")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--compare", type=Path, default=None,
                    help="an earlier run's JSON: report bitwise agreement, exit 1 if not")
    args = ap.parse_args(argv)
    rows = []
    print(f"{'policy':14s} {'scenario':36s} {'seed':>4s} {'steps':>6s} {'pass':>5s} "
          f"{'nMAE':>8s} {'cpu s':>6s}  " + " ".join(f"{k:>10s}" for k in DIGESTS))
    for p in [s for s in args.policies.split(",") if s]:
        for sc in [s for s in args.scenarios.split(",") if s]:
            for seed in [int(s) for s in args.seeds.split(",") if s]:
                r = fingerprint_episode(p, sc, seed, args.max_s)
                rows.append(r)
                nmae = "-" if r["nmae_mean"] is None else f"{r['nmae_mean']:.5f}"
                print(f"{p:14s} {sc:36s} {seed:4d} {r['steps']:6d} {str(r['passed']):>5s} "
                      f"{nmae:>8s} {r['cpu_s']:6.2f}  "
                      + " ".join(f"{r[k][:10]:>10s}" for k in DIGESTS), flush=True)
    import ftfc_gym

    out: dict[str, Any] = {"package": ftfc_gym.__file__, "rows": rows}
    status = 0
    if args.compare is not None:
        old = json.loads(args.compare.read_text())["rows"]
        bad = compare(rows, old)
        out["compared_with"] = str(args.compare)
        out["identical"] = not bad
        out["differences"] = bad
        print("\n".join(bad) if bad else
              f"bitwise identical to {args.compare} ({len(rows)} episodes, every digest)")
        status = 1 if bad else 0
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=2))
    return status


if __name__ == "__main__":
    sys.exit(main())
