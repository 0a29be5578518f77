"""Speed of the aided navigation, end to end through the Python API.

1. The closed loop with the error-state EKF: the gnss-outage flight (thesis
   IMU, 15 states) and tactical-gnss (33 states), covariance at 100 Hz (every
   IMU step) and GNSS at 5 Hz, on one core. Issue target: >= 300 k steps/s.
2. Aided replay: the EKF over an IMU log with 5-Hz GNSS fixes (covariance at
   the default 10 Hz). Issue target: >= 1 M IMU steps/s end to end.

    python benchmarks/ekf_speed.py [minutes] [repeats]

Each line is the best of `repeats` (default 3) runs: the machine is shared,
and the fastest run is the one least disturbed by the others. Set-up (the
scenario's chamber calibration) is included: it is part of a run.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _common import machine

import insloop

REPEATS = 3


def best_time(f) -> float:
    """The shortest wall time of REPEATS calls of f()."""
    best = float("inf")
    for _ in range(REPEATS):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def loop(name: str, minutes: float) -> None:
    sc = insloop.load_scenario(
        name,
        {
            "duration_s": 60.0 * minutes,
            "navigation": {"ekf": {"covariance_hz": 100.0}},
            "sensors": {"gnss": {"rate_hz": 5.0}},
        },
    )
    steps = int(60 * minutes * sc.resolved["rates"]["imu_hz"])
    res = insloop.run(sc)
    dt = best_time(lambda: insloop.run(sc))
    print(
        f"closed loop {name:<14} {minutes:4.1f} min, covariance 100 Hz: {dt:6.2f} s  {steps / dt / 1e3:7.1f} k steps/s  status {res.status}"
    )


def replay(minutes: float) -> None:
    spec = f"""
[start]
lat_deg = 55.0
lon_deg = 37.0
alt_m = 500.0
speed_m_s = 40.0
heading_deg = 10.0
[[segment]]
kind = "turn"
duration_s = {30.0 * minutes}
bank_deg = 20.0
[[segment]]
kind = "straight"
duration_s = {30.0 * minutes}
"""
    td = insloop.generate_trajectory(spec, rate_hz=100.0)
    tr = td.truth()
    idx = np.arange(20, tr["t_s"].size, 20)
    keys = ("t_s", "lat_deg", "lon_deg", "alt_m", "v_east_m_s", "v_north_m_s", "v_up_m_s")
    gnss = {k: np.asarray(tr[k])[idx] for k in keys}
    imu = td.imu("rates")
    n = imu["t_s"].size
    dt = best_time(lambda: insloop.replay(imu, td.init, gnss=gnss))
    print(
        f"aided replay {minutes:4.1f} min ({n} IMU rows, 5-Hz GNSS): {dt:6.2f} s  {n / dt / 1e3:7.1f} k steps/s"
    )


def main() -> None:
    global REPEATS
    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 5.0
    REPEATS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    print(machine())
    loop("gnss-outage", minutes)
    loop("tactical-gnss", minutes)
    replay(minutes)


if __name__ == "__main__":
    main()
