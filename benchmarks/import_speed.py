"""Import speed of a PX4 ULog: one hour at 250 Hz (sensor_combined) with the
autopilot's estimate at 50 Hz, GNSS and baro at 5 Hz, written by
insloop.logs.synth, then timed through `insloop.logs.read_log` (pyulog parse
and conversion) and `import_log` (files written, Parquet by default).

Target: ≤ 10 s on one core. Usage: python benchmarks/import_speed.py [--minutes 60] [--format csv]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from insloop.logs import import_log, read_log, synth


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--rate-hz", type=float, default=250.0)
    ap.add_argument("--format", default="parquet", choices=("csv", "parquet", "npz"))
    args = ap.parse_args()
    n = int(args.minutes * 60 * args.rate_hz)
    t = 10.0 + np.arange(1, n + 1) / args.rate_hz
    rng = np.random.default_rng(0)
    dth = rng.normal(size=(n, 3)) * 1e-5
    dv = rng.normal(size=(n, 3)) * 1e-4 + [0.0, 0.0, -9.81 / args.rate_hz]
    every = int(args.rate_hz // 50)
    zeros = np.zeros(n)
    truth = {
        "lat_deg": np.full(n, 47.0),
        "lon_deg": np.full(n, 8.0),
        "alt_m": np.full(n, 400.0),
        "v_east_m_s": zeros,
        "v_north_m_s": zeros,
        "v_up_m_s": zeros,
        "heading_deg": zeros,
        "pitch_deg": zeros,
        "roll_deg": zeros,
    }
    imu = synth.px4_topics(t, dth, dv, temp_c=np.full(n, 30.0))
    est = synth.px4_topics(
        t, dth, dv, truth=truth, truth_every=every, gps_every=int(args.rate_hz // 5)
    )
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "hour.ulg"
        t0 = time.perf_counter()
        synth.write_ulog(path, imu + est[1:])
        t_write = time.perf_counter() - t0
        size = path.stat().st_size / 1e6
        t0 = time.perf_counter()
        log = read_log(path)
        t_read = time.perf_counter() - t0
        t0 = time.perf_counter()
        import_log(log, Path(d) / "out", table_format=args.format)
        t_files = time.perf_counter() - t0
    total = t_read + t_files
    print(
        f"ULog: {args.minutes:g} min at {args.rate_hz:g} Hz, {n} IMU samples, {size:.0f} MB (written in {t_write:.2f} s)"
    )
    print(f"read_log (pyulog + conversion): {t_read:.2f} s")
    print(f"files ({args.format}):             {t_files:.2f} s")
    print(f"import total: {total:.2f} s  ->  {n / total:,.0f} IMU steps/s  (target <= 10 s)")


if __name__ == "__main__":
    main()
