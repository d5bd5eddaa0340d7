"""Estimate the benchmark campaign's wall time from the CPU time of single episodes.

    python benchmarks/campaign_time.py --scenarios nominal,hydraulic-loss-1-4 --json /tmp/ct.json

Flies one episode (seed 0, campaign disturbances) of every policy in ``--policies`` on every
scenario in ``--scenarios`` (default: every fixed scenario) in this process, one after the
other, and records each episode's CPU time (``time.process_time``: less sensitive than wall
time to other jobs on a shared machine, though not immune) and wall time. The estimate for
``compare --episodes E --workers W`` is the CPU time summed over the flown episodes, times
``E``, divided by ``W`` (the runner keeps ``W`` worker processes busy, longest jobs first, so
the packing loss is small against a campaign of many episodes); scenarios not flown are
extrapolated from the CPU time per simulated second of the flown ones of the same task. A
one-second episode per policy first takes the one-off start-up (imports, the first JSBSim
load) out of the timing; the estimate excludes the runner's start-up and the card, a few
seconds.

Run it on a quiet machine for a figure to quote; on a loaded one, label it so.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ftfc_gym.envs.scenarios import get_scenario
from ftfc_gym.evaluation.compare import campaign_env_kwargs, default_env_id, fixed_scenarios
from ftfc_gym.evaluation.episode import fly_episode
from ftfc_gym.evaluation.records import EvaluationJob

POLICIES = ("zero", "conventional", "ndi-pinv", "ndi-mpc")


def time_episode(policy: str, scenario: str, seed: int = 0) -> dict[str, object]:
    """Fly one campaign episode; CPU and wall time (s), simulated length (s) and outcome."""
    job = EvaluationJob(policy, default_env_id(scenario), scenario, seed,
                        campaign_env_kwargs({}, True), None)
    c0, w0 = time.process_time(), time.perf_counter()
    rec = fly_episode(job, keep_trajectory=False)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return {"policy": policy, "scenario": scenario, "task": get_scenario(scenario).task,
            "sim_s": rec.episode["length_s"], "cpu_s": cpu, "wall_s": wall,
            "nmae_mean": rec.episode["metrics"].get("nmae_mean"),
            "passed": rec.episode["passed"]}


def estimate(rows: list[dict[str, object]], policies: list[str], episodes: int,
             workers: int) -> dict[str, object]:
    """Campaign CPU and wall time (s) over every fixed scenario from the flown ``rows``."""
    per_policy: dict[str, float] = {}
    for p in policies:
        mine = [r for r in rows if r["policy"] == p]
        rate: dict[str, float] = {}
        for task in {str(r["task"]) for r in mine}:
            rs = [r for r in mine if r["task"] == task]
            rate[task] = sum(float(r["cpu_s"]) for r in rs) / sum(float(r["sim_s"]) for r in rs)
        overall = sum(float(r["cpu_s"]) for r in mine) / sum(float(r["sim_s"]) for r in mine)
        flown = {str(r["scenario"]): float(r["cpu_s"]) for r in mine}
        total = 0.0
        for name in fixed_scenarios():
            if name in flown:
                total += flown[name]
            else:
                sc = get_scenario(name)
                total += rate.get(sc.task, overall) * sc.duration_s
        per_policy[p] = total * episodes
    cpu = sum(per_policy.values())
    return {"episodes": episodes, "workers": workers, "cpu_s_per_policy": per_policy,
            "cpu_s": cpu, "wall_s_estimate": cpu / workers}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--scenarios", default="all", help="comma-separated, or all")
    ap.add_argument("--episodes", type=int, default=5, help="episodes per cell of the estimate")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    policies = [p for p in args.policies.split(",") if p]
    scenarios = (fixed_scenarios() if args.scenarios == "all"
                 else [s for s in args.scenarios.split(",") if s])
    for p in policies:  # one-off start-up (imports, first JSBSim load) outside the timing
        fly_episode(EvaluationJob(p, default_env_id(scenarios[0]), scenarios[0], 0,
                                  {"duration_s": 1.0}, None), keep_trajectory=False)
    rows = []
    for s in scenarios:
        for p in policies:
            row = time_episode(p, s)
            rows.append(row)
            print(f"{p:14s} {s:34s} sim {row['sim_s']:6.1f} s  cpu {row['cpu_s']:6.2f} s  "
                  f"wall {row['wall_s']:6.2f} s", flush=True)
    est = estimate(rows, policies, args.episodes, args.workers)
    for p, c in est["cpu_s_per_policy"].items():
        print(f"{p:14s} campaign CPU {c:8.0f} s")
    print(f"campaign ({args.episodes} episodes, {args.workers} workers): CPU {est['cpu_s']:.0f} s, "
          f"wall about {est['wall_s_estimate'] / 60:.1f} min")
    if args.json is not None:
        args.json.write_text(json.dumps({"rows": rows, "estimate": est}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
