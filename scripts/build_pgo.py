"""Build and install insloop with profile-guided optimisation (PGO).

    python scripts/build_pgo.py [--no-install] [--wheel-dir DIR] [--keep DIR]
                                [--native] [--profdata PATH]

Run it in an environment where insloop is installed (``pip install .``): it
replaces that install's build and uses its dependencies. The same source and
cargo profile as ``pip install .`` (``dist``), built twice: once
instrumented, run on a training workload that is what users run
(scripts/pgo_train.py), then again with the counts it wrote. LLVM uses the
counts to choose code layout, inlining, unrolling and register allocation;
none of these changes floating-point results (Rust has no fast-math), so
every result stays the same. The script checks that bit for bit: a record of
short runs made with the instrumented build (the same source, no profile)
against the same runs with the final build; a build that differs is not
installed. The compiler flags go through CARGO_ENCODED_RUSTFLAGS, appended to
the user's RUSTFLAGS (as with any such variable, cargo then ignores
``rustflags`` from its config files).

It needs ``llvm-profdata`` of the LLVM that rustc uses: the ``llvm-tools``
component of rustup, which the script adds when rustup is there, or
``--profdata PATH``. It takes about two plain installs. The gain, and why it
is opt-in: docs/architecture.md, "Profile-guided build".
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXE = ".exe" if os.name == "nt" else ""


class BuildError(RuntimeError):
    pass


def run(cmd: list[str], env: dict[str, str] | None = None, what: str = "") -> None:
    print(f"build_pgo: {what or ' '.join(cmd)}", file=sys.stderr, flush=True)
    r = subprocess.run(cmd, env=env, cwd=ROOT)
    if r.returncode != 0:
        raise BuildError(f"{what or cmd[0]} failed (exit code {r.returncode}): {' '.join(cmd)}")


def rustc_info() -> tuple[str, str, str]:
    """(sysroot, host triple, LLVM version) of the rustc that builds ROOT
    (a rustup override there picks the toolchain, hence cwd=ROOT)."""
    rustc = os.environ.get("RUSTC", "rustc")
    try:
        sysroot = subprocess.run(
            [rustc, "--print", "sysroot"], capture_output=True, text=True, check=True, cwd=ROOT
        ).stdout.strip()
        vv = subprocess.run(
            [rustc, "-vV"], capture_output=True, text=True, check=True, cwd=ROOT
        ).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        raise BuildError(f"rustc is needed to build insloop ({exc})") from None
    fields = dict(ln.split(":", 1) for ln in vv.splitlines() if ":" in ln)
    return sysroot, fields.get("host", "").strip(), fields.get("LLVM version", "?").strip()


def llvm_profdata(given: str | None) -> Path:
    """The llvm-profdata of rustc's own LLVM (only it reads what rustc's
    instrumentation writes): `given`, or rustc's sysroot's, added with
    rustup when missing."""
    if given:
        exe = Path(given)
        if not exe.is_file():
            raise BuildError(f"--profdata {given}: no such file")
        return exe
    sysroot, host, llvm = rustc_info()
    exe = Path(sysroot) / "lib" / "rustlib" / host / "bin" / f"llvm-profdata{EXE}"
    if not exe.exists() and shutil.which("rustup"):
        run(["rustup", "component", "add", "llvm-tools"], what="rustup component add llvm-tools")
    if not exe.exists():
        raise BuildError(
            f"{exe} not found: PGO needs the llvm-profdata of rustc's own LLVM ({llvm}); "
            "add it with `rustup component add llvm-tools`, or give it with --profdata PATH"
        )
    return exe


def cargo_flags(extra: list[str]) -> dict[str, str]:
    """The environment with `extra` appended to the user's rustc flags, as
    CARGO_ENCODED_RUSTFLAGS (one flag per field: paths may hold spaces)."""
    env = dict(os.environ)
    encoded = env.pop("CARGO_ENCODED_RUSTFLAGS", None)
    user = encoded.split("\x1f") if encoded else env.get("RUSTFLAGS", "").split()
    env.pop("RUSTFLAGS", None)
    env["CARGO_ENCODED_RUSTFLAGS"] = "\x1f".join([f for f in user if f] + extra)
    return env


def build_wheel(out: Path, target: Path, flags: list[str], what: str) -> Path:
    shutil.rmtree(out, ignore_errors=True)  # one wheel in it, this build's
    env = cargo_flags(flags)
    env["CARGO_TARGET_DIR"] = str(target)
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)]
    run(cmd, env, what)
    wheels = sorted(out.glob("insloop-*.whl"))
    if len(wheels) != 1:
        raise BuildError(f"{what}: expected one wheel in {out}, found {len(wheels)}")
    return wheels[0]


def unpacked(wheel: Path, site: Path) -> Path:
    """`wheel`'s files in `site` (emptied first), importable from there."""
    shutil.rmtree(site, ignore_errors=True)
    with zipfile.ZipFile(wheel) as z:
        z.extractall(site)
    return site


def with_path(site: Path, extra: dict[str, str] | None = None) -> dict[str, str]:
    """The environment that imports insloop from `site` first."""
    rest = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), *rest]), **(extra or {}))


# Which core made a record, and how it was compiled (not compared: they
# tell the two builds apart).
CORE_KEYS = {"__core_file__", "__core_build__"}


def compare_records(reference: Path, candidate: Path) -> list[str]:
    """The entries whose bits differ between two pgo_train.py records
    (missing on either side counts as differing; CORE_KEYS are not compared)."""
    import numpy as np

    with np.load(reference) as a, np.load(candidate) as b:
        fa, fb = set(a.files) - CORE_KEYS, set(b.files) - CORE_KEYS
        diff = sorted(fa ^ fb)
        for k in sorted(fa & fb):
            if a[k].shape != b[k].shape or not np.array_equal(a[k], b[k]):
                diff.append(k)
    return diff


def check_ran(record: Path, site: Path, what: str, build: str) -> None:
    """The record was made by the build unpacked in `site` (not by another
    insloop found first on sys.path: the check would compare the wrong pair),
    and that core says it was compiled as `build` (the flags reached rustc)."""
    import numpy as np

    with np.load(record) as r:
        missing = CORE_KEYS - set(r.files)
        if missing:
            raise BuildError(f"{record}: no {', '.join(sorted(missing))}; pgo_train.py too old?")
        core, said = Path(str(r["__core_file__"])).resolve(), str(r["__core_build__"])
    if not core.is_relative_to(site.resolve()):
        raise BuildError(
            f"the {what} imported insloop's core from {core}, not from {site}: another insloop "
            "comes first on sys.path (a .pth file or PYTHONPATH?)"
        )
    if not said.startswith(build):
        raise BuildError(
            f"the {what}'s core says it is a '{said}' build, not '{build}': the compiler flags "
            "did not reach rustc (rustflags in a cargo config?)"
        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-install", action="store_true", help="build the wheel only")
    ap.add_argument(
        "--wheel-dir",
        default=str(ROOT / "target" / "pgo-wheels"),
        help="where the checked wheel is copied (default: target/pgo-wheels)",
    )
    ap.add_argument("--keep", metavar="DIR", help="work here and keep it (default: a temp dir)")
    ap.add_argument(
        "--native",
        action="store_true",
        help="also -Ctarget-cpu=native: the wheel then runs only on CPUs with this one's "
        "instruction set (its file name does not say so)",
    )
    ap.add_argument("--profdata", metavar="PATH", help="llvm-profdata of rustc's LLVM version")
    args = ap.parse_args(argv)
    try:
        importlib.metadata.distribution("insloop")
    except importlib.metadata.PackageNotFoundError:
        print(
            "build_pgo: error: insloop is not installed in this environment; run `pip install .` "
            "first (build_pgo replaces its build and uses its dependencies)",
            file=sys.stderr,
        )
        return 1
    cpu = ["-Ctarget-cpu=native"] if args.native else []
    work = Path(args.keep).resolve() if args.keep else Path(tempfile.mkdtemp(prefix="insloop-pgo-"))
    work.mkdir(parents=True, exist_ok=True)
    wheel_dir = Path(args.wheel_dir).resolve()
    keep_hint = "" if args.keep else " (rerun with --keep DIR to inspect the work files)"
    try:
        profdata = llvm_profdata(args.profdata)
        raw = work / "raw"
        shutil.rmtree(raw, ignore_errors=True)
        gen = build_wheel(
            work / "gen",
            work / "target-gen",
            [f"-Cprofile-generate={raw}", *cpu],
            "instrumented build",
        )
        site = unpacked(gen, work / "site-gen")
        train = [sys.executable, str(ROOT / "scripts" / "pgo_train.py")]
        reference = work / "reference.npz"
        # The profile's file name as -Cprofile-generate sets it, also over a
        # LLVM_PROFILE_FILE the user's environment may carry (coverage tools).
        profile_file = {"LLVM_PROFILE_FILE": str(raw / "default_%m_%p.profraw")}
        run([*train, "--record", str(reference)], with_path(site, profile_file), "training run")
        check_ran(reference, site, "training run", "instrumented")
        if not list(raw.glob("*.profraw")):
            raise BuildError(
                f"the training run wrote no profile into {raw}: the instrumented build was not "
                "instrumented (are the compiler flags overridden, e.g. by a cargo config?)"
            )
        merged = work / "merged.profdata"
        run([str(profdata), "merge", "-o", str(merged), str(raw)], what="llvm-profdata merge")
        # Named by content: cargo reuses a build whose flags are unchanged,
        # and a new profile under the old name would not be read (--keep).
        digest = hashlib.sha256(merged.read_bytes()).hexdigest()[:12]
        merged = merged.replace(work / f"merged-{digest}.profdata")
        final = build_wheel(
            work / "use", work / "target-use", [f"-Cprofile-use={merged}", *cpu], "optimised build"
        )
        site_use = unpacked(final, work / "site-use")
        candidate = work / "final.npz"
        run([*train, "--no-train", "--record", str(candidate)], with_path(site_use), "check run")
        check_ran(candidate, site_use, "check run", "profile-guided")
        diff = compare_records(reference, candidate)
        if diff:
            raise BuildError(
                f"the optimised build's results differ from the instrumented build's in {len(diff)} "
                f"of them, e.g. {', '.join(diff[:5])}; not installed"
            )
        print(
            f"build_pgo: {final.name}: results bit-identical to the instrumented build "
            "(the same source without a profile)",
            file=sys.stderr,
        )
        wheel_dir.mkdir(parents=True, exist_ok=True)
        wheel = Path(shutil.copy2(final, wheel_dir / final.name))
        print(f"build_pgo: wheel {wheel}", file=sys.stderr)
        if not args.no_install:
            pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall"]
            run([*pip, str(wheel)], what=f"pip install {wheel.name}")
    except BuildError as exc:
        print(f"build_pgo: error: {exc}{keep_hint}", file=sys.stderr)
        return 1
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
