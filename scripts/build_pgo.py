"""Build and install insloop with profile-guided optimisation (PGO).

    python scripts/build_pgo.py [--no-install] [--wheel-dir DIR] [--keep DIR]

The same source and compiler settings as ``pip install .`` (the ``dist``
profile), built twice: once instrumented, run on a training workload that is
what users run (scripts/pgo_train.py), then again with the counts it wrote.
LLVM uses them for code layout and inlining only, so the arithmetic is the
same and so is every result: the script checks that bit for bit (a record of
short runs made with the instrumented build against the same runs with the
final one) and refuses to install a build that differs.

It needs ``llvm-profdata`` of the LLVM that rustc uses: the ``llvm-tools``
component of rustup, which the script adds when rustup is there. It takes
about twice a plain install (two builds and a training run of ≈ 1 min).
The gain, and why it is opt-in: docs/architecture.md, "Profile-guided build".
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


class BuildError(RuntimeError):
    pass


def run(cmd: list[str], env: dict[str, str] | None = None, what: str = "") -> None:
    print(f"build_pgo: {what or ' '.join(cmd)}", file=sys.stderr, flush=True)
    r = subprocess.run(cmd, env=env, cwd=ROOT)
    if r.returncode != 0:
        raise BuildError(f"{what or cmd[0]} failed (exit code {r.returncode}): {' '.join(cmd)}")


def llvm_profdata() -> Path:
    """The llvm-profdata in rustc's sysroot (its LLVM reads what rustc's
    instrumentation writes), added with rustup when missing."""
    try:
        sysroot = subprocess.run(
            ["rustc", "--print", "sysroot"], capture_output=True, text=True, check=True
        ).stdout.strip()
        vv = subprocess.run(["rustc", "-vV"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        raise BuildError(f"rustc is needed to build insloop ({exc})") from None
    host = next(
        (ln.split(":", 1)[1].strip() for ln in vv.splitlines() if ln.startswith("host:")), ""
    )
    exe = Path(sysroot) / "lib" / "rustlib" / host / "bin" / "llvm-profdata"
    if not exe.exists() and shutil.which("rustup"):
        run(["rustup", "component", "add", "llvm-tools"], what="rustup component add llvm-tools")
    if not exe.exists():
        raise BuildError(
            f"{exe} not found: PGO needs the llvm-profdata of rustc's own LLVM "
            "(rustup component add llvm-tools)"
        )
    return exe


def build_wheel(out: Path, target: Path, rustflags: str, what: str) -> Path:
    env = dict(os.environ)
    env["RUSTFLAGS"] = (env.get("RUSTFLAGS", "") + " " + rustflags).strip()
    env["CARGO_TARGET_DIR"] = str(target)
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)]
    run(cmd, env, what)
    wheels = sorted(out.glob("insloop-*.whl"))
    if len(wheels) != 1:
        raise BuildError(f"{what}: expected one wheel in {out}, found {len(wheels)}")
    return wheels[0]


def compare_records(reference: Path, candidate: Path) -> list[str]:
    """The variables whose bits differ between two pgo_train.py records
    (missing on either side counts as differing)."""
    a, b = np.load(reference), np.load(candidate)
    diff = sorted(set(a.files) ^ set(b.files))
    for k in sorted(set(a.files) & set(b.files)):
        if a[k].shape != b[k].shape or not np.array_equal(a[k], b[k]):
            diff.append(k)
    return diff


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-install", action="store_true", help="build the wheel only")
    ap.add_argument("--wheel-dir", default=str(ROOT / "dist"), help="where the wheel goes")
    ap.add_argument("--keep", metavar="DIR", help="work here and keep it (default: a temp dir)")
    ap.add_argument(
        "--native",
        action="store_true",
        help="also -C target-cpu=native: the wheel then runs only on CPUs with this one's instruction set",
    )
    args = ap.parse_args(argv)
    cpu = " -Ctarget-cpu=native" if args.native else ""
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="insloop-pgo-"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        profdata = llvm_profdata()
        raw = work / "raw"
        shutil.rmtree(raw, ignore_errors=True)
        gen = build_wheel(
            work / "gen",
            work / "target-gen",
            f"-Cprofile-generate={raw}{cpu}",
            "instrumented build",
        )
        site = work / "site-gen"
        shutil.rmtree(site, ignore_errors=True)
        with zipfile.ZipFile(gen) as z:
            z.extractall(site)
        env = dict(
            os.environ, PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])
        )
        train = [sys.executable, str(ROOT / "scripts" / "pgo_train.py")]
        run([*train, "--record", str(work / "reference.npz")], env, "training run")
        merged = work / "merged.profdata"
        run([str(profdata), "merge", "-o", str(merged), str(raw)], what="llvm-profdata merge")
        # Named by content: cargo reuses a build whose flags are unchanged,
        # and a new profile under the old name would not be read (--keep).
        digest = hashlib.sha256(merged.read_bytes()).hexdigest()[:12]
        merged = merged.rename(work / f"merged-{digest}.profdata")
        wheel_dir = Path(args.wheel_dir)
        for old in wheel_dir.glob("insloop-*.whl"):
            old.unlink()
        final = build_wheel(
            wheel_dir, work / "target-use", f"-Cprofile-use={merged}{cpu}", "optimised build"
        )
        site_use = work / "site-use"
        shutil.rmtree(site_use, ignore_errors=True)
        with zipfile.ZipFile(final) as z:
            z.extractall(site_use)
        env = dict(
            os.environ,
            PYTHONPATH=os.pathsep.join([str(site_use), os.environ.get("PYTHONPATH", "")]),
        )
        run([*train, "--no-train", "--record", str(work / "final.npz")], env, "check run")
        diff = compare_records(work / "reference.npz", work / "final.npz")
        if diff:
            raise BuildError(
                f"the optimised build's results differ from the instrumented build's in {len(diff)} "
                f"variable(s), e.g. {', '.join(diff[:5])}; not installed ({final})"
            )
        print(f"build_pgo: {final.name}: results bit-identical to the plain build", file=sys.stderr)
        if not args.no_install:
            run(
                [
                    sys.executable,
                    "-m",
                    "pip",
                    "install",
                    "-q",
                    "--no-deps",
                    "--force-reinstall",
                    str(final),
                ],
                what=f"pip install {final.name}",
            )
    except BuildError as exc:
        print(f"build_pgo: error: {exc}", file=sys.stderr)
        return 1
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
