"""The profile-guided build's scripts (scripts/build_pgo.py, pgo_train.py).

The build itself takes two compilations and is not run here; what can rot
unseen is tested: the training workload still runs on the public API, its
check record is reproducible (same scenario and seed, same bits: the
property the build's check relies on), and the check finds a changed bit.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import numpy as np

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"_pgo_{name}", SCRIPTS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_training_workload_runs_and_its_record_is_reproducible(tmp_path):
    train = _load("pgo_train")
    build = _load("build_pgo")
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    assert train.main(["--quick", "--record", str(a)]) == 0
    assert train.main(["--no-train", "--record", str(b)]) == 0
    rec = np.load(a)
    # Every path the build is checked on left variables in the record.
    for prefix in ("run/", "ekf/", "mc/", "replay/"):
        assert any(k.startswith(prefix) for k in rec.files), prefix
    assert "run/err_up_m" in rec.files and rec["run/err_up_m"].dtype == np.uint64
    assert build.compare_records(a, b) == []


def test_check_finds_one_changed_bit_and_a_missing_variable(tmp_path):
    build = _load("build_pgo")
    x = np.linspace(0.0, 1.0, 50).view(np.uint64)
    ref, one_bit, fewer = tmp_path / "r.npz", tmp_path / "o.npz", tmp_path / "f.npz"
    np.savez(ref, **{"run/a": x, "run/b": x})
    y = x.copy()
    y[17] ^= np.uint64(1)  # the last bit of one value: one ulp
    np.savez(one_bit, **{"run/a": x, "run/b": y})
    np.savez(fewer, **{"run/a": x})
    assert build.compare_records(ref, ref) == []
    assert build.compare_records(ref, one_bit) == ["run/b"]
    assert build.compare_records(ref, fewer) == ["run/b"]


class FakeBuild:
    """build_pgo.main with the compiler, pip and llvm-profdata replaced:
    wheels are zips holding a stand-in core, the training and check runs
    write records as pgo_train.py would, naming the core found first on
    their PYTHONPATH (or `core_from`, to play another insloop's) and the
    build it says it is (or "plain": flags that did not reach rustc)."""

    def __init__(
        self, monkeypatch, tmp_path, check_differs=False, core_from=None, plain_build=False
    ):
        self.build = _load("build_pgo")
        self.calls: list[tuple[list[str], dict | None]] = []
        self.check_differs, self.core_from = check_differs, core_from
        self.plain_build = plain_build
        monkeypatch.setattr(self.build, "llvm_profdata", lambda given: Path("llvm-profdata"))
        monkeypatch.setattr(self.build, "build_wheel", self.build_wheel)
        monkeypatch.setattr(self.build, "run", self.run)
        monkeypatch.chdir(tmp_path)

    def build_wheel(self, out, target, flags, what):
        import zipfile

        out.mkdir(parents=True, exist_ok=True)
        wheel = out / "insloop-0.1.0-cp311-abi3-linux_x86_64.whl"
        with zipfile.ZipFile(wheel, "w") as z:
            z.writestr("insloop/_core.abi3.so", " ".join(flags))
        return wheel

    def run(self, cmd, env=None, what=""):
        self.calls.append((cmd, env))
        if "--record" in cmd:
            site = Path(env["PYTHONPATH"].split(os.pathsep)[0])
            core = (self.core_from or site) / "insloop" / "_core.abi3.so"
            x = np.linspace(0.0, 1.0, 8)
            if self.check_differs and "--no-train" in cmd:
                x[3] = np.nextafter(x[3], 2.0)
            build = "profile-guided" if "--no-train" in cmd else "instrumented"
            if self.plain_build:
                build = "plain"
            rec = {
                "__core_file__": np.array(str(core)),
                "__core_build__": np.array(f"{build} (cargo release, opt-level 3)"),
                "run/x": x.view(np.uint64),
            }
            np.savez(cmd[cmd.index("--record") + 1], **rec)
            if "--no-train" not in cmd:  # the instrumented build's profile
                raw = Path(env["LLVM_PROFILE_FILE"]).parent
                raw.mkdir(parents=True, exist_ok=True)
                (raw / "default_1_2.profraw").write_bytes(b"counts")
        if "merge" in cmd:
            Path(cmd[cmd.index("-o") + 1]).write_bytes(b"merged")

    def pythonpath(self, flag: str) -> str:
        """The first PYTHONPATH entry of the run with `flag` in its command."""
        env = next(e for c, e in self.calls if "--record" in c and (flag in c) == (flag != ""))
        return env["PYTHONPATH"].split(os.pathsep)[0]

    def installed(self) -> list[list[str]]:
        return [c for c, _ in self.calls if "install" in c]


def test_build_checks_the_final_build_and_installs_the_checked_wheel(monkeypatch, tmp_path):
    fake = FakeBuild(monkeypatch, tmp_path)
    # Relative paths are the caller's, not the script's folder's.
    assert fake.build.main(["--keep", "work", "--wheel-dir", "wheels"]) == 0
    assert fake.pythonpath("--no-train").endswith("site-use")
    training = next(e for c, e in fake.calls if "--record" in c and "--no-train" not in c)
    assert training["PYTHONPATH"].split(os.pathsep)[0] == str(tmp_path / "work" / "site-gen")
    wheel = tmp_path / "wheels" / "insloop-0.1.0-cp311-abi3-linux_x86_64.whl"
    assert wheel.is_file()
    assert [c[-1] for c in fake.installed()] == [str(wheel)]
    # The profile is named by its content (a new profile, a new flag: cargo rebuilds).
    assert len(list((tmp_path / "work").glob("merged-*.profdata"))) == 1


def test_build_refuses_a_final_build_with_other_bits(monkeypatch, tmp_path, capsys):
    fake = FakeBuild(monkeypatch, tmp_path, check_differs=True)
    assert fake.build.main(["--wheel-dir", "wheels"]) == 1
    assert fake.installed() == []
    assert not (tmp_path / "wheels").exists()
    assert "differ from the instrumented build's" in capsys.readouterr().err


def test_build_refuses_a_check_run_that_imported_another_insloop(monkeypatch, tmp_path, capsys):
    fake = FakeBuild(monkeypatch, tmp_path, core_from=tmp_path / "elsewhere")
    assert fake.build.main(["--wheel-dir", "wheels"]) == 1
    assert fake.installed() == []
    assert "comes first on sys.path" in capsys.readouterr().err


def test_build_refuses_cores_the_profile_flags_did_not_reach(monkeypatch, tmp_path, capsys):
    fake = FakeBuild(monkeypatch, tmp_path, plain_build=True)
    assert fake.build.main(["--wheel-dir", "wheels"]) == 1
    assert fake.installed() == []
    assert "the compiler flags did not reach rustc" in capsys.readouterr().err


def test_the_installed_core_says_how_it_was_compiled():
    """build.rs's description, as the benchmarks print it: one of the three
    kinds, then cargo's profile and opt-level."""
    import re

    import insloop

    assert re.fullmatch(
        r"(plain|instrumented|profile-guided)(, target-cpu=native)? "
        r"\(cargo \w+, opt-level \w+\)",
        insloop._core.__build__,
    ), insloop._core.__build__
