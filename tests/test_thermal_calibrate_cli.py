"""`insloop calibrate`: prints the table, saves it and the plot; bad options
give exit code 2 with the key named."""

from __future__ import annotations

import json

import numpy as np

from insloop.cli import main
from insloop.thermal import compensate, load_table


def test_calibrate_soak_writes_toml_and_png(tmp_path, capsys):
    rc = main(["calibrate", "--profile", "soak", "--order", "2", "-o", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0
    assert "accel bias [m/s²]" in out and "c2 =" in out and "c3 =" not in out
    table = load_table(tmp_path / "thermal_calibration.toml")
    assert table["order"] == 2
    assert np.all(np.asarray(table["accel_bias_poly_m_s2"])[:, 3] == 0.0)
    png = (tmp_path / "thermal_calibration.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    # The saved table is usable as is.
    temp = np.array([20.0, 30.0])
    g, a = compensate(table, temp, np.zeros((2, 3)), np.zeros((2, 3)))
    assert np.all(np.isfinite(a)) and np.any(a != 0)


def test_calibrate_ramp_json_from_config(tmp_path, capsys):
    cfg = tmp_path / "cal.toml"
    cfg.write_text(
        'thermal = "thesis"\n'
        "[chamber]\n"
        "ramp_rate_c_per_min = 4.0\nsoak_dwell_s = 600.0\nsample_rate_hz = 20.0\n"
        "rate_table_deg_s = 5.0\n"
    )
    rc = main(
        [
            "calibrate",
            "--config",
            str(cfg),
            "--profile",
            "ramp",
            "--format",
            "json",
            "--no-plot",
            "-o",
            str(tmp_path / "out"),
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0, out
    doc = json.loads((tmp_path / "out" / "thermal_calibration.json").read_text())
    assert "units" in doc and doc["order"] == 3
    assert "gyro scale [ppm]" in out  # fitted with a rate table
    assert not (tmp_path / "out" / "thermal_calibration.png").exists()
    assert load_table(tmp_path / "out" / "thermal_calibration.json")["t_ref_c"] == 25.0


def test_bad_options_exit_2_naming_the_key(tmp_path, capsys):
    assert main(["calibrate", "--positions", "4", "-o", str(tmp_path), "--no-plot"]) == 2
    assert "chamber.positions" in capsys.readouterr().err
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[chamber]\nsoak_temps = [1, 2]\n")
    assert main(["calibrate", "--config", str(cfg), "-o", str(tmp_path), "--no-plot"]) == 2
    assert "chamber" in capsys.readouterr().err
    cfg.write_text("[thermal.sensor]\nnoise_c = -1.0\n")
    assert main(["calibrate", "--config", str(cfg), "-o", str(tmp_path), "--no-plot"]) == 2
    assert "thermal.sensor.noise_c" in capsys.readouterr().err
    assert main(["calibrate", "--config", str(tmp_path / "missing.toml")]) == 2


def test_calibrate_with_the_imu_model(tmp_path, capsys):
    # --imu runs the chamber on the full IMU error model (imu/); the thesis preset's
    # systematic accel bias MO = 0.00049 m/s² (DESIGN.md §2) is the truth of c0.
    out_dir = tmp_path / "imu"
    rc = main(["calibrate", "--imu", "thesis", "--order", "2", "--no-plot", "-o", str(out_dir)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "chamber sensor: IMU model" in out
    table = load_table(out_dir / "thermal_calibration.toml")
    assert table["order"] == 2
    from insloop.thermal import calibrate, thermal_preset

    static = thermal_preset("thesis")  # the static polynomial only (no dT/dt term)
    static["accel"]["dtdt_bias_m_s2_per_c_s"] = [0.0, 0.0, 0.0]
    cal = calibrate(static, order=2, imu="thesis", seed=1)
    c, s = cal.coefficients("accel", "bias")
    truth = cal.truth("accel", "bias")
    np.testing.assert_array_equal(truth[:, 0], 0.00049)
    # Each coefficient within 4σ (P(fail) ≈ 6e-5 per coefficient).
    assert np.all(np.abs(c - truth)[:, :3] <= 4 * s[:, :3])
    assert cal.raw["sensor"] == "imu" and calibrate(order=2).raw["sensor"] == "white"
    assert main(["calibrate", "--imu", "bogus", "--no-plot", "-o", str(out_dir)]) == 2
    assert "imu.preset" in capsys.readouterr().err
