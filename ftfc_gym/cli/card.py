"""``ftfc-gym card``: the benchmark card (scenario x policy) of a comparison's results.

The summary is checked before the card is made: a ``results.json`` that does not match the
digest ``compare`` wrote beside it is refused (exit status 2); one without a digest, or whose
episodes changed since, is carded with a warning on stderr
(:func:`~ftfc_gym.evaluation.summary.check_summary`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ftfc_gym.errors import UserInputError, user_input

__all__ = ["add_parser", "card_command"]


def card_command(*, results: str | Path, out_dir: str | Path | None = None,
                 sees_fdi: Mapping[str, bool] | None = None,
                 feasibility: str | Path | None = None,
                 sweeps: Sequence[str | Path] = ()) -> int:
    """Write ``card.md``, ``card.png`` and ``card.json`` of ``results`` (a ``compare --out``
    directory or its ``results.json``) into ``out_dir`` (default: beside ``results.json``)
    and print the card's matrix; ``sees_fdi``: policy -> whether it reads the FDI report, for
    policies whose configuration does not say; ``feasibility``: the JSON of
    ``benchmarks/feasibility.py``, whose labels the card gives the scenarios no policy passes;
    ``sweeps``: sweep JSON files or folders of them, whose breaking points and lowest
    airspeeds the card shows. Returns the exit status."""
    from ftfc_gym.evaluation.benchmark_card import (
        card_markdown,
        load_feasibility,
        load_results,
        load_sweeps,
        write_card,
    )
    from ftfc_gym.evaluation.checks import check_out_dir
    from ftfc_gym.evaluation.summary import RESULTS_FILE, check_summary

    rows = load_feasibility(feasibility) if feasibility is not None else None
    swept = load_sweeps(sweeps)
    src = Path(results)
    if not src.exists():
        raise UserInputError(f"--results {str(src)!r}: no such file or folder; give a "
                             "compare --out folder or its results.json")
    if src.is_dir() and not (src / RESULTS_FILE).is_file():
        raise UserInputError(f"--results {str(src)!r}: the folder has no {RESULTS_FILE} (run "
                             "ftfc-gym compare --out into it first)")
    # a results.json of the wrong shape fails here, named, whatever it trips over
    with user_input(f"--results {str(src)!r}",
                    kinds=(ValueError, OSError, KeyError, TypeError, AttributeError)):
        records = load_results(src)
        warnings = check_summary(src / RESULTS_FILE if src.is_dir() else src)
        text = card_markdown(records, sees_fdi, feasibility=rows, sweeps=swept)
    for w in warnings:
        print(f"ftfc-gym card: warning: {w}", file=sys.stderr)
    out = check_out_dir(out_dir if out_dir else (src if src.is_dir() else src.parent))
    files = write_card(records, out, sees_fdi, feasibility=rows, sweeps=swept)
    print(text.split("\n## Per cell")[0])
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def _card(args: argparse.Namespace) -> int:
    from ftfc_gym.evaluation.benchmark_card import parse_sees_fdi

    with user_input():
        sees = parse_sees_fdi(args.sees_fdi)
    return card_command(results=args.results, out_dir=args.out, sees_fdi=sees,
                        feasibility=args.feasibility, sweeps=args.sweeps or ())


def add_parser(sub: Any) -> None:
    """Add ``card`` to ``sub`` (the ``add_subparsers`` object)."""
    p = sub.add_parser("card", help="the benchmark card (scenario x policy) of a compare run")
    p.add_argument("--results", required=True, help="compare --out DIR or its results.json")
    p.add_argument("--out", default=None, help="directory for card.md/.png/.json "
                   "(default: %(default)s, beside results.json)")
    p.add_argument("--sees-fdi", dest="sees_fdi", default="",
                   help="policies that read the FDI report when their configuration does not "
                        "say, e.g. sac:agent.zip=yes,ppo:b.zip=no (default: %(default)r, none)")
    p.add_argument("--feasibility", default=None,
                   help="the JSON of benchmarks/feasibility.py: labels for the scenarios no "
                        "policy passes (default: %(default)s, none)")
    p.add_argument("--sweeps", nargs="+", default=None, metavar="PATH",
                   help="ftfc-gym sweep JSON files, or folders of them (benchmarks/"
                        "breaking_points.py's sweeps/): the card shows their breaking points "
                        "and lowest airspeeds (default: %(default)s, none)")
    p.set_defaults(func=_card)
