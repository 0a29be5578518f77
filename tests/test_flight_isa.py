"""ISA against the U.S. Standard Atmosphere 1976 tables.

Reference values: U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562), Table I
(geometric altitude, SI units): temperature T (K), pressure P (Pa), density ρ (kg/m³),
speed of sound a (m/s), quoted to 5 significant digits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import insloop

# z (m): (T K, P Pa, ρ kg/m³, a m/s) — USSA 1976 Table I, as printed.
USSA_1976 = {
    0.0: (288.150, 1.01325e5, 1.2250, 340.294),
    1000.0: (281.651, 8.9876e4, 1.1117, 336.435),
    5000.0: (255.676, 5.4048e4, 7.3643e-1, 320.545),
    11000.0: (216.774, 2.2700e4, 3.6480e-1, 295.154),
}


def agree_5_digits(x: float, ref: float) -> bool:
    """Within half a unit of the 5th significant digit of the table value."""
    half_unit = 0.5 * 10.0 ** (math.floor(math.log10(abs(ref))) - 4)
    return abs(x - ref) <= half_unit


@pytest.mark.parametrize("alt_m", sorted(USSA_1976))
def test_isa_matches_1976_table_to_5_significant_digits(alt_m: float) -> None:
    t, p, rho, a = USSA_1976[alt_m]
    got = insloop.isa(alt_m)
    assert agree_5_digits(got["temperature_k"], t), got["temperature_k"]
    assert agree_5_digits(got["pressure_pa"], p), got["pressure_pa"]
    assert agree_5_digits(got["density_kg_m3"], rho), got["density_kg_m3"]
    assert agree_5_digits(got["speed_of_sound_m_s"], a), got["speed_of_sound_m_s"]


def test_isa_vectorised_and_offset() -> None:
    z = np.array([0.0, 1000.0, 5000.0, 11000.0])
    base = insloop.isa(z)
    hot = insloop.isa(z, temperature_offset_k=15.0)
    assert base["density_kg_m3"].shape == (4,)
    # ISA + ΔT: temperature shifted, pressure unchanged, density by the gas law.
    np.testing.assert_allclose(
        hot["temperature_k"] - base["temperature_k"], 15.0, rtol=0, atol=1e-12
    )
    np.testing.assert_array_equal(hot["pressure_pa"], base["pressure_pa"])
    r_air = 8314.32 / 28.9644  # USSA 1976 R*/M0
    np.testing.assert_allclose(
        hot["density_kg_m3"], hot["pressure_pa"] / (r_air * hot["temperature_k"]), rtol=1e-14
    )
    # Hydrostatic closure: dP/dz = −ρ g(z), g = g0 (r0/(r0+z))² (USSA 1976 eq. 2, 17).
    r0, g0 = 6_356_766.0, 9.80665
    for zc in (500.0, 4000.0, 9000.0):
        dz = 0.5
        pp = insloop.isa(np.array([zc - dz, zc + dz]))["pressure_pa"]
        rho = insloop.isa(zc)["density_kg_m3"]
        g = g0 * (r0 / (r0 + zc)) ** 2
        assert math.isclose((pp[1] - pp[0]) / (2 * dz), -rho * g, rel_tol=1e-6)


def test_isa_bad_input() -> None:
    with pytest.raises(insloop.InputError):
        insloop.isa(np.array([0.0, np.nan]))
    with pytest.raises(insloop.ConfigError, match="atmosphere.temperature_offset_k"):
        insloop.isa(0.0, temperature_offset_k=200.0)


# Above the tropopause — USSA 1976 Table I, geometric z (m): (T K, P Pa, ρ kg/m³).
USSA_1976_HIGH = {
    12000.0: (216.650, 1.9399e4, 3.1194e-1),
    15000.0: (216.650, 1.2112e4, 1.9476e-1),
    20000.0: (216.650, 5.5293e3, 8.8910e-2),
    25000.0: (221.552, 2.5492e3, 4.0084e-2),
    32000.0: (228.490, 8.8906e2, 1.3555e-2),
}


@pytest.mark.parametrize("alt_m", sorted(USSA_1976_HIGH))
def test_isa_above_11_km_follows_the_stratospheric_layers(alt_m: float) -> None:
    t, p, rho = USSA_1976_HIGH[alt_m]
    got = insloop.isa(alt_m)
    assert got["temperature_k"] == pytest.approx(t, abs=5e-4)
    assert agree_5_digits(got["pressure_pa"], p), got["pressure_pa"]
    assert agree_5_digits(got["density_kg_m3"], rho), got["density_kg_m3"]


def test_isa_rejects_heights_outside_the_model() -> None:
    with pytest.raises(insloop.ConfigError, match=r"alt_m\[1\].*Standard Atmosphere"):
        insloop.isa(np.array([1000.0, 50_000.0]))
