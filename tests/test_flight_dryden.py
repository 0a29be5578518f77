"""Dryden turbulence against the analytic MIL-F-8785C spectra.

Reference: MIL-F-8785C (1980) §3.7.2 — low-altitude model (h in FEET):
L_w = h, L_u = L_v = h/(0.177 + 0.000823 h)^1.2, σ_w = 0.1 W20,
σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4, W20 moderate = 30 kt; spectra
Φ_u(Ω) = σ_u² 2L_u/π / (1 + (L_u Ω)²), Φ_v,w(Ω) = σ² L/π (1 + 3(LΩ)²)/(1 + (LΩ)²)²,
Φ_p(Ω) = σ_w²/L_w · 0.8 (πL_w/4b)^{1/3} / (1 + (4bΩ/π)²), q_g = (s/V)/(1 + 4bs/(πV)) w_g,
r_g = −(s/V)/(1 + 3bs/(πV)) v_g, all one-sided (∫₀^∞ Φ dΩ = σ²).
In time at airspeed V: ω = VΩ, Φ(ω) = Φ(Ω)/V; a Welch one-sided PSD in Hz is
G(f) = 2π Φ(ω = 2πf).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

import insloop

FT = 0.3048
KT = 1852.0 / 3600.0
V, ALT, DT, B = 25.0, 100.0, 0.01, 2.8956
N = 2**21  # 5.8 h of flight at 100 Hz
NPERSEG = 2**14


def mil_params(alt_m: float, w20_m_s: float) -> dict[str, float]:
    h = alt_m / FT
    k = 0.177 + 0.000823 * h
    sw = 0.1 * w20_m_s
    return {
        "sigma_w_m_s": sw,
        "sigma_u_m_s": sw / k**0.4,
        "l_w_m": h * FT,
        "l_u_m": h / k**1.2 * FT,
    }


def phi_omega(kind: str, w: np.ndarray, p: dict[str, float]) -> np.ndarray:
    """One-sided PSD in ω (rad/s) at airspeed V."""
    om = w / V
    if kind == "u":
        s, lu = p["sigma_u_m_s"], p["l_u_m"]
        ph = s**2 * 2 * lu / np.pi / (1 + (lu * om) ** 2)
    elif kind in ("v", "w", "q", "r"):
        s, ll = (
            (p["sigma_u_m_s"], p["l_u_m"]) if kind in ("v", "r") else (p["sigma_w_m_s"], p["l_w_m"])
        )
        ph = s**2 * ll / np.pi * (1 + 3 * (ll * om) ** 2) / (1 + (ll * om) ** 2) ** 2
        if kind == "q":
            ph = ph * (w / V) ** 2 / (1 + (4 * B / (np.pi * V) * w) ** 2)
        if kind == "r":
            ph = ph * (w / V) ** 2 / (1 + (3 * B / (np.pi * V) * w) ** 2)
    elif kind == "p":
        sw, lw = p["sigma_w_m_s"], p["l_w_m"]
        ph = sw**2 / lw * 0.8 * (np.pi * lw / (4 * B)) ** (1 / 3) / (1 + (4 * B * om / np.pi) ** 2)
    else:
        raise ValueError(kind)
    return ph / V


def g_hz(kind: str, f: np.ndarray, p: dict[str, float]) -> np.ndarray:
    return 2 * np.pi * phi_omega(kind, 2 * np.pi * f, p)


@pytest.fixture(scope="module")
def series() -> dict:
    return insloop.dryden_series(N, DT, V, ALT, severity="moderate", seed=7)


def test_parameters_follow_mil_f_8785c() -> None:
    for alt in (20.0, 100.0, 250.0):
        got = insloop.dryden_params(alt, "moderate")
        ref = mil_params(alt, 30 * KT)
        for k, v in ref.items():
            assert got[k] == pytest.approx(v, rel=1e-12), k
        assert got["sigma_v_m_s"] == got["sigma_u_m_s"]
        assert got["l_v_m"] == got["l_u_m"]
    # Severity levels scale σ with W20 = 15/30/45 kt.
    s = [
        insloop.dryden_params(100.0, lvl)["sigma_w_m_s"] for lvl in ("light", "moderate", "severe")
    ]
    assert s == pytest.approx([1.5 * KT, 3.0 * KT, 4.5 * KT], rel=1e-12)
    with pytest.raises(insloop.ConfigError, match="turbulence.severity"):
        insloop.dryden_params(100.0, "hurricane")


@pytest.mark.parametrize(
    "kind,key,lo,hi",
    [
        ("u", "u_m_s", 0.02, 0.2),
        ("v", "v_m_s", 0.1, 1.0),
        ("w", "w_m_s", 0.1, 1.0),
        ("p", "p_rad_s", 0.1, 1.0),
        ("q", "q_rad_s", 0.2, 2.0),
        ("r", "r_rad_s", 0.2, 2.0),
    ],
)
def test_welch_psd_matches_analytic_over_a_decade(series, kind, key, lo, hi) -> None:
    p = mil_params(ALT, 30 * KT)
    f, g = welch(series[key], fs=1 / DT, nperseg=NPERSEG)
    # Average the estimate in 10 log-spaced bands of the decade (the analytic PSD
    # is averaged the same way). Each band holds ≥ 1 bin of a Welch average over
    # 2N/NPERSEG − 1 = 255 half-overlapping segments, so the relative scatter of a
    # band is ≤ 1/√(255·0.9) ≈ 7 % (Welch 1967, Hann window overlap factor): the
    # 20 % requirement is ≥ 3 standard errors.
    edges = np.geomspace(lo, hi, 11)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        m = (f >= a) & (f < b)
        assert m.sum() >= 1
        ratio = g[m].mean() / g_hz(kind, f[m], p).mean()
        assert 0.8 < ratio < 1.2, f"{kind}: band [{a:.3f}, {b:.3f}) Hz ratio {ratio:.3f}"


@pytest.mark.parametrize(
    "kind,key", [("u", "u_m_s"), ("v", "v_m_s"), ("w", "w_m_s"), ("p", "p_rad_s")]
)
def test_variance_matches_sigma_squared(series, kind, key) -> None:
    p = mil_params(ALT, 30 * KT)
    sigma = {
        "u": p["sigma_u_m_s"],
        "v": p["sigma_u_m_s"],
        "w": p["sigma_w_m_s"],
        "p": series["params"]["sigma_p_rad_s"],
    }[kind]
    # σ_p² is also the integral of the analytic spectrum (checks the Rust closed form).
    f = np.linspace(0, 2000.0, 4_000_001)
    gk = g_hz(kind, f, p)
    assert np.trapezoid(gk, f) == pytest.approx(sigma**2, rel=2e-3)
    x = series[key]
    # Sampling error of the sample variance of a correlated Gaussian record of
    # length T: Var(s²) ≈ (1/T) ∫₀^∞ G(f)² df (Parseval); allow 4 standard errors.
    t_total = N * DT
    se = np.sqrt(np.trapezoid(gk**2, f) / t_total)
    assert abs(x.var() - sigma**2) < 4 * se, f"{kind}: {x.var():.4g} vs {sigma**2:.4g} ± {se:.2g}"


def test_same_seed_same_series_and_streams_differ() -> None:
    a = insloop.dryden_series(1000, DT, V, ALT, seed=3)
    b = insloop.dryden_series(1000, DT, V, ALT, seed=3)
    c = insloop.dryden_series(1000, DT, V, ALT, seed=3, run=1)
    np.testing.assert_array_equal(a["w_m_s"], b["w_m_s"])
    assert not np.array_equal(a["w_m_s"], c["w_m_s"])
    # Independent channels: u and w uncorrelated (|ρ| < 4/√N_eff).
    s = insloop.dryden_series(200_000, DT, V, ALT, seed=11)
    r = np.corrcoef(s["u_m_s"], s["w_m_s"])[0, 1]
    assert abs(r) < 0.1


# ------------------------------------------------ medium/high altitude (3000 ft)
# MIL-F-8785C §3.7.2.1 and Fig. 7 (the exceedance table as JSBSim FGWinds.cpp
# POE_Table tabulates it; MATLAB "Dryden Wind Turbulence Model" reproduces the
# figure): above 2000 ft σ_u = σ_v = σ_w from the 10⁻³ (moderate) curve, which
# is 9.6 ft/s at 1750 ft and 10.6 ft/s at 3750 ft, linear between; scale length
# 1750 ft on all axes in the MIL-F-8785C form of the spectra used above.
ALT_HIGH = 3000.0 * FT
SIGMA_HIGH = (9.6 + (3000.0 - 1750.0) / 2000.0 * (10.6 - 9.6)) * FT
HIGH = {
    "sigma_w_m_s": SIGMA_HIGH,
    "sigma_u_m_s": SIGMA_HIGH,
    "l_w_m": 1750.0 * FT,
    "l_u_m": 1750.0 * FT,
}
DT_HIGH = 0.02
N_HIGH = 2**21  # 11.6 h at 50 Hz: 170 correlation times L/V = 21 s per hour
NPERSEG_HIGH = 2**14  # bins 0.003 Hz apart: every band of the decade holds one


@pytest.fixture(scope="module")
def series_high() -> dict:
    return insloop.dryden_series(N_HIGH, DT_HIGH, V, ALT_HIGH, severity="moderate", seed=21)


def test_high_altitude_parameters_follow_the_exceedance_curves() -> None:
    got = insloop.dryden_params(ALT_HIGH, "moderate")
    for k, v in HIGH.items():
        assert got[k] == pytest.approx(v, rel=1e-12), k
    assert got["sigma_v_m_s"] == got["sigma_u_m_s"] and got["l_v_m"] == got["l_u_m"]
    # Light = 10⁻² curve (6.9 → 7.4 ft/s), severe = 10⁻⁵ curve (17.6 → 23.0 ft/s).
    light = insloop.dryden_params(ALT_HIGH, "light")["sigma_w_m_s"]
    severe = insloop.dryden_params(ALT_HIGH, "severe")["sigma_w_m_s"]
    assert light == pytest.approx((6.9 + 0.625 * 0.5) * FT, rel=1e-12)
    assert severe == pytest.approx((17.6 + 0.625 * 5.4) * FT, rel=1e-12)


def test_transition_1000_to_2000_ft_is_linear_in_height() -> None:
    # MATLAB Dryden block: σ and L linear in h between the low-altitude values
    # at 1000 ft (σ_u = σ_w = 0.1·W20, L = 1000 ft) and the high ones at 2000 ft.
    lo = mil_params(1000.0 * FT, 30 * KT)
    hi_sigma = (9.6 + 250.0 / 2000.0 * 1.0) * FT
    for frac in (0.25, 0.5, 0.75):
        got = insloop.dryden_params((1000.0 + 1000.0 * frac) * FT, "moderate")
        assert got["sigma_w_m_s"] == pytest.approx(
            lo["sigma_w_m_s"] + frac * (hi_sigma - lo["sigma_w_m_s"]), rel=1e-12
        )
        assert got["l_u_m"] == pytest.approx((1000.0 + frac * 750.0) * FT, rel=1e-12)


@pytest.mark.parametrize(
    "kind,key,lo,hi",
    [("u", "u_m_s", 0.02, 0.2), ("v", "v_m_s", 0.02, 0.2), ("w", "w_m_s", 0.02, 0.2)],
)
def test_high_altitude_welch_psd_matches_analytic(series_high, kind, key, lo, hi) -> None:
    # 2N/NPERSEG − 1 = 255 half-overlapping segments; bins ≥ 1 per band, relative
    # scatter of a band ≤ 1/√(255·0.9) ≈ 7 %: 20 % is ≥ 3 standard errors (as above).
    f, g = welch(series_high[key], fs=1 / DT_HIGH, nperseg=NPERSEG_HIGH)
    edges = np.geomspace(lo, hi, 11)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        m = (f >= a) & (f < b)
        assert m.sum() >= 1
        ratio = g[m].mean() / g_hz(kind, f[m], HIGH).mean()
        assert 0.8 < ratio < 1.2, f"{kind}: band [{a:.3f}, {b:.3f}) Hz ratio {ratio:.3f}"


@pytest.mark.parametrize("key", ["u_m_s", "w_m_s"])
def test_high_altitude_variance_is_the_table_sigma(series_high, key) -> None:
    kind = key[0]
    f = np.linspace(0, 25.0, 2_000_001)
    gk = g_hz(kind, f, HIGH)
    se = np.sqrt(np.trapezoid(gk**2, f) / (N_HIGH * DT_HIGH))
    x = series_high[key]
    assert abs(x.var() - SIGMA_HIGH**2) < 4 * se, f"{x.var():.4g} vs {SIGMA_HIGH**2:.4g} ± {se:.2g}"
