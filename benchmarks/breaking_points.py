"""The card's breaking-point table: each policy's breaking severity per graded failure kind.

    python benchmarks/breaking_points.py [--policies P1,P2,...] [--episodes 5] [--seed 0]
        [--env-kwargs JSON] --out DIR

The default policies are the card's: every built-in controller and the shipped rate agents that
read the FDI report (the swept scenarios are rate-task scenarios with the report; the agents
trained without it fly only the card's scenarios without one).

For every policy and every failure kind of :data:`KINDS` (one catalogue scenario each) this
runs ``ftfc-gym sweep --over severity`` (:func:`ftfc_gym.evaluation.sweep.sweep`), its JSON in
``DIR/sweeps/`` (an interrupted run resumes from there), and writes ``DIR/breaking_points.json``
(:func:`~ftfc_gym.evaluation.sweep.breaking_point_table`), ``DIR/breaking_points.md`` and
``DIR/breaking_points.png``: the table and figure the card shows, the way GTM resilience
studies report them (Matsutani et al. 2009).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ftfc_gym.evaluation.benchmark_card import sweep_policies
from ftfc_gym.evaluation.sweep import (
    breaking_point_markdown,
    breaking_point_table,
    plot_breaking_points,
    sweep,
)

KINDS: dict[str, str] = {
    "loss of effectiveness (elevators)": "elevator-loe-70",
    "loss of effectiveness (ailerons, roll)": "aileron-loe-70-roll",
    "stuck surface (left elevators)": "elevator-stuck-15",
    "hard-over (aileron)": "aileron-hardover",
    "hard-over (upper rudder)": "rudder-hardover",
    "runaway (both rudders)": "rudders-runaway-10",
    "stabiliser runaway (nose down)": "stabiliser-runaway-full",
}
"""Failure kind -> the catalogue scenario swept for it."""

POLICIES = sweep_policies()
"""The policies the card's table sweeps (see the module docstring)."""


def main(argv: list[str] | None = None) -> int:
    """Run the sweeps and write the table; the exit status."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--env-kwargs", default=None, metavar="JSON")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    env_kwargs = json.loads(args.env_kwargs) if args.env_kwargs else {}
    out = Path(args.out)
    (out / "sweeps").mkdir(parents=True, exist_ok=True)
    results = []
    for policy in [p.strip() for p in args.policies.split(",") if p.strip()]:
        for kind, scenario in KINDS.items():
            path = out / "sweeps" / f"{policy.replace(':', '_').replace('/', '_')}__{scenario}.json"
            print(f"{policy} / {kind} ({scenario})", flush=True)
            res = sweep(policy, scenario, "severity", path, seed=args.seed,
                        episodes=args.episodes, env_kwargs=env_kwargs)
            res["kind"] = kind
            results.append(res)
    table = breaking_point_table(results)
    table["kinds"] = {sc: kind for kind, sc in KINDS.items()}
    (out / "breaking_points.json").write_text(json.dumps(table, indent=2) + "\n",
                                              encoding="utf-8")
    (out / "breaking_points.md").write_text(breaking_point_markdown(table), encoding="utf-8")
    plot_breaking_points(table, out / "breaking_points.png")
    print(breaking_point_markdown(table))
    return 0


if __name__ == "__main__":
    sys.exit(main())
