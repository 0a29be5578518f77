"""Trajectory generation (open-loop mode)."""

from __future__ import annotations

import numpy as np
import pytest

import insloop
from insloop.errors import ConfigError, InputError


def test_from_arrays_reconstructs_the_exact_generator(turn_data):
    # The segment generator is exact; sampling its truth at 10 Hz and
    # rebuilding the IMU from quintic splines must agree with it. The bound is
    # the spline's interpolation error at the smoothstep ramp ends (where the
    # trajectory's third derivative jumps): ~1e-5 rad/s, ~1e-4 m/s^2 measured.
    sub = slice(None, None, 10)
    nav = turn_data.nav[sub]
    fa = insloop.trajectory_from_arrays(
        turn_data.t_s[sub],
        nav[:, 0],
        nav[:, 1],
        nav[:, 2],
        nav[:, 6],
        nav[:, 7],
        nav[:, 8],
        rate_hz=100.0,
    )
    np.testing.assert_array_equal(fa.t_s, turn_data.t_s)
    assert np.abs(fa.omega_ib_b_rad_s - turn_data.omega_ib_b_rad_s).max() < 5e-5
    assert np.abs(fa.f_b_m_s2 - turn_data.f_b_m_s2).max() < 5e-4
    assert np.abs(fa.nav[:, 3:6] - turn_data.nav[:, 3:6]).max() < 1e-4
    # The increments are integrals of those rates (not their samples × Δt).
    assert np.abs(fa.dtheta_b_rad - turn_data.dtheta_b_rad).max() < 5e-7
    res = insloop.replay(fa.imu(), fa.init, truth=fa.truth())
    assert res.summary()["err_horizontal_m_max"] < 0.01


def test_stationary_ideal_imu_is_earth_rate_and_gravity():
    # At rest: |ω_ib| = Earth rate (7.292115e-5 rad/s, seed), |f| = normal
    # gravity (Helmert for Krasovsky), f pointing up (−z in FRD).
    d = insloop.generate_trajectory(
        {
            "start": {"lat_deg": 55.0, "lon_deg": 37.0},
            "segment": [{"kind": "hold", "duration_s": 1.0}],
        },
        10.0,
    )
    np.testing.assert_allclose(np.linalg.norm(d.omega_ib_b_rad_s, axis=1), 7.292115e-5, rtol=1e-12)
    g = insloop._core.gravity("krasovsky", np.radians(55.0), 0.0)
    np.testing.assert_allclose(d.f_b_m_s2, np.tile([0.0, 0.0, -g], (d.t_s.size, 1)), atol=1e-12)


def test_coordinated_turn_rate():
    # ψ̇ = g tanγ / V (coordinated turn): 30° bank at 50 m/s for 60 s turns
    # by g·tan30°/50·60 rad, once the 5-s roll-in is accounted for.
    d = insloop.generate_trajectory(
        {
            "start": {"lat_deg": 10.0, "lon_deg": 0.0, "alt_m": 100.0, "speed_m_s": 50.0},
            "segment": [
                {"kind": "turn", "duration_s": 65.0, "transition_s": 5.0, "bank_deg": 30.0}
            ],
        },
        50.0,
    )
    g = insloop._core.gravity("krasovsky", np.radians(10.0), 100.0)
    rate = g * np.tan(np.radians(30.0)) / 50.0
    h = np.unwrap(np.radians(d.nav[:, 6]))
    # After the roll-in the heading advances at the constant rate.
    got = (h[-1] - h[d.t_s.searchsorted(5.0)]) / 60.0
    assert got == pytest.approx(rate, rel=1e-9)
    np.testing.assert_allclose(d.nav[-1, 8], 30.0, atol=1e-9)


@pytest.mark.parametrize(
    "segment,needle",
    [
        ({"kind": "loop", "duration_s": 1.0}, "unknown variant `loop`"),
        (
            {"kind": "straight", "duration_s": 1.0, "bank_deg": 10.0},
            "segment[0].bank_deg: not used by a 'straight' segment",
        ),
        ({"kind": "turn", "duration_s": 1.0}, "segment[0].bank_deg: a turn needs exactly one"),
        ({"kind": "hold", "duration_s": -1.0}, "segment[0].duration_s: -1 is out of range"),
        (
            {"kind": "climb", "duration_s": 10.0, "climb_rate_m_s": 60.0},
            "segment[0].climb_rate_m_s",
        ),
    ],
)
def test_bad_segments_named(segment, needle):
    spec = {"start": {"lat_deg": 55.0, "lon_deg": 37.0, "speed_m_s": 50.0}, "segment": [segment]}
    with pytest.raises(ConfigError) as exc:
        insloop.generate_trajectory(spec, 10.0)
    assert needle in str(exc.value)


def test_from_arrays_rejects_bad_input():
    t = np.arange(10.0)
    z = np.zeros(10)
    with pytest.raises(InputError, match="'alt_m' has shape"):
        insloop.trajectory_from_arrays(t, z, z, z[:5], z, z, z)
    with pytest.raises(InputError, match="t_s must increase"):
        insloop.trajectory_from_arrays(t[::-1], z, z, z, z, z, z)


def test_earth_models():
    # Krasovsky a = 6 378 245 m, f = 1/298.3 (seed); WGS-84 a = 6 378 137 m,
    # f = 1/298.257223563 (NIMA TR8350.2); PZ-90.11 a = 6 378 136 m, f = 1/298.25784.
    for name, a, inv_f in (
        ("krasovsky", 6378245.0, 298.3),
        ("wgs84", 6378137.0, 298.257223563),
        ("pz90", 6378136.0, 298.25784),
    ):
        c = insloop._core.earth_constants(name)
        assert c["a_m"] == a and c["f"] == pytest.approx(1 / inv_f, rel=1e-15)
        assert c["e2"] == pytest.approx(c["f"] * (2 - c["f"]), rel=1e-15)
    # Radii at the equator: ρ1 = a(1−e²), ρ2 = a.
    r1, r2 = insloop._core.radii("krasovsky", 0.0)
    assert r2 == 6378245.0 and r1 == pytest.approx(6378245.0 * (1 - 0.006693421623), rel=1e-12)


def test_gravity_override_is_used_consistently():
    # Truth generated with Helmert gravity on WGS-84: the SINS closes with the
    # same model and shows the model mismatch (|Δg| ≈ 1e-5..1e-4 m/s^2 between
    # Helmert 1901 and Somigliana at 55°) in the free vertical channel otherwise.
    spec = {
        "start": {"lat_deg": 55.0, "lon_deg": 37.0},
        "segment": [{"kind": "hold", "duration_s": 300.0}],
    }
    d = insloop.generate_trajectory(spec, 50.0, earth="wgs84", gravity="helmert")
    same = insloop.replay(d.imu(), d.init, truth=d.truth(), earth="wgs84", gravity="helmert")
    other = insloop.replay(d.imu(), d.init, truth=d.truth(), earth="wgs84")
    g_h = insloop._core.gravity("wgs84/helmert", np.radians(55.0), 0.0)
    g_s = insloop._core.gravity("wgs84", np.radians(55.0), 0.0)
    assert abs(same.dataset.err_up_m.values[-1]) < 1e-6
    # δh ≈ ½ Δg t² for t ≪ √(R/2g) (300 s vs 570 s: within 30 %)
    expect = 0.5 * (g_h - g_s) * 300.0**2
    assert other.dataset.err_up_m.values[-1] == pytest.approx(expect, rel=0.3)
    with pytest.raises(ConfigError, match="gravity"):
        insloop.replay(d.imu(), d.init, gravity="newton")
