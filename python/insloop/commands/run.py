"""``insloop run``: the main job.

With no scenario it runs the thesis comparison — ``thesis-no-tc`` and
``thesis-tc``, the same wind-disturbed, SINS-fed flight without and with
temperature compensation — and writes the HTML report; with a scenario (a
built-in name or a TOML file) it runs that one.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import scenarios
from ..sim import SEED_LIMIT, _as_int, load_scenario
from ._closed_loop import add_output_options, run_and_report

THESIS = ["thesis-no-tc", "thesis-tc"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run", help="run a scenario (default: the thesis comparison) and write a report"
    )
    p.add_argument(
        "scenario",
        nargs="?",
        help=f"built-in name ({', '.join(scenarios.names())}) or TOML file; default: the thesis comparison",
    )
    p.add_argument("-o", "--out", default="out", help="output directory (default: out)")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--no-report", action="store_true", help="write the NetCDF results only")
    add_output_options(p)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    names = THESIS if args.scenario is None else [args.scenario]
    scs = [load_scenario(n) for n in names]
    if args.seed is not None:
        seed = _as_int("--seed", args.seed, 0, SEED_LIMIT)
        scs = [s.with_overrides({"seed": seed}) for s in scs]
    title = (
        "insloop: SINS accuracy with and without temperature compensation"
        if args.scenario is None
        else None
    )
    return run_and_report(scs, Path(args.out), title=title, report=not args.no_report, args=args)
