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

    python benchmarks/montecarlo_loop_speed.py [N_RUNS [DURATION_S]] [--rounds K]

Each round measures every figure once, the Monte Carlo calls next to the
single flight they are divided by; the summary is the median and range over
the rounds (5 by default): on a shared host one round is worth little.

The 1000 x 1 h run itself (statistics and percentile histograms on, batches
of 64, all cores; a few minutes on 2 cores): wall and CPU time, the rate per
CPU-s against a single 1 h flight (the median of three flights before the
run and three after it, with the ratio's range over them), and peak RSS
(memory is bounded by the batch, not the run count):

    /usr/bin/time -v python benchmarks/montecarlo_loop_speed.py --runs 1000 --duration 3600
"""

from __future__ import annotations

import resource
import statistics
import sys
import time

from _common import machine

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
    print(machine())
    text = (
        open(scenario_path("thesis-tc"))
        .read()
        .replace("duration_s = 1200.0", "duration_s = 3600.0")
    )

    def reference() -> list[float]:
        # The single 1 h flight, steps per CPU-s, three times: on a host whose
        # speed drifts, once before the long run is not a reference.
        return [
            3600.0 * HZ / cpu_and_wall(lambda: _core.scenario_run(text, "thesis-tc"))[0]
            for _ in range(3)
        ]

    before = reference()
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
    after = reference()
    steps = runs * dur * HZ
    both = before + after
    single = statistics.median(both)
    print(
        f"single 1 h flight: {single / 1e6:.3f} M steps per CPU-s, median of 3 before and 3 after"
        f" [{min(both) / 1e6:.3f} .. {max(both) / 1e6:.3f}]; before {statistics.median(before) / 1e6:.3f},"
        f" after {statistics.median(after) / 1e6:.3f}"
    )
    rate = steps / cpu
    print(
        f"monte_carlo {runs} x {dur:.0f} s: wall {wall / 60:.2f} min, CPU {cpu:.1f} s,"
        f" {rate / 1e6:.3f} M steps per CPU-s = {rate / single:.2f} x single flight"
        f" [{rate / max(both):.2f} .. {rate / min(both):.2f}],"
        f" {steps / wall / 1e6:.3f} M steps per wall-s"
    )
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS of this process: {rss_mb:.0f} MB")


def one_round(text: str, n: int, dur: float) -> dict[str, float]:
    """Every figure once, each Monte Carlo next to the single flight it is
    divided by (a loaded host then scales numerator and denominator alike)."""

    def flight(seconds: float) -> str:
        return text.replace("duration_s = 1200.0", f"duration_s = {seconds}")

    long, tiny = flight(3600.0), flight(1.0)
    cpu_long = min(cpu_and_wall(lambda: _core.scenario_run(long, "thesis-tc"))[0] for _ in range(2))
    single = 3600.0 * HZ / cpu_long
    fixed = min(cpu_and_wall(lambda: _core.scenario_run(tiny, "thesis-tc"))[0] for _ in range(3))
    ten_min = 600.0 * HZ / single + fixed
    steps = n * dur * HZ
    cfg = {"duration_s": dur}
    cpu1, wall1 = cpu_and_wall(
        lambda: insloop.monte_carlo("thesis-tc", n, config=cfg, threads=1, batch_size=n)
    )
    cpu2, wall2 = cpu_and_wall(
        lambda: insloop.monte_carlo("thesis-tc", n, config=cfg, threads=2, batch_size=n)
    )
    typed = dict(cfg, compensation={"calibration": "type"})
    cpu_t, _ = cpu_and_wall(
        lambda: insloop.monte_carlo("thesis-tc", n, config=typed, threads=1, batch_size=n)
    )
    return {
        "single": single / 1e6,
        "fixed_ms": fixed * 1e3,
        "fixed_share": fixed / ten_min,
        "mc1": steps / cpu1 / 1e6,
        "ratio1": steps / cpu1 / single,
        "speedup2": wall1 / wall2,
        "cpu2_over_cpu1": cpu2 / cpu1,
        # Share of the two cores' wall time spent computing: what the serial
        # parts and the batch's tail leave idle (the rest of the gap to 2 x
        # is the per-core cost of two busy cores, cpu2_over_cpu1).
        "busy2": cpu2 / (2 * wall2),
        "ratio_type": steps / cpu_t / single,
        "goal_min": 1000 * 3600 * HZ / (steps / wall2) / 60,
    }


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
    import argparse

    ap = argparse.ArgumentParser(description="Monte Carlo against the single flight")
    # 32 thesis flights (20 min): enough work that the per-call Python part
    # (scenario, Dataset, CF attributes) does not hide the 2-thread scaling.
    ap.add_argument("n_runs", nargs="?", type=int, default=32)
    ap.add_argument("duration_s", nargs="?", type=float, default=1200.0)
    # On a shared host one round's ratios move by ±15 % from minute to
    # minute; the median of several rounds is the figure to quote.
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(args)
    if a.rounds < 1 or a.n_runs < 1 or a.duration_s <= 0:
        ap.error("--rounds and N_RUNS must be at least 1, DURATION_S positive")
    n, dur = a.n_runs, a.duration_s
    print(machine())
    text = open(scenario_path("thesis-tc")).read()
    # The first xarray dataset of a process imports its array back-ends (~1 s).
    insloop.monte_carlo("thesis-tc", 1, config={"duration_s": 1.0}, threads=1)
    rounds = []
    for r in range(a.rounds):
        f = one_round(text, n, dur)
        rounds.append(f)
        print(
            f"round {r + 1}: single 1 h {f['single']:.3f} M steps per CPU-s;"
            f" fixed {f['fixed_ms']:.1f} ms ({f['fixed_share']:.1%} of 10 min);"
            f" {n} x {dur:.0f} s on 1 thread {f['mc1']:.3f} M = {f['ratio1']:.2f} x single;"
            f" 2 threads {f['speedup2']:.2f} x (CPU {f['cpu2_over_cpu1']:.2f} x, busy {f['busy2']:.0%});"
            f" type calibration {f['ratio_type']:.2f} x",
            flush=True,
        )

    def spread(key: str, fmt: str) -> str:
        v = sorted(x[key] for x in rounds)
        return f"{format(statistics.median(v), fmt)} [{format(v[0], fmt)} .. {format(v[-1], fmt)}]"

    print(f"median [min .. max] over {len(rounds)} rounds:")
    print(f"  single 1 h flight: {spread('single', '.3f')} M steps per CPU-s (the reference, 1.00)")
    print(
        f"  fixed cost per run: {spread('fixed_ms', '.1f')} ms = {spread('fixed_share', '.1%')} of a 10-minute flight"
    )
    print(
        f"  monte_carlo {n} x {dur:.0f} s, 1 thread: {spread('ratio1', '.2f')} x single flight per CPU-s"
    )
    print(
        f"  monte_carlo {n} x {dur:.0f} s, 2 threads: speed-up {spread('speedup2', '.2f')} x"
        f" ≈ 2 x busy share of the two cores {spread('busy2', '.0%')}"
        f" / CPU {spread('cpu2_over_cpu1', '.2f')} x that of 1 thread"
    )
    print(
        f"  with compensation.calibration = 'type' (one chamber run, cached): {spread('ratio_type', '.2f')} x single flight"
    )
    print(
        f"  1000 x 1 h extrapolated from the 2-thread rate: {spread('goal_min', '.1f')} min (goal 3 min)"
    )
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS of this process: {rss_mb:.0f} MB")


if __name__ == "__main__":
    main()
