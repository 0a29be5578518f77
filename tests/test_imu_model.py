"""The IMU error model through the Python API: presets, configuration errors,
array boundaries, determinism and the rates/increments relation."""

from __future__ import annotations

import numpy as np
import pytest

import insloop
from insloop import imu


def test_presets_are_listed_and_valid():
    names = imu.presets()
    for required in ("thesis", "consumer", "industrial", "tactical", "navigation"):
        assert required in names
        cfg = imu.config(required)
        assert set(cfg) >= {"gyro", "accel", "install_misalignment_deg"}


def test_overrides_merge_and_errors_name_the_key():
    cfg = imu.config({"preset": "tactical", "gyro": {"arw_deg_rt_h": 0.2}})
    assert cfg["gyro"]["arw_deg_rt_h"] == 0.2
    assert (
        cfg["gyro"]["bias_instability_deg_h"]
        == imu.config("tactical")["gyro"]["bias_instability_deg_h"]
    )
    with pytest.raises(insloop.ConfigError, match=r"imu\.gyro\.arw_deg_rt:"):
        imu.config({"preset": "tactical", "gyro": {"arw_deg_rt": 0.2}})
    with pytest.raises(insloop.ConfigError, match=r"imu\.gyro\.gm_tau_s: must be > 0"):
        imu.config({"gyro": {"gm_tau_s": 0.0}})
    with pytest.raises(insloop.ConfigError, match=r"imu\.accel\.vrw_m_s_rt_h: must be >= 0"):
        imu.config({"accel": {"vrw_m_s_rt_h": np.float64(-1.0)}})
    with pytest.raises(insloop.ConfigError, match=r"imu\.preset"):
        imu.config("no-such-imu")
    # ConfigError is a ValueError (DESIGN.md §4 boundary rules).
    with pytest.raises(ValueError):
        imu.config({"gyro": {"arw_deg_rt_h": [1.0, 2.0]}})


def test_bad_arrays_raise_value_error():
    ok = np.zeros((10, 3))
    with pytest.raises(ValueError, match=r"gyro: expected shape \(N, 3\)"):
        imu.corrupt(np.zeros((10, 2)), ok, 100.0)
    with pytest.raises(ValueError, match="same number of rows"):
        imu.corrupt(ok, np.zeros((9, 3)), 100.0)
    with pytest.raises(ValueError, match="output"):
        imu.corrupt(ok, ok, 100.0, output="bogus")
    with pytest.raises(ValueError, match="rate_hz"):
        imu.corrupt(ok, ok, 0.0, "tactical")


def test_thesis_bias_and_determinism():
    n = 20_000
    w = np.tile([0.01, 0.0, -0.02], (n, 1))
    f = np.tile([0.0, 0.0, -9.8], (n, 1))
    g1, a1 = imu.corrupt(w, f, 100.0, "thesis", seed=3)
    g2, a2 = imu.corrupt(w, f, 100.0, "thesis", seed=3)
    g3, _ = imu.corrupt(w, f, 100.0, "thesis", seed=3, run=1)
    np.testing.assert_array_equal(g1, g2)
    np.testing.assert_array_equal(a1, a2)
    assert not np.array_equal(g1, g3)
    # Mean error → the thesis MO: accel 0.00049 m/s²; gyro 0 (the thesis's gyro
    # MO 7.2717e-5 rad/s is the Earth rate, not a bias: see imu/presets.rs).
    # Gyro noise s.d. ≈ C (d ≈ 0): s.e. of the mean = C/√n; allow 4 s.e. The
    # accelerometers add white noise whose 1-s means have the thesis's
    # compensated SIGMA with the AR(1) (presets.rs): per-sample s.d. √100·SIGMA_tc.
    eg = (g1 - w).mean(axis=0)
    ea = (a1 - f).mean(axis=0)
    np.testing.assert_allclose(eg, 0.0, atol=4 * 0.00057 / np.sqrt(n))
    sd_a = 10.0 * np.array([0.00183, 0.00153, 0.00102])
    assert (np.abs(ea - 0.00049) < 4 * sd_a / np.sqrt(n)).all(), ea


def test_increments_are_rates_times_dt_without_quantisation():
    # The same seed drives the same draws; without quantisation the increment
    # output is exactly the rate output times Δt (documented pipeline).
    over = {"preset": "tactical", "gyro": {"bias_deg_h": 5.0, "scale_factor_ppm": 300.0}}
    rate = 200.0
    n = 1000
    rng = np.random.default_rng(0)
    w = rng.normal(0, 0.5, (n, 3))
    f = rng.normal(0, 3.0, (n, 3)) + [0, 0, -9.8]
    gr, ar = imu.corrupt(w, f, rate, over, seed=5)
    gi, ai = imu.corrupt(w / rate, f / rate, rate, over, seed=5, output="increments")
    np.testing.assert_allclose(gi, gr / rate, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ai, ar / rate, rtol=0, atol=1e-14)


def test_simulate_static_dataset_contract():
    ds = imu.simulate_static("consumer", 10.0, 100.0, seed=1)
    assert ds.sizes["t_s"] == 1000
    for v in ("gyro_x_rad_s", "gyro_z_rad_s", "accel_x_m_s2", "accel_z_m_s2"):
        assert v in ds
    # Level and static: the z accelerometer reads ≈ −g (FRD).
    assert abs(float(ds.accel_z_m_s2.mean()) + 9.80665) < 1.0
    inc = imu.simulate_static("consumer", 10.0, 100.0, seed=1, output="increments", block=10)
    assert inc.sizes["t_s"] == 100 and "dtheta_x_rad" in inc and "dv_z_m_s" in inc
    np.testing.assert_allclose(inc.t_s.values[:2], [0.1, 0.2])
