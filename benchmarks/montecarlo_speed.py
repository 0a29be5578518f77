"""Monte Carlo throughput: runs/s for 1 and 2 threads, and the cost of the
streaming statistics per run (moments + percentile histograms) relative to a
run.

The per-run function is the stationary SINS with an accelerometer turn-on
bias (run kind ``stationary_bias``) at 100 Hz for 10 min with 1 s output
(600 output times x 16 channels, 10 of them with percentile histograms).

    python benchmarks/montecarlo_speed.py
"""

from __future__ import annotations

import time

from _common import machine

import insloop
from insloop import _core

CFG = {"imu_rate_hz": 100.0, "duration_s": 600.0, "output_interval_s": 1.0}


def timed(fn, reps: int = 3) -> float:
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    print(machine())
    n = 32
    for threads in (1, 2):
        t = timed(
            lambda th=threads: insloop.monte_carlo(
                "stationary_bias", n, config=CFG, threads=th, batch_size=n
            )
        )
        print(f"threads={threads}: {n / t:8.1f} runs/s  ({t:.2f} s for {n} runs of 60 000 steps)")
    # Statistics cost: the same runs with a coarse output (10 times) vs 600 times.
    coarse = dict(CFG, output_interval_s=60.0)
    t_fine = timed(lambda: _core.mc_run_batch("stationary_bias", CFG, 0, 0, n, 1, 256, False, None))
    t_coarse = timed(
        lambda: _core.mc_run_batch("stationary_bias", coarse, 0, 0, n, 1, 256, False, None)
    )
    per_run_stats = (t_fine - t_coarse) / n
    print(
        f"statistics of 600 x 16 values: {per_run_stats * 1e3:.3f} ms per run ({100 * (t_fine - t_coarse) / t_fine:.1f} % of the batch)"
    )
    data, _ = _core.mc_run_batch("stationary_bias", CFG, 0, 0, n, 1, 256, False, None)
    print(f"serialised batch of {n} runs: {len(data) / 1e6:.2f} MB")

    def merge() -> None:
        acc = _core.McAccumulator(n)
        acc.add(data)
        acc.finish([50.0, 95.0])

    print(f"merge + finish of one batch: {timed(merge) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
