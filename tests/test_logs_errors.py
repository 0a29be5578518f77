"""Bad flight logs: each gets a one-line error naming the topic/message and the
time, exit code 2, never a traceback."""

from __future__ import annotations

import builtins

import numpy as np
import pytest

from insloop import cli
from insloop.logs import synth

pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")

RATE = 100.0


def _imu(n=500, t0=1.0):
    t = t0 + np.arange(1, n + 1) / RATE
    dth = np.full((n, 3), 1e-6)
    dv = np.tile([0.0, 0.0, -9.81 / RATE], (n, 1))
    return t, dth, dv


def _run(capsys, *argv):
    rc = cli.main(list(argv))
    err = capsys.readouterr().err.strip()
    return rc, err


def _one_line(err: str) -> None:
    assert err.startswith("insloop: error:") and len(err.splitlines()) == 1, err
    assert "Traceback" not in err


def test_no_imu_topic(tmp_path, capsys):
    t, _, _ = _imu()
    p = synth.write_ulog(
        tmp_path / "a.ulg",
        [
            synth.ULogTopic(
                "vehicle_attitude",
                [
                    ("uint64_t", "timestamp", (t * 1e6).astype(np.uint64)),
                    ("float", "q", np.tile([1.0, 0, 0, 0], (t.size, 1))),
                ],
            )
        ],
    )
    rc, err = _run(capsys, "import", str(p), "-o", str(tmp_path / "o"))
    assert rc == 2 and "no IMU topic" in err and "sensor_combined" in err
    _one_line(err)


def test_several_instances_need_instance(tmp_path, capsys):
    t, dth, dv = _imu()
    p = synth.write_ulog(
        tmp_path / "a.ulg", synth.px4_topics(t, dth, dv, imu_topic="vehicle_imu", instances=2)
    )
    rc, err = _run(
        capsys,
        "import",
        str(p),
        "-o",
        str(tmp_path / "o"),
        "--lat-deg",
        "1",
        "--lon-deg",
        "1",
        "--alt-m",
        "0",
    )
    assert rc == 2 and "vehicle_imu has 2 instances" in err and "--instance" in err
    _one_line(err)
    rc, err = _run(
        capsys,
        "import",
        str(p),
        "-o",
        str(tmp_path / "o"),
        "--instance",
        "5",
        "--lat-deg",
        "1",
        "--lon-deg",
        "1",
        "--alt-m",
        "0",
    )
    assert rc == 2 and "no instance 5" in err
    rc, err = _run(
        capsys,
        "import",
        str(p),
        "-o",
        str(tmp_path / "o1"),
        "--instance",
        "1",
        "--lat-deg",
        "1",
        "--lon-deg",
        "1",
        "--alt-m",
        "0",
    )
    # Instance 1 imports; this log has no estimate, so no reference or init.toml.
    assert rc == 0, err
    assert (tmp_path / "o1" / "imu.parquet").exists() and not (
        tmp_path / "o1" / "init.toml"
    ).exists()
    rc, err = _run(
        capsys,
        "replay",
        str(p),
        "-o",
        str(tmp_path / "r.nc"),
        "--instance",
        "1",
        "--lat-deg",
        "1",
        "--lon-deg",
        "1",
        "--alt-m",
        "0",
    )
    assert rc == 2 and "no attitude/velocity estimate" in err
    _one_line(err)
    # ArduPilot: IMU messages of two instances.
    msgs = synth.ardupilot_messages(t, dth * RATE, dv * RATE, instances=2)
    b = synth.write_dataflash(tmp_path / "a.bin", msgs)
    rc, err = _run(capsys, "allan", str(b), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and "IMU has 2 instances" in err
    _one_line(err)


def test_time_reset_and_jump(tmp_path, capsys):
    t, dth, dv = _imu()
    back = t.copy()
    back[300:] -= 2.0  # the clock restarts
    p = synth.write_ulog(tmp_path / "reset.ulg", synth.px4_topics(back, dth, dv))
    rc, err = _run(capsys, "allan", str(p), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and "sensor_combined at t = " in err and "time goes back" in err
    _one_line(err)
    jump = t.copy()
    jump[300:] += 5.0
    p = synth.write_ulog(tmp_path / "jump.ulg", synth.px4_topics(jump, dth, dv))
    rc, err = _run(capsys, "allan", str(p), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and "time jumps" in err and f"t = {t[299]:.6f} s" in err
    _one_line(err)
    # The advice works: a window before the jump reads.
    from insloop.logs import read_log

    log = read_log(p, end_s=float(t[299]), reference=False)
    assert log.imu["t_s"][-1] == pytest.approx(t[299])


def test_truncated_and_corrupt_logs(tmp_path, capsys):
    t, dth, dv = _imu()
    good = synth.write_ulog(tmp_path / "g.ulg", synth.px4_topics(t, dth, dv)).read_bytes()
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(good[:-7])
    rc, err = _run(capsys, "allan", str(cut), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and ("truncated" in err or "corrupt" in err) and "t = " in err
    _one_line(err)
    junk = tmp_path / "junk.ulg"
    junk.write_bytes(b"not a log at all" * 10)
    rc, err = _run(capsys, "import", str(junk), "-o", str(tmp_path / "o"))
    assert rc == 2 and "not a readable ULog file" in err
    _one_line(err)
    msgs = synth.ardupilot_messages(t, dth * RATE, dv * RATE)
    b = synth.write_dataflash(tmp_path / "a.bin", msgs).read_bytes()
    cutb = tmp_path / "cut.bin"
    cutb.write_bytes(b[:-5])
    rc, err = _run(capsys, "allan", str(cutb), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and "truncated" in err and "t = " in err
    _one_line(err)
    bad = bytearray(b)
    bad[len(b) // 2 : len(b) // 2 + 40] = b"\x00" * 40
    badp = tmp_path / "bad.bin"
    badp.write_bytes(bytes(bad))
    rc, err = _run(capsys, "allan", str(badp), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and "corrupt" in err and "t = " in err
    _one_line(err)


def test_empty_topic(tmp_path, capsys):
    t, dth, dv = _imu()
    topics = synth.px4_topics(t, dth, dv)
    empty = synth.ULogTopic(
        "vehicle_air_data",
        [
            ("uint64_t", "timestamp", np.zeros(0, np.uint64)),
            ("float", "baro_alt_meter", np.zeros(0)),
            ("float", "baro_pressure_pa", np.zeros(0)),
        ],
    )
    sc = synth.ULogTopic("sensor_combined", [(ty, n, v[:0]) for ty, n, v in topics[0].fields])
    p = synth.write_ulog(tmp_path / "e.ulg", [sc, empty])
    rc, err = _run(capsys, "allan", str(p), "-o", str(tmp_path / "a.png"))
    assert rc == 2 and "sensor_combined" in err and ("empty" in err or "no IMU topic" in err)
    _one_line(err)


def test_missing_extra_names_it(tmp_path, capsys, monkeypatch):
    t, dth, dv = _imu()
    p = synth.write_ulog(tmp_path / "a.ulg", synth.px4_topics(t, dth, dv))
    real = builtins.__import__

    def no_pyulog(name, *a, **k):
        if name == "pyulog":
            raise ModuleNotFoundError("No module named 'pyulog'", name="pyulog")
        return real(name, *a, **k)

    import importlib

    real_im = importlib.import_module

    def im(name, *a, **k):
        if name == "pyulog":
            raise ModuleNotFoundError("No module named 'pyulog'", name="pyulog")
        return real_im(name, *a, **k)

    monkeypatch.setattr(importlib, "import_module", im)
    monkeypatch.setattr(builtins, "__import__", no_pyulog)
    rc, err = _run(capsys, "import", str(p), "-o", str(tmp_path / "o"))
    assert rc == 2 and "insloop[logs]" in err and "pyulog" in err
    _one_line(err)


def test_replay_options_checked(tmp_path, capsys):
    rc, err = _run(capsys, "replay", "imu.csv", "-o", "x.nc")
    assert rc == 2 and "--init" in err
    rc, err = _run(capsys, "replay", "imu.csv", "--init", "i.toml", "--gnss-aided", "-o", "x.nc")
    assert rc == 2 and "applies to flight logs" in err
