"""``insloop compare A B …``: run several scenarios and report them side by side."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..sim import SEED_LIMIT, _as_int, load_scenario
from ._closed_loop import add_output_options, run_and_report


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="run several scenarios and compare them in one report")
    p.add_argument("scenarios", nargs="+", help="built-in names or TOML files")
    p.add_argument("-o", "--out", default="out", help="output directory (default: out)")
    p.add_argument("--seed", type=int, help="override every scenario's seed")
    add_output_options(p)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    scs = [load_scenario(n) for n in args.scenarios]
    if args.seed is not None:
        seed = _as_int("--seed", args.seed, 0, SEED_LIMIT)
        scs = [s.with_overrides({"seed": seed}) for s in scs]
    # Results are keyed by scenario name; repeats get "-2", "-3" … (a note
    # on stderr says which).
    return run_and_report(scs, Path(args.out), title="insloop comparison", report=True, args=args)
