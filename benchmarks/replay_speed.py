"""End-to-end replay speed: Python API → Rust SINS → xarray result.

Targets (single core, 100 Hz log, linear in duration): ≥ 5 M steps/s with a
10 Hz output and ≥ 1 M steps/s with every step kept, for increments through
`increments` and rates through `seed`. This times ``insloop.replay`` on
in-memory arrays (file parsing excluded; it is reported separately for CSV)
for 10, 30 and 60 minutes of the built-in S-turn flight, and the share of
the core call (``_core.run_ins``: checks, stepping, result arrays) in it.

    python benchmarks/replay_speed.py [--quick]

``--quick`` times the 60-minute log only.
"""

from __future__ import annotations

import sys
import tempfile
import time

from _common import long_log, machine

import insloop
from insloop.trajectories import resolve


def best_of(f, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


class CoreTimer:
    """Times the calls of ``_core.run_ins`` made while it is installed."""

    def __init__(self) -> None:
        self.calls: list[float] = []
        self._orig = insloop._core.run_ins

    def __enter__(self) -> CoreTimer:
        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return self._orig(*args, **kwargs)
            finally:
                self.calls.append(time.perf_counter() - t)

        insloop._core.run_ins = timed
        return self

    def __exit__(self, *exc) -> None:
        insloop._core.run_ins = self._orig


def main() -> None:
    print(machine())
    data = insloop.generate_trajectory(resolve("s-turns"), 100.0)
    init = data.init
    durations = (60,) if "--quick" in sys.argv else (10, 30, 60)
    for kind, algorithm in (("increments", "increments"), ("rates", "seed")):
        for minutes in durations:
            n = minutes * 60 * 100
            cols = long_log(data, kind, n)
            for label, rate in (("10 Hz out", 10.0), ("all steps", None)):
                with CoreTimer() as core:
                    sec = best_of(
                        lambda c=cols, a=algorithm, r=rate: insloop.replay(
                            c, init, algorithm=a, output_rate_hz=r
                        )
                    )
                print(
                    f"{kind:>10} via {algorithm:<10} {minutes:>3} min, {label}: {sec * 1e3:7.1f} ms "
                    f"{n / sec / 1e6:6.2f} M steps/s (core call {min(core.calls) * 1e3:6.1f} ms)"
                )
    # File parsing cost, for reference.
    with tempfile.TemporaryDirectory() as d:
        files = data.write(d, "increments", "csv")
        sec = best_of(lambda: insloop.replay(files["imu"], files["init"]), repeat=1)
        print(f"CSV 30 min (read + check + replay): {sec:.2f} s")


if __name__ == "__main__":
    main()
