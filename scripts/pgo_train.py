"""The training workload of the profile-guided build (scripts/build_pgo.py),
and the record that proves the optimised build computes the same bits.

It runs what users run, in proportions like theirs, through the public API:
the closed loop (thesis-tc with its chamber calibration, moderate turbulence;
the uncompensated thesis flight), a Monte Carlo on 2 threads with statistics
and percentile histograms, the EKF in the loop (tactical-gnss, gnss-outage
with its magnetometer), and the replay (increments and the seed's rates
algorithm, every step and 10 Hz output; aided by GNSS). An instrumented
build counts which branches and calls are hot; the final build lays its code
out by those counts. The counts only steer code layout and inlining: the
arithmetic, and so every result, stays the same.

    python scripts/pgo_train.py [--quick] [--record FILE.npz [--no-train]]

``--record`` writes short runs' results (every variable, floats as bit
patterns) for scripts/build_pgo.py to compare the two builds' with;
``--no-train`` writes only that record. ``--quick`` shortens the workload
(for the test of this script).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import insloop
from insloop.trajectories import resolve


def record_runs() -> dict[str, np.ndarray]:
    """Short runs of each path: every variable and coordinate (floats as
    uint64 bit patterns), the attributes as JSON (floats in repr, exact),
    and which core made them (build_pgo.py checks it is the build meant)."""
    out: dict[str, np.ndarray] = {
        "__core_file__": np.array(insloop._core.__file__),
        "__core_build__": np.array(insloop._core.__build__),
    }

    def keep(prefix: str, ds) -> None:
        for name, var in {**ds.coords, **ds.data_vars}.items():
            a = np.asarray(var.values)
            if a.dtype.kind == "f":
                a = np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)
            elif a.dtype.kind == "O":
                a = a.astype(str)
            out[f"{prefix}/{name}"] = a
        out[f"{prefix}/attrs"] = np.array(json.dumps(ds.attrs, sort_keys=True, default=str))

    keep("run", insloop.run(insloop.load_scenario("thesis-tc", {"duration_s": 60.0})).dataset)
    keep("ekf", insloop.run(insloop.load_scenario("gnss-outage", {"duration_s": 60.0})).dataset)
    keep("mc", insloop.monte_carlo("thesis-tc", 3, config={"duration_s": 30.0}, threads=2))
    td = insloop.generate_trajectory(resolve("s-turns"), 100.0)
    res = insloop.replay(td.imu("increments"), td.init, truth=td.truth(), output_rate_hz=1.0)
    keep("replay", res.dataset)
    return out


def _long_log(seconds: float) -> dict:
    """A trajectory: half a 20° banked turn, half straight, at 40 m/s."""
    start = {"lat_deg": 55.0, "lon_deg": 37.0, "alt_m": 500.0, "speed_m_s": 40.0}
    return {
        "start": {**start, "heading_deg": 10.0},
        "segment": [
            {"kind": "turn", "duration_s": 0.5 * seconds, "bank_deg": 20.0},
            {"kind": "straight", "duration_s": 0.5 * seconds},
        ],
    }


def train(quick: bool) -> None:
    scale = 0.1 if quick else 1.0
    t0 = time.perf_counter()

    def flight(name: str, seconds: float, extra: dict | None = None) -> None:
        sc = insloop.load_scenario(name, {"duration_s": seconds * scale, **(extra or {})})
        insloop.run(sc)

    moderate = {"flight": {"turbulence": {"severity": "moderate"}}}
    flight("thesis-tc", 3600.0, moderate)
    flight("thesis-no-tc", 300.0)
    insloop.monte_carlo("thesis-tc", 4, config={"duration_s": 1200.0 * scale}, threads=2)
    flight("tactical-gnss", 600.0)
    flight("gnss-outage", 600.0)
    # The replay's share like the closed loop's (≈ 1.4 M steps): a turn and a
    # straight, the two algorithms, 10 Hz output and every step.
    td = insloop.generate_trajectory(_long_log(1800.0 * scale), 100.0)
    for kind, algorithm in (("increments", "increments"), ("rates", "seed")):
        imu = td.imu(kind)
        for rate in (10.0, None):
            for _ in range(2):
                insloop.replay(imu, td.init, algorithm=algorithm, output_rate_hz=rate)
    truth = td.truth()
    idx = np.arange(20, truth["t_s"].size, 20)
    keys = ("t_s", "lat_deg", "lon_deg", "alt_m", "v_east_m_s", "v_north_m_s", "v_up_m_s")
    gnss = {k: np.asarray(truth[k])[idx] for k in keys}
    insloop.replay(td.imu("rates"), td.init, gnss=gnss)
    print(f"pgo_train: workload done in {time.perf_counter() - t0:.1f} s", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a tenth of the workload")
    ap.add_argument("--record", metavar="FILE.npz", help="write the check record here")
    ap.add_argument("--no-train", action="store_true", help="only write the record")
    args = ap.parse_args(argv)
    if args.no_train and not args.record:
        ap.error("--no-train without --record does nothing")
    if not args.no_train:
        train(args.quick)
    if args.record:
        np.savez(args.record, **record_runs())
    return 0


if __name__ == "__main__":
    sys.exit(main())
