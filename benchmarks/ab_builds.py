"""Two builds of the Rust core against each other, in one process.

    python benchmarks/ab_builds.py A_CORE B_CORE [--rounds N] [--only NAME,...]

A_CORE, B_CORE: a built ``insloop/_core*.so`` each, or a directory that holds
one (a site-packages, an unpacked wheel, a ``target/dist`` folder's wheel
contents). Both are loaded into this process and every workload calls them
alternately (A B, then B A), so a host whose speed moves from one second
to the next slows both alike; each line gives the CPU time's minimum per
build and the median [range] of A/B over the rounds (> 1: B is faster).
Written for the profile-guided build (scripts/build_pgo.py, plain install
as A), useful for any change that keeps the Python side the same.

Workloads: the closed loop (``thesis-tc``, 1 h, moderate turbulence, the
`closed_loop_speed.py` flight, through ``insloop.run``), the Monte Carlo (16 x 20 min, 1 and 2
threads), replay of a 1-h 100 Hz log (increments and the seed's rates
algorithm, 10 Hz output; increments with every step) and the EKF in the loop
(tactical-gnss and gnss-outage, 5 min, covariance at 100 Hz).
"""

from __future__ import annotations

import argparse
import importlib.machinery
import importlib.util
import statistics
import sys
import time
import types
from pathlib import Path

from _common import long_log, machine

import insloop
from insloop.trajectories import resolve


def find_core(p: str) -> Path:
    """The one extension module `_core` at `p` (a file, or in `p` or `p`/insloop)."""
    path = Path(p)
    if path.is_file():
        return path.resolve()
    found = [
        f
        for d in (path, path / "insloop")
        for suffix in importlib.machinery.EXTENSION_SUFFIXES
        for f in d.glob(f"_core{suffix}")
    ]
    if len(found) != 1:
        what = "no" if not found else f"{len(found)} ({', '.join(map(str, found))}), not one"
        sys.exit(f"ab_builds: {what} _core extension in {path} (nor in {path / 'insloop'})")
    return found[0].resolve()


def load(pkg: str, so: Path):
    """`so` as the module `pkg._core` (its init function is PyInit__core)."""
    sys.modules[pkg] = types.ModuleType(pkg)
    loader = importlib.machinery.ExtensionFileLoader(f"{pkg}._core", str(so))
    spec = importlib.util.spec_from_file_location(f"{pkg}._core", so, loader=loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def cpu(f) -> float:
    c = time.process_time()
    f()
    return time.process_time() - c


def workloads() -> dict[str, object]:
    loop = insloop.load_scenario(
        "thesis-tc",
        {"duration_s": 3600.0, "flight": {"turbulence": {"severity": "moderate"}}},
    )
    td = insloop.generate_trajectory(resolve("s-turns"), 100.0)
    n = 360_000
    inc, rat = long_log(td, "increments", n), long_log(td, "rates", n)
    ekf = {"navigation": {"ekf": {"covariance_hz": 100.0}}, "sensors": {"gnss": {"rate_hz": 5.0}}}
    tactical = insloop.load_scenario("tactical-gnss", {"duration_s": 300.0, **ekf})
    outage = insloop.load_scenario("gnss-outage", {"duration_s": 300.0, **ekf})

    def mc(threads: int):
        return lambda: insloop.monte_carlo(
            "thesis-tc", 16, config={"duration_s": 1200.0}, threads=threads, batch_size=16
        )

    return {
        "loop": lambda: insloop.run(loop),
        "mc1": mc(1),
        "mc2": mc(2),
        "replay_inc_10hz": lambda: insloop.replay(inc, td.init, output_rate_hz=10.0),
        "replay_inc_all": lambda: insloop.replay(inc, td.init),
        "replay_seed_10hz": lambda: insloop.replay(
            rat, td.init, algorithm="seed", output_rate_hz=10.0
        ),
        "ekf_tactical": lambda: insloop.run(tactical),
        "ekf_outage": lambda: insloop.run(outage),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--only", default="", help="comma-separated workload names")
    args = ap.parse_args()
    if args.rounds < 1:
        sys.exit("ab_builds: --rounds must be >= 1")
    a, b = find_core(args.a), find_core(args.b)
    if a == b:
        sys.exit(f"ab_builds: A and B are the same file ({a})")
    cores = {"A": load("_ab_a", a), "B": load("_ab_b", b)}
    # Every insloop module that calls the core, switched between the builds.
    users = [m for n, m in sys.modules.items() if n.startswith("insloop") and hasattr(m, "_core")]

    def use(k: str) -> None:
        for m in users:
            m._core = cores[k]

    work = workloads()
    only = [w for w in args.only.split(",") if w]
    unknown = sorted(set(only) - set(work))
    if unknown:
        sys.exit(f"ab_builds: unknown workload(s) {', '.join(unknown)}; known: {', '.join(work)}")
    print(machine(build=False))  # the builds compared are A and B
    for k, path in (("A", a), ("B", b)):
        print(f"{k} = {path}: build {getattr(cores[k], '__build__', '? (older than __build__)')}")
    for name, f in work.items():
        if only and name not in only:
            continue
        for k in cores:  # warm-up (imports, first allocations)
            use(k)
            f()
        times: dict[str, list[float]] = {"A": [], "B": []}
        for r in range(args.rounds):
            for k in ("A", "B") if r % 2 == 0 else ("B", "A"):
                use(k)
                times[k].append(cpu(f))
        ratios = [a / b for a, b in zip(times["A"], times["B"], strict=True)]
        print(
            f"{name:18} CPU min A {min(times['A']):.3f} s, B {min(times['B']):.3f} s;"
            f" A/B median {statistics.median(ratios):.3f} [{min(ratios):.3f} .. {max(ratios):.3f}]",
            flush=True,
        )


if __name__ == "__main__":
    main()
