"""``insloop trajectory``: ideal IMU data, truth and initial state from a trajectory."""

from __future__ import annotations

import argparse

from .. import _core, trajectories
from ..trajectory import generate


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "trajectory", help="generate ideal IMU data and truth from a trajectory spec"
    )
    p.add_argument("spec", help=f"built-in name ({', '.join(trajectories.names())}) or TOML file")
    p.add_argument("-o", "--out", required=True, help="output directory (imu, truth, init.toml)")
    p.add_argument("--rate-hz", type=float, default=100.0)
    p.add_argument("--kind", default="increments", choices=["increments", "rates"])
    p.add_argument("--format", default="csv", choices=["csv", "npz", "parquet"])
    p.add_argument("--earth", default="krasovsky", choices=_core.ELLIPSOIDS)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from ..atomic import check_writable

    check_writable(args.out)
    data = generate(trajectories.resolve(args.spec), args.rate_hz, args.earth)
    files = data.write(args.out, args.kind, args.format)
    for k, f in files.items():
        print(f"{k:>6}: {f}")
    return 0
