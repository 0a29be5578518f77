"""The command line: exit codes, one-line errors, the files it writes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import insloop

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def cli(*args, cwd=None):
    # The script of the interpreter running the tests (not whichever
    # `insloop` is first on PATH).
    exe = Path(sys.executable).with_name("insloop")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "insloop.cli"]
    return subprocess.run([*cmd, *map(str, args)], capture_output=True, text=True, cwd=cwd)


def test_replay_example_matches_its_truth(tmp_path):
    out = tmp_path / "ex.nc"
    r = cli(
        "replay",
        EXAMPLES / "imu.csv",
        "--init",
        EXAMPLES / "init.toml",
        "--truth",
        EXAMPLES / "truth.csv",
        "-o",
        out,
    )
    assert r.returncode == 0, r.stderr
    res = insloop.load_result(out)
    # 4 s of ideal increments: the SINS stays within a millimetre of its truth.
    assert res.summary()["err_horizontal_m_max"] < 1e-3


def test_errors_are_one_line_with_exit_2(tmp_path):
    bad = tmp_path / "imu.csv"
    bad.write_text("t_s,gyro_x_rad_s\n0,1\n")
    for args in (
        ("replay", bad, "--init", EXAMPLES / "init.toml", "-o", tmp_path / "o.nc"),
        (
            "replay",
            tmp_path / "missing.csv",
            "--init",
            EXAMPLES / "init.toml",
            "-o",
            tmp_path / "o.nc",
        ),
        ("run", "no-such-trajectory"),
    ):
        r = cli(*args, cwd=tmp_path)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert "Traceback" not in r.stderr
        assert r.stderr.startswith("insloop: error:") and r.stderr.count("\n") == 1, r.stderr


def test_trajectory_then_replay(tmp_path):
    r = cli(
        "trajectory",
        EXAMPLES / "trajectory.toml",
        "-o",
        tmp_path,
        "--kind",
        "rates",
        "--format",
        "parquet",
    )
    assert r.returncode == 0, r.stderr
    r = cli(
        "replay",
        tmp_path / "imu.parquet",
        "--init",
        tmp_path / "init.toml",
        "--truth",
        tmp_path / "truth.parquet",
        "--algorithm",
        "seed",
        "-o",
        tmp_path / "o.nc",
    )
    assert r.returncode == 0, r.stderr
    assert insloop.load_result(tmp_path / "o.nc").summary()["err_horizontal_m_max"] < 1e-2


@pytest.mark.parametrize(
    "bad",
    [
        "[start]\nlat_deg = 55.0\nlon_deg = 37.0\nwhat = 1\n",
        "[start]\nlat_deg = 95.0\nlon_deg = 0.0\n",
    ],
)
def test_bad_trajectory_spec(tmp_path, bad):
    p = tmp_path / "t.toml"
    p.write_text(bad)
    r = cli("trajectory", p, "-o", tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    # The message names the file and the key path.
    assert "t.toml: start" in r.stderr, r.stderr
    assert ("unknown field `what`" in r.stderr) or ("start.lat_deg" in r.stderr), r.stderr
