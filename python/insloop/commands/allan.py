"""``insloop allan``: simulate a static IMU and read its noise terms off the
Allan deviation (ARW/VRW, bias instability, RRW), printed next to the
configured values, with a PNG of the curve and its slope lines."""

from __future__ import annotations

import argparse

import numpy as np

from .. import allan, imu
from ..errors import InputError

#: Keep the analysed record at most this long; longer records are block-averaged
#: in Rust (the Allan variance at multiples of the block is unchanged).
MAX_SAMPLES = 2_000_000


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "allan",
        help="Allan deviation of a simulated static IMU, with ARW / bias instability / RRW",
    )
    p.add_argument("--preset", default="tactical", choices=imu.presets(), help="IMU preset")
    p.add_argument("--hours", type=float, default=2.0, help="record length, h (default 2)")
    p.add_argument("--rate-hz", type=float, default=100.0, help="IMU sample rate (default 100)")
    p.add_argument("--sensor", choices=("gyro", "accel"), default="gyro")
    p.add_argument(
        "--axis",
        choices=("x", "y", "z", "all"),
        default="all",
        help="axis to analyse; 'all' averages the three Allan variances",
    )
    p.add_argument(
        "--method",
        choices=("fit", "slopes"),
        default="fit",
        help="read-out: IEEE 952 model fit (default) or graphical slopes",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--run", type=int, default=0)
    p.add_argument("-o", "--out", default="allan.png", help="PNG file (default allan.png)")
    p.set_defaults(func=main)


def configured_terms(cfg: dict, sensor: str) -> dict[str, float]:
    """The configured N, B, K of a triad in datasheet units (x axis)."""

    def x(v):
        return float(v[0] if isinstance(v, list) else v)

    t = cfg[sensor]
    if sensor == "gyro":
        n = x(t["arw_deg_rt_h"]) or x(t["noise_density_deg_s_rt_hz"]) * 60.0
        if "NoiseDensity" in t:
            n = x(t["NoiseDensity"]) * 180.0 / np.pi * 60.0
        return {
            "arw_deg_rt_h": n,
            "bias_instability_deg_h": x(t["bias_instability_deg_h"]),
            "rrw_deg_h_rt_h": x(t["rrw_deg_h_rt_h"]),
        }
    n = x(t["vrw_m_s_rt_h"]) or x(t["noise_density_ug_rt_hz"]) * allan.G0 * 1e-6 * 60.0
    if "NoiseDensity" in t:
        n = x(t["NoiseDensity"]) * 60.0
    return {
        "vrw_m_s_rt_h": n,
        "bias_instability_ug": x(t["bias_instability_ug"]),
        "rrw_ug_rt_h": x(t["rrw_ug_rt_h"]),
    }


def main(args: argparse.Namespace) -> int:
    if not args.hours > 0 or not args.rate_hz > 0:
        raise InputError("--hours and --rate-hz must be > 0")
    from pathlib import Path

    from ..atomic import OutputError, check_writable

    if Path(args.out).is_dir():
        raise OutputError(f"{args.out}: is a directory; -o names the PNG file")
    check_writable(Path(args.out).parent)  # before the work, not after
    n = int(round(args.hours * 3600.0 * args.rate_hz))
    block = max(1, int(np.ceil(n / MAX_SAMPLES)))
    from ._progress import busy, enabled

    with busy("simulating the static IMU", enabled()):
        ds = imu.simulate_static(
            args.preset,
            args.hours * 3600.0,
            args.rate_hz,
            seed=args.seed,
            run=args.run,
            block=block,
        )
    unit = "rad_s" if args.sensor == "gyro" else "m_s2"
    axes = ("x", "y", "z") if args.axis == "all" else (args.axis,)
    rate = args.rate_hz / block
    avars = []
    for ax in axes:
        tau, ad, m = allan.adev(ds[f"{args.sensor}_{ax}_{unit}"].values, rate)
        avars.append(ad**2)
    ad = np.sqrt(np.mean(avars, axis=0))
    r = allan.readout(
        tau,
        ad,
        n_samples=ds.sizes["t_s"] * len(axes),
        m=m,
        method=args.method,
        sensor=args.sensor,
    )
    got = r.datasheet_units()
    conf = configured_terms(imu.config(args.preset), args.sensor)
    print(
        f"Allan deviation: preset {args.preset}, {args.sensor} axis {args.axis}, "
        f"{args.hours:g} h at {args.rate_hz:g} Hz (seed {args.seed}, run {args.run}), "
        f"read-out method '{args.method}'"
    )
    print(f"  {'term':<24}{'read-out':>12}{'configured':>12}{'ratio':>8}")
    for (k, v), c in zip(got.items(), conf.values(), strict=True):
        if v == 0.0:
            # The fit found no such term: the record is too short (or the term is off).
            print(f"  {k:<24}{'unresolved':>12}{c:12.5g}{'-':>8}")
            continue
        ratio = f"{v / c:8.3f}" if c > 0 else f"{'-':>8}"
        print(f"  {k:<24}{v:12.5g}{c:12.5g}{ratio}")
    allan.plot(
        tau,
        ad,
        r,
        sensor=args.sensor,
        path=args.out,
        configured=conf,
        title=f"insloop allan: {args.preset} {args.sensor} ({args.hours:g} h, {args.rate_hz:g} Hz)",
    )
    print(f"plot saved to {args.out}")
    return 0
