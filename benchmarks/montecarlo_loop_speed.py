"""Monte Carlo of the closed loop against the single flight, same process.

Every figure is a ratio to the single long flight measured here (so a loaded
machine scales both alike):

- the single 1 h `thesis-tc` flight (Rust loop, no xarray): steps per CPU-s;
- the fixed cost of one run (set-up, chamber calibration): a 1 s flight,
  as a fraction of a 10-minute flight;
- `insloop.monte_carlo` of N x D s flights on 1 thread (statistics and
  percentile histograms on, the defaults): steps per CPU-s, as a fraction of
  the single flight's;
- the same on 2 threads: wall-clock speed-up over 1 thread;
- the 1-thread Monte Carlo with one type calibration for every run;
- the 1000 x 1 h goal extrapolated from the 2-thread wall time;
- peak RSS of this process.

    python benchmarks/montecarlo_loop_speed.py [N_RUNS [DURATION_S]]

The 1000 x 1 h run itself (statistics and percentile histograms on, batches
of 64, all cores; a few minutes on 2 cores): wall and CPU time, the rate per
CPU-s against a single 1 h flight, and peak RSS (memory is bounded by the
batch, not the run count):

    /usr/bin/time -v python benchmarks/montecarlo_loop_speed.py --runs 1000 --duration 3600
"""

from __future__ import annotations

import os
import platform
import resource
import sys
import time

import insloop
from insloop import _core
from insloop.scenarios import path as scenario_path

HZ = 100.0


def cpu_and_wall(fn) -> tuple[float, float]:
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c0, time.perf_counter() - w0


def big(runs: int, dur: float, threads: int | None) -> None:
    """One Monte Carlo of `runs` x `dur` s, as a user would run it."""
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    text = (
        open(scenario_path("thesis-tc"))
        .read()
        .replace("duration_s = 1200.0", "duration_s = 3600.0")
    )
    cpu_long = cpu_and_wall(lambda: _core.scenario_run(text, "thesis-tc"))[0]
    single = 3600.0 * HZ / cpu_long
    done = [0]

    def tick(k: int) -> None:
        done[0] += k
        if done[0] % 50 < k:
            print(f"  {done[0]} runs, {time.perf_counter() - w0:.0f} s", flush=True)

    # The first xarray dataset of a process imports its array back-ends (~1 s).
    insloop.monte_carlo("thesis-tc", 1, config={"duration_s": 1.0}, threads=1)
    w0 = time.perf_counter()
    cpu, wall = cpu_and_wall(
        lambda: insloop.monte_carlo(
            "thesis-tc", runs, config={"duration_s": dur}, threads=threads, progress=tick
        )
    )
    steps = runs * dur * HZ
    print(f"single 1 h flight: {single / 1e6:.3f} M steps per CPU-s")
    print(
        f"monte_carlo {runs} x {dur:.0f} s: wall {wall / 60:.2f} min, CPU {cpu:.1f} s,"
        f" {steps / cpu / 1e6:.3f} M steps per CPU-s = {steps / cpu / single:.2f} x single flight,"
        f" {steps / wall / 1e6:.3f} M steps per wall-s"
    )
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS of this process: {rss_mb:.0f} MB")


def main() -> None:
    args = sys.argv[1:]
    if "--runs" in args or "--duration" in args:
        import argparse

        ap = argparse.ArgumentParser(description="one long Monte Carlo")
        ap.add_argument("--runs", type=int, default=1000)
        ap.add_argument("--duration", type=float, default=3600.0)
        ap.add_argument("--threads", type=int, default=None)
        a = ap.parse_args(args)
        big(a.runs, a.duration, a.threads)
        return
    # 32 thesis flights (20 min): enough work that the per-call Python part
    # (scenario, Dataset, CF attributes: ~0.1 s) does not hide the 2-thread scaling.
    n = int(args[0]) if args else 32
    dur = float(args[1]) if len(args) > 1 else 1200.0
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    text = open(scenario_path("thesis-tc")).read()

    def flight(seconds: float) -> str:
        return text.replace("duration_s = 1200.0", f"duration_s = {seconds}")

    long = flight(3600.0)
    cpu_long = min(cpu_and_wall(lambda: _core.scenario_run(long, "thesis-tc"))[0] for _ in range(2))
    single = 3600.0 * HZ / cpu_long
    print(f"single 1 h flight: {single / 1e6:.3f} M steps per CPU-s (the reference, 1.00)")

    tiny = flight(1.0)
    fixed = min(cpu_and_wall(lambda: _core.scenario_run(tiny, "thesis-tc"))[0] for _ in range(3))
    ten_min = 600.0 * HZ / single + fixed
    print(f"fixed cost per run: {fixed * 1e3:.1f} ms = {fixed / ten_min:.1%} of a 10-minute flight")

    steps = n * dur * HZ
    cfg = {"duration_s": dur}
    # The first xarray dataset of a process imports its array back-ends (~1 s).
    insloop.monte_carlo("thesis-tc", 1, config={"duration_s": 1.0}, threads=1)
    cpu1, wall1 = cpu_and_wall(
        lambda: insloop.monte_carlo("thesis-tc", n, config=cfg, threads=1, batch_size=n)
    )
    per_core = steps / cpu1
    print(
        f"monte_carlo {n} x {dur:.0f} s, 1 thread: {per_core / 1e6:.3f} M steps per CPU-s"
        f" = {per_core / single:.2f} x single flight (wall {wall1:.1f} s)"
    )
    cpu2, wall2 = cpu_and_wall(
        lambda: insloop.monte_carlo("thesis-tc", n, config=cfg, threads=2, batch_size=n)
    )
    print(
        f"monte_carlo {n} x {dur:.0f} s, 2 threads: wall {wall2:.1f} s, speed-up {wall1 / wall2:.2f} x"
        f" (CPU {cpu2:.1f} s)"
    )
    typed = dict(cfg, compensation={"calibration": "type"})
    cpu_t, _ = cpu_and_wall(
        lambda: insloop.monte_carlo("thesis-tc", n, config=typed, threads=1, batch_size=n)
    )
    print(
        f"  the same with compensation.calibration = 'type' (one chamber run, cached):"
        f" {steps / cpu_t / 1e6:.3f} M steps per CPU-s = {steps / cpu_t / single:.2f} x single flight"
    )
    goal = 1000 * 3600 * HZ / (steps / wall2)
    print(f"1000 x 1 h extrapolated from this 2-thread rate: {goal / 60:.1f} min (goal 3 min)")
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS of this process: {rss_mb:.0f} MB")


if __name__ == "__main__":
    main()
