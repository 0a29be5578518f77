"""What the benchmark scripts share: the line that says what a figure was
measured on, and the long 100-Hz IMU logs the replay is timed on."""

from __future__ import annotations

import os
import platform

import numpy as np

import insloop


def machine(build: bool = True) -> str:
    """The CPU, its cores, Python and (`build`) how the installed core was
    compiled (build.rs)."""
    line = (
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    return f"{line}; build {insloop._core.__build__}" if build else line


def long_log(td, kind: str, n: int) -> dict[str, np.ndarray]:
    """`n` 100-Hz steps of the generated log `td` (``td.imu(kind)``) repeated
    end to end: increments at t = 0.01 … n·0.01 s; rates with their sample
    at t = 0 first (n + 1 samples, n steps)."""
    base = td.imu(kind)
    reps = -(-n // (base["t_s"].size - 1))
    cols = {k: np.tile(v[1:], reps)[:n] for k, v in base.items() if k != "t_s"}
    if kind == "rates":
        cols = {k: np.concatenate([[base[k][0]], v]) for k, v in cols.items()}
        cols["t_s"] = 0.01 * np.arange(n + 1)
    else:
        cols["t_s"] = 0.01 * np.arange(1, n + 1)
    return cols
