"""Monte Carlo statistics against theory.

Stationary, level SINS at the equator, vertical channel fixed, accelerometer
turn-on bias b ~ N(0, sigma_b) per axis and run, nothing else. Single-channel
error model (Titterton & Weston, Strapdown Inertial Navigation Technology,
2nd ed., section 12.3): dN(t) = b_N R/g (1 - cos w_s t), w_s = sqrt(g/R), so
the Monte Carlo sigma of the north error is sigma_b R/g (1 - cos w_s t). At
the equator the Foucault coupling (w_ie sin(lat)) vanishes, so the single-
channel formula holds exactly to first order.

Bounds: for N Gaussian runs (N-1) s^2/sigma^2 ~ chi^2(N-1), so s/sigma lies in
[sqrt(chi2.ppf(a/2)/(N-1)), sqrt(chi2.ppf(1-a/2)/(N-1))] with probability
1-a (e.g. Papoulis & Pillai, Probability, Random Variables and Stochastic
Processes, 4th ed., section 8.3). a = 0.001 here. dN(t) is linear in b_N, so
s(t)/sigma(t) is one random ratio shared by all times: one chi^2 test, plus a
deterministic shape check against the sample sigma of the drawn biases.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

import insloop
from insloop import _core

N = 400
SIGMA_MG = 0.1
SIGMA_B = SIGMA_MG * 1e-3 * 9.80665  # mg -> m/s^2 (standard gravity, as the IMU keys)
CONFIG = {"lat_deg": 0.0, "imu_rate_hz": 1.0, "duration_s": 5400.0, "output_interval_s": 60.0}


@pytest.fixture(scope="module")
def ds():
    cfg = dict(CONFIG, imu={"accel": {"turn_on_bias_sigma_mg": SIGMA_MG}})
    return insloop.monte_carlo("stationary_bias", N, seed=2026, config=cfg, store_runs=True)


def theory_k(t):
    rho1, _ = _core.radii("krasovsky", 0.0)
    g = _core.gravity("krasovsky", 0.0, 0.0)
    return rho1 / g * (1.0 - np.cos(np.sqrt(g / rho1) * t))


def test_val_schuler_sigma_of_north_error_inside_chi2_bounds(ds):
    assert ds.attrs["runs_ok"] == N
    t = ds.t_s.values
    k = theory_k(t)
    lo, hi = np.sqrt(chi2.ppf([0.0005, 0.9995], N - 1) / (N - 1))
    # Away from the zero crossings of 1 - cos (there sigma -> 0 and second-order
    # terms dominate the ratio).
    m = k > 0.2 * k.max()
    ratio = ds.err_north_m_std.values[m] / (SIGMA_B * k[m])
    print(
        f"s/sigma in [{ratio.min():.4f}, {ratio.max():.4f}], chi2 99.9% bounds [{lo:.4f}, {hi:.4f}]"
    )
    assert np.all((ratio > lo) & (ratio < hi))
    # Mean: |mean| < 3.29 sigma/sqrt(N) (normal 99.9%).
    z = np.abs(ds.err_north_m_mean.values[m]) / (SIGMA_B * k[m] / np.sqrt(N))
    assert z.max() < 3.29


def test_schuler_shape_against_the_drawn_biases(ds):
    # The x accelerometer (heading 0: north) error is the drawn bias; its
    # sample sigma times R/g (1 - cos w_s t) must reproduce the north-error
    # sigma at every time: a deterministic check of the SINS and of the
    # streaming moments (measured 9e-5).
    sbx = ds.accel_err_x_m_s2_final.std(ddof=1).item()
    lo, hi = np.sqrt(chi2.ppf([0.0005, 0.9995], N - 1) / (N - 1))
    assert lo < sbx / SIGMA_B < hi
    k = theory_k(ds.t_s.values)
    m = k > 0.2 * k.max()
    dev = np.abs(ds.err_north_m_std.values[m] / (sbx * k[m]) - 1.0)
    assert dev.max() < 1e-3


def test_streaming_statistics_equal_the_stored_runs(ds):
    # The per-run data (store_runs) recomputed with numpy.
    x = ds.err_north_m.values  # (run, t_s)
    assert x.shape == (N, ds.sizes["t_s"])
    scale = np.abs(x).max()
    np.testing.assert_allclose(ds.err_north_m_mean.values, x.mean(0), atol=1e-12 * scale)
    np.testing.assert_allclose(
        ds.err_north_m_std.values, x.std(0, ddof=1), rtol=1e-10, atol=1e-12 * scale
    )
    np.testing.assert_allclose(ds.err_north_m_rms.values, np.sqrt((x**2).mean(0)), rtol=1e-12)
    np.testing.assert_array_equal(ds.err_north_m_min.values, x.min(0))
    np.testing.assert_array_equal(ds.err_north_m_max.values, x.max(0))
    np.testing.assert_array_equal(ds.err_north_m_final.values, x[:, -1])
    # Percentiles: within one histogram bin of numpy's (same definition 7).
    for p in (50, 95):
        exact = np.percentile(x, p, axis=0)
        err = np.abs(ds[f"err_north_m_p{p}"].values - exact)
        assert np.all(err <= ds.err_north_m_p_binwidth.values), p
    r = np.hypot(ds.err_east_m.values, ds.err_north_m.values)
    assert np.all(
        np.abs(ds.cep95_m.values - np.percentile(r, 95, axis=0))
        <= ds.err_horizontal_m_p_binwidth.values
    )
    np.testing.assert_allclose(ds.two_drms_m.values, 2 * np.sqrt((r**2).mean(0)), rtol=1e-12)


def test_val_cep_and_2drms_of_a_circular_normal(ds):
    # Near t = T_s/2 both horizontal channels have sigma ~ 2 sigma_b R/g
    # (R = rho1 north, rho2 east: 0.7 % apart at the equator). Circular normal:
    # CEP50 = sigma sqrt(2 ln 2), 2DRMS = 2 sqrt(2) sigma (Kaplan & Hegarty,
    # Understanding GPS/GNSS 3rd ed., table 11.1 conventions). Sampling
    # errors: median of a Rayleigh sample sd = sqrt(p(1-p)/N)/f(q) = 0.0425
    # sigma for N = 400; mean of r^2 (exponential) relative sd 1/sqrt(N), so
    # 2DRMS relative sd 0.5/sqrt(N). Bounds 3.29 sd + 1 % for rho1/rho2 and
    # the histogram bin.
    k = theory_k(ds.t_s.values)
    i = int(np.argmax(k))
    sigma = SIGMA_B * k[i]
    cep50 = ds.cep50_m.values[i]
    assert abs(cep50 / (sigma * np.sqrt(2 * np.log(2))) - 1) < 3.29 * 0.0425 / 1.1774 + 0.01
    d = ds.two_drms_m.values[i] / (2 * np.sqrt(2) * sigma)
    assert abs(d - 1) < 3.29 * 0.5 / np.sqrt(N) + 0.01
