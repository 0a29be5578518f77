"""End-to-end replay speed: Python API → Rust SINS → xarray result.

The target is ≥ 3 M steps/s single core for 100 Hz increments through
`increments` and rates through `seed`, linear in duration. This times
``insloop.replay`` on in-memory arrays (file parsing excluded; it is reported
separately for CSV) for 10, 30 and 60 minutes of the built-in S-turn flight.

    python benchmarks/replay_speed.py
"""

from __future__ import annotations

import os
import platform
import tempfile
import time

import numpy as np

import insloop
from insloop.trajectories import resolve


def tile(cols: dict[str, np.ndarray], n: int, dt: float, t0: float) -> dict[str, np.ndarray]:
    reps = -(-n // (cols["t_s"].size - 1))
    out = {k: np.tile(v[1:], reps)[:n] for k, v in cols.items() if k != "t_s"}
    out["t_s"] = t0 + dt * np.arange(1, n + 1)
    return out


def best_of(f, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    data = insloop.generate_trajectory(resolve("s-turns"), 100.0)
    init = data.init
    for kind, algorithm in (("increments", "increments"), ("rates", "seed")):
        base = data.imu(kind)
        for minutes in (10, 30, 60):
            n = minutes * 60 * 100
            cols = tile(base, n, 0.01, 0.0 if kind == "increments" else -0.01)
            if kind == "rates":
                cols = {k: np.concatenate([[base[k][0]], v]) for k, v in cols.items()}
                cols["t_s"] = 0.01 * np.arange(n + 1)
            sec = best_of(
                lambda c=cols, a=algorithm: insloop.replay(c, init, algorithm=a, output_rate_hz=10)
            )
            print(
                f"{kind:>10} via {algorithm:<10} {minutes:>3} min: {sec * 1e3:8.1f} ms  {n / sec / 1e6:6.2f} M steps/s"
            )
    # File parsing cost, for reference.
    with tempfile.TemporaryDirectory() as d:
        files = data.write(d, "increments", "csv")
        sec = best_of(lambda: insloop.replay(files["imu"], files["init"]), repeat=1)
        print(f"CSV 30 min (read + check + replay): {sec:.2f} s")


if __name__ == "__main__":
    main()
