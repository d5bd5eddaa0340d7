"""The benchmark campaign: every built-in controller and shipped agent through every fixed
scenario, timed.

    python benchmarks/benchmark_card.py --episodes 5 --workers 2 --out results/card \
        --docs docs/

Runs ``ftfc-gym compare`` (campaign disturbances: light turbulence and sensor noise), prints the
wall time, the number of scenarios that separate each pair of policies (the card's targets:
at least 6 where ``conventional`` fails and ``ndi-mpc`` passes, at least one where ``ndi-mpc``
fails, and the scenarios where ``ndi-mpc`` and ``ndi-pinv`` differ), and writes
``<out>/benchmark_card.json``; with ``--docs`` it also copies the card (``card.md``,
``card.png``) there. A rerun into the same ``--out`` reuses the stored episodes (so time a
fresh directory).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time
from pathlib import Path

from ftfc_gym.evaluation.benchmark_card import (
    CARD_POLICIES,
    cell_stats,
    load_results,
    separating_scenarios,
)
from ftfc_gym.evaluation.compare import compare, fixed_scenarios
from ftfc_gym.evaluation.provenance import machine

POLICIES = CARD_POLICIES
"""The card's policies (:data:`~ftfc_gym.evaluation.benchmark_card.CARD_POLICIES`)."""


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--scenarios", default="all")
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="results/card")
    ap.add_argument("--docs", default=None, help="copy card.md and card.png here")
    args = ap.parse_args(argv)
    if args.docs:  # before the campaign, not after it: a bad folder must not cost a run
        docs = Path(args.docs)
        if docs.exists() and not docs.is_dir():
            ap.error(f"--docs {args.docs!r} is not a folder")
        docs.mkdir(parents=True, exist_ok=True)
    pols = [p for p in args.policies.split(",") if p]
    t0 = time.perf_counter()
    compare(pols, args.scenarios, args.out, episodes=args.episodes, workers=args.workers,
            plots=False)
    wall = time.perf_counter() - t0
    results = load_results(args.out)
    pairs = {f"{a} passes, {b} fails": separating_scenarios(results, a, b)
             for a in pols for b in pols if a != b}
    mpc_fails = [r["scenario"] for r in results if r["policy"] == "ndi-mpc"
                 and cell_stats(r).pass_rate <= 0.5]
    summary = {
        "policies": pols,
        "scenarios": fixed_scenarios() if args.scenarios == "all" else args.scenarios,
        "episodes": args.episodes, "workers": args.workers, "wall_time_s": wall,
        "cpu_count": os.cpu_count(), "machine": machine(),
        "load_average_1min": os.getloadavg()[0],
        "note": "measured on a shared machine; see load_average_1min",
        "separating": pairs, "ndi_mpc_fails": mpc_fails,
        "cells": [cell_stats(r).to_dict() for r in results],
    }
    out = Path(args.out) / "benchmark_card.json"
    out.write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    print(f"{len(results)} cells, {args.episodes} episode(s) each, {args.workers} workers: "
          f"{wall:.0f} s wall (load average {summary['load_average_1min']:.1f} on "
          f"{os.cpu_count()} cores)")
    for k, v in pairs.items():
        if v:
            print(f"  {k}: {len(v)}  ({', '.join(v)})")
    print(f"  ndi-mpc fails (pass rate <= 0.5): {len(mpc_fails)}  ({', '.join(mpc_fails)})")
    print(f"wrote {out}")
    if args.docs:
        for name in ("card.md", "card.png"):
            shutil.copy(Path(args.out) / name, Path(args.docs) / name)
            print(f"wrote {Path(args.docs) / name}")


if __name__ == "__main__":
    main()
