"""The profile-guided build's scripts (scripts/build_pgo.py, pgo_train.py).

The build itself takes two compilations and is not run here; what can rot
unseen is tested: the training workload still runs on the public API, its
check record is reproducible (same scenario and seed, same bits: the
property the build's check relies on), and the check finds a changed bit.
"""

from __future__ import annotations

import importlib.util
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
