"""Closed-loop speed, end to end through the Python API.

The full loop — 6-DOF aircraft with Dryden turbulence and wind, the thesis IMU
with all its errors, the thermal model, compensation, the SINS and the
autopilot — at 100 Hz on one core, for 10, 30 and 60 minutes of flight. The
target: ≥ 500 000 steps/s, one hour in ≤ 1 s wall time including Python,
cost linear in duration, memory set by the output rate.

    python benchmarks/closed_loop_speed.py
"""

from __future__ import annotations

import time

from _common import machine

import insloop


def main() -> None:
    print(machine())
    base = insloop.load_scenario("thesis-tc")
    for minutes in (10, 30, 60):
        sc = base.with_overrides(
            {"duration_s": 60.0 * minutes, "flight": {"turbulence": {"severity": "moderate"}}}
        )
        steps = int(60 * minutes * sc.resolved["rates"]["imu_hz"])
        best = cpu = float("inf")
        for _ in range(3):
            t, c = time.perf_counter(), time.process_time()
            res = insloop.run(sc)
            best = min(best, time.perf_counter() - t)
            cpu = min(cpu, time.process_time() - c)
        mb = res.dataset.nbytes / 1e6
        # CPU time as well as wall time: on a shared machine the wall time
        # includes other processes' turns; the per-core goal is per CPU-s.
        print(
            f"{minutes:>3} min: {best:6.3f} s  {steps / best / 1e6:5.2f} M steps/s  "
            f"({steps / cpu / 1e6:5.2f} M steps per CPU-s)  "
            f"status {res.status}  output {res.dataset.sizes['t_s']} rows ({mb:.1f} MB)"
        )


if __name__ == "__main__":
    main()
