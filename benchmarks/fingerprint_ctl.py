"""Fingerprint seeded campaign episodes of the model-based and classical controllers.

    PYTHONPATH=. python benchmarks/fingerprint_ctl.py --json /tmp/fp0.json --npz /tmp/fp0.npz
    PYTHONPATH=. python benchmarks/fingerprint_ctl.py --json /tmp/fp1.json --compare /tmp/fp0.npz

(``PYTHONPATH=.`` from the worktree root, so that the worktree's package is the one imported.)

Flies ``--policies`` (default ``conventional,ndi-pinv,ndi-mpc``) on ``--scenarios`` (default
``nominal``, ``hydraulic-loss-1-4``, ``aggressive-roll-pitch-reduced-fc6``,
``nominal-attitude``) for ``--seeds`` (default 0 and 1) with the campaign disturbances
(:func:`ftfc_gym.evaluation.compare.campaign_env_kwargs`), each episode cut at
``--duration`` s (default 20 s) when the scenario is longer. Per episode it prints and stores
the sha256 of the action and of the observation arrays (every step), the assessment's metrics
and pass/fail, and the CPU time (``time.process_time``) of the episode and of the policy's
``predict`` calls alone, per simulated second (the first ``predict``, which builds the
controller, counted apart).

Speed work on the controllers' shared Python must leave every fingerprint bitwise identical;
``--compare`` (an ``--npz`` of an earlier run) prints the largest action difference (in the
normalised action, and in rad through each effector's half-range) and the largest metric
difference per episode, for changes that reorder floating-point evaluation.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ftfc_gym.assessment import assess
from ftfc_gym.envs.scenarios import get_scenario
from ftfc_gym.evaluation.compare import campaign_env_kwargs, default_env_id
from ftfc_gym.evaluation.episode import assessment_limits, assessment_task, make_env
from ftfc_gym.evaluation.policies import make_policy

POLICIES = ("conventional", "ndi-pinv", "ndi-mpc")
SCENARIOS = ("nominal", "hydraulic-loss-1-4", "aggressive-roll-pitch-reduced-fc6",
             "nominal-attitude")


def _sha(chunks: list[np.ndarray]) -> str:
    h = hashlib.sha256()
    for c in chunks:
        h.update(np.ascontiguousarray(c).tobytes())
    return h.hexdigest()


def fly(policy: str, scenario: str, seed: int, duration: float) -> dict[str, Any]:
    """One seeded campaign episode: hashes, metrics, CPU times and the action array."""
    kwargs = campaign_env_kwargs({}, True)
    if float(get_scenario(scenario).duration_s) > duration:
        kwargs = {**kwargs, "duration_s": duration}
    env = make_env(default_env_id(scenario), scenario, kwargs)
    try:
        pol = make_policy(policy, env, None)
        c0 = time.process_time()
        obs, _ = env.reset(seed=seed)
        pol.reset()
        actions: list[np.ndarray] = []
        observations: list[np.ndarray] = [obs[k] for k in sorted(obs)]
        start = np.ones((1,), dtype=bool)
        done = False
        pcpu = 0.0
        first_cpu = None
        while not done:
            p0 = time.process_time()
            a, _ = pol.predict(obs, state=None, episode_start=start, deterministic=True)
            if first_cpu is None:  # builds the controller (tables, gain design): kept apart
                first_cpu = time.process_time() - p0
            else:
                pcpu += time.process_time() - p0
            start = np.zeros((1,), dtype=bool)
            actions.append(np.array(a, copy=True))
            obs, _, term, trunc, _ = env.step(a)
            observations.extend(obs[k] for k in sorted(obs))
            done = term or trunc
        cpu = time.process_time() - c0
        traj = env.unwrapped.trajectory()
        rep = assess(traj, assessment_task(env), limits=assessment_limits(env))
        half = np.array([0.5 * (e.max_value - e.min_value) for e in env.unwrapped.effectors])
    finally:
        env.close()
    act = np.stack(actions)
    sim = len(actions) * float(env.unwrapped.control_dt)
    metrics = {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
               for k, v in rep.metrics.items()}
    return {"policy": policy, "scenario": scenario, "seed": seed, "steps": len(actions),
            "sim_s": sim, "actions_sha256": _sha([act]), "obs_sha256": _sha(observations),
            "passed": bool(rep.passed),
            "criteria": {c.name: [c.value, bool(c.passed)] for c in rep.criteria},
            "metrics": metrics, "cpu_s": cpu, "policy_first_step_cpu_s": first_cpu,
            "policy_cpu_s": pcpu, "policy_cpu_per_sim_s": pcpu / (sim - float(
                env.unwrapped.control_dt)), "cpu_per_sim_s": cpu / sim,
            "_actions": act, "_half_range": half}


def _num_diff(a: Any, b: Any) -> float:
    """Largest absolute difference between two metric values (inf if they differ in kind)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return math.inf
        return max((_num_diff(a[k], b[k]) for k in a), default=0.0)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return math.inf
        return max((_num_diff(x, y) for x, y in zip(a, b, strict=True)), default=0.0)
    if isinstance(a, bool) or isinstance(b, bool):
        return 0.0 if a == b else math.inf
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) and math.isnan(b):
            return 0.0
        return abs(float(a) - float(b))
    return 0.0 if a == b else math.inf


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--duration", type=float, default=20.0, help="cut longer episodes, s")
    ap.add_argument("--json", type=Path, default=None, help="write the table as JSON")
    ap.add_argument("--npz", type=Path, default=None, help="write the action arrays")
    ap.add_argument("--compare", type=Path, default=None,
                    help="an earlier --npz (its .json next to it) to compare with")
    args = ap.parse_args(argv)
    policies = [p for p in args.policies.split(",") if p]
    scenarios = [s for s in args.scenarios.split(",") if s]
    seeds = [int(s) for s in args.seeds.split(",") if s]
    old_actions = dict(np.load(args.compare)) if args.compare is not None else {}
    old_rows: dict[str, dict[str, Any]] = {}
    if args.compare is not None and args.compare.with_suffix(".json").exists():
        for r in json.loads(args.compare.with_suffix(".json").read_text())["rows"]:
            old_rows[f"{r['policy']}|{r['scenario']}|{r['seed']}"] = r
    rows, arrays = [], {}
    print(f"{'policy':13s} {'scenario':34s} seed  steps  actions-sha256    obs-sha256        "
          "pass  pol-cpu/sim-s  match")
    for p in policies:
        for s in scenarios:
            for seed in seeds:
                r = fly(p, s, seed, args.duration)
                key = f"{p}|{s}|{seed}"
                act, half = r.pop("_actions"), r.pop("_half_range")
                arrays[key] = act
                match = ""
                if key in old_actions:
                    old = old_actions[key]
                    if old.shape != act.shape:
                        r["max_action_diff"] = r["max_action_diff_rad"] = math.inf
                    else:
                        d = np.abs(act.astype(float) - old.astype(float))
                        r["max_action_diff"] = float(d.max(initial=0.0))
                        r["max_action_diff_rad"] = float((d * half).max(initial=0.0))
                    o = old_rows.get(key)
                    if o is not None:
                        r["max_metric_diff"] = max(_num_diff(r["metrics"], o["metrics"]),
                                                   _num_diff(r["criteria"], o["criteria"]))
                        r["bitwise"] = (o["actions_sha256"] == r["actions_sha256"]
                                        and o["obs_sha256"] == r["obs_sha256"])
                        r["passed_same"] = o["passed"] == r["passed"]
                    match = ("bitwise" if r.get("bitwise") else
                             f"da={r['max_action_diff_rad']:.1e} rad "
                             f"dm={r.get('max_metric_diff', math.nan):.1e}")
                rows.append(r)
                print(f"{p:13s} {s:34s} {seed:4d} {r['steps']:6d}  "
                      f"{r['actions_sha256'][:16]}  {r['obs_sha256'][:16]}  "
                      f"{'yes' if r['passed'] else 'no ':4s}  "
                      f"{r['policy_cpu_per_sim_s']:.4f} s      {match}", flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps({"rows": rows}, indent=2, default=str))
    if args.npz is not None:
        np.savez(args.npz, **arrays)
    if old_actions:
        bad = [r for r in rows if not r.get("bitwise", False)]
        print(f"{len(rows) - len(bad)} of {len(rows)} episodes bitwise identical")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
