"""``ftfc-gym sweep``: the breaking point of a policy on a scenario over one parameter.

    ftfc-gym sweep --policy NAME --scenario NAME --over {severity,airspeed} --json PATH
                   [--seed S] [--episodes N] [--env-kwargs JSON] [--max-evaluations K]
                   [--range EASY HARD]

The search runs from the easy end to the hard end: severity 0 to 1, airspeed from the
scenario's own speed down to the lowest the model takes, or the scenario's own bracket (the El
Al approach scenarios: 300 kt down to below their lowest trimmable speed,
``ftfc_gym.evaluation.sweep.AIRSPEED_RANGES_KTS``); ``--range`` gives another.

Bad input (an unknown policy, scenario or parameter, a scenario without a graded failure, a
JSON file holding another sweep) exits with status 2 and one line, before anything flies.
Every value flown is written to ``--json`` at once: Ctrl-C ends the sweep with status 130 and
the values kept, and the same command resumes it (:mod:`ftfc_gym.evaluation.sweep`).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ftfc_gym.cli.common import CliError, check_json_option, parse_json_object
from ftfc_gym.errors import user_input

__all__ = ["add_parser", "sweep_command"]


def sweep_command(args: argparse.Namespace) -> int:
    """Run the sweep of the parsed ``args``; the exit status."""
    from ftfc_gym.controllers.registry import check_policy_spec
    from ftfc_gym.evaluation.sweep import SweepError, SweepPoint, sweep

    path = check_json_option(args.json)
    env_kwargs = parse_json_object(args.env_kwargs, "--env-kwargs")
    if args.max_evaluations < 2:
        raise CliError(f"--max-evaluations {args.max_evaluations}: give an integer >= 2")
    with user_input("--policy"):
        check_policy_spec(args.policy)

    def show(p: SweepPoint) -> None:
        verdict = "passes" if p.passed else "fails"
        why = f" ({p.error})" if p.error else ""
        if p.start_feasible is False:
            why += " (no trim at the start: it starts from the least-residual state)"
        print(f"  {args.over} = {p.value:g}: {verdict}, {p.passes}/{p.episodes}{why}",
              flush=True)

    try:
        with user_input(kinds=(SweepError,)):
            out = sweep(args.policy, args.scenario, args.over, path, seed=args.seed,
                        episodes=args.episodes, env_kwargs=env_kwargs,
                        max_evaluations=args.max_evaluations, progress=show,
                        value_range=args.range, judge=args.judge)
    except KeyboardInterrupt:
        print(f"\nftfc-gym sweep: interrupted; the values flown are kept in {path} and the "
              "same command resumes", file=sys.stderr)
        return 130
    bp = out["breaking_point"]
    if bp is None:
        print(f"{args.policy} on {args.scenario}: passes over the whole range {out['range']}")
    else:
        last = out["last_passing"]
        print(f"{args.policy} on {args.scenario}: breaking point {args.over} = {bp:g} "
              f"(last passing {'none' if last is None else format(last, 'g')}, catalogue "
              f"value {out['scenario_value']:g})")
    if out["non_monotone"]:
        print(f"  not monotone: passes again at {out['non_monotone']}")
    print(f"wrote {path}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    return sweep_command(args)


def add_parser(sub: Any) -> None:
    """Add the ``sweep`` subcommand to the subparsers ``sub``."""
    from ftfc_gym.evaluation.sweep import JUDGES, MAX_EVALUATIONS, SWEEP_PARAMETERS

    p = sub.add_parser("sweep", help="bisect a scenario parameter to the policy's breaking "
                                     "point", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", required=True, help="policy spec, e.g. ndi-mpc or sac:PATH")
    p.add_argument("--scenario", required=True, help="fixed catalogue scenario")
    p.add_argument("--over", required=True, metavar="PARAM",
                   help=f"parameter to sweep: one of {', '.join(SWEEP_PARAMETERS)}")
    p.add_argument("--json", required=True, metavar="PATH",
                   help="result file, written after every value (a rerun resumes from it)")
    p.add_argument("--seed", type=int, default=0,
                   help="first seed; each value flies seed, seed+1, ... (default: %(default)s)")
    p.add_argument("--episodes", type=int, default=1,
                   help="episodes per value; a value passes when all of them pass "
                        "(default: %(default)s)")
    p.add_argument("--env-kwargs", default=None, metavar="JSON",
                   help="extra gym.make keywords as a JSON object, e.g. "
                        "'{\"plant_version\": \"v1\"}' (default: %(default)s)")
    p.add_argument("--max-evaluations", type=int, default=MAX_EVALUATIONS, metavar="K",
                   help="most values flown (default: %(default)s)")
    p.add_argument("--judge", default="all", metavar="|".join(JUDGES),
                   help="what makes an episode pass: every criterion (all) or control kept, "
                        "survival inside the flight envelope whatever the tracking (control: "
                        "the lowest controllable airspeed) (default: %(default)s)")
    p.add_argument("--range", type=float, nargs=2, default=None, metavar=("EASY", "HARD"),
                   help="the values the search runs between, easy end first (default: "
                        "%(default)s, which is severity 0 1 and for airspeed the scenario's "
                        "own bracket, or its own speed down to the model's lowest)")
    p.set_defaults(func=_sweep)
