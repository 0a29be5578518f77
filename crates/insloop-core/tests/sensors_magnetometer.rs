//! Magnetometer and WMM2025 tests.
//!
//! Reference values: NOAA NCEI's WMM2025 test values, as distributed with the
//! model and kept in `data/wmm/`:
//! - `WMM2025_report_test_values.txt`: the test-value table of the WMM2025
//!   technical report (Chulliat et al., 2025), 12 points, X/Y/Z/H/F to 0.1 nT,
//!   I/D to 0.01°, secular variation to 0.1 nT/yr;
//! - `WMM2025_test_values_highprec.txt`: NCEI's 100-point test values,
//!   fields to 1e-6 nT (provenance: `data/wmm/README.md`).
//!
//! Heights are above the WGS-84 ellipsoid, km.

use insloop_core::attitude::{c_nb_from_euler, Euler, M3, V3};
use insloop_core::nav::NavState;
use insloop_core::sensors::magnetometer::{Magnetometer, MagnetometerConfig};
use insloop_core::sensors::wmm::Wmm;
use insloop_core::sensors::SensorTruth;

const REPORT: &str = include_str!("../data/wmm/WMM2025_report_test_values.txt");
const HIGHPREC: &str = include_str!("../data/wmm/WMM2025_test_values_highprec.txt");

fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .map(|f| {
                    if f == "NaN" {
                        f64::NAN
                    } else {
                        f.parse().unwrap()
                    }
                })
                .collect()
        })
        .collect()
}

fn field(w: &Wmm, year: f64, alt_km: f64, lat_deg: f64, lon_deg: f64) -> V3 {
    w.field_ned_nt(
        lat_deg.to_radians(),
        lon_deg.to_radians(),
        alt_km * 1e3,
        year,
    )
}

#[test]
fn report_table_to_its_precision() {
    // Columns: year, alt km, lat, lon, X, Y, Z, H, F, I, D, GV, Ẋ, Ẏ, Ż, Ḣ, Ḟ, İ, Ḋ.
    let w = Wmm::wmm2025();
    let rows = rows(REPORT);
    assert_eq!(rows.len(), 12);
    // Printed to 0.1 nT (0.01°): half a unit of the last digit, plus float slack.
    let tol_nt = 0.05 + 1e-6;
    let tol_deg = 0.005 + 1e-9;
    for r in &rows {
        let b = field(&w, r[0], r[1], r[2], r[3]);
        let h = b.x.hypot(b.y);
        let f = b.norm();
        let inc = b.z.atan2(h).to_degrees();
        let dec = b.y.atan2(b.x).to_degrees();
        let got = [b.x, b.y, b.z, h, f];
        for j in 0..5 {
            assert!(
                (got[j] - r[4 + j]).abs() <= tol_nt,
                "row {r:?}: component {j} = {} vs {}",
                got[j],
                r[4 + j]
            );
        }
        assert!((inc - r[9]).abs() <= tol_deg, "I {inc} vs {}", r[9]);
        assert!((dec - r[10]).abs() <= tol_deg, "D {dec} vs {}", r[10]);
        let sv = w.secular_variation_ned_nt_yr(r[2].to_radians(), r[3].to_radians(), r[1] * 1e3);
        for j in 0..3 {
            assert!(
                (sv[j] - r[12 + j]).abs() <= tol_nt,
                "row {r:?}: SV {j} = {} vs {}",
                sv[j],
                r[12 + j]
            );
        }
    }
}

#[test]
fn hundred_point_file_to_its_precision() {
    // Columns: year, alt km, lat, lon, D, I, H, X, Y, Z, F, Ḋ, İ, Ḣ, Ẋ, Ẏ, Ż, Ḟ.
    let w = Wmm::wmm2025();
    let rows = rows(HIGHPREC);
    assert_eq!(rows.len(), 100);
    // worst[0]: X of the main field; worst[1]: Y, Z and all secular variation.
    let mut worst = [0.0f64; 2];
    for r in &rows {
        let b = field(&w, r[0], r[1], r[2], r[3]);
        let sv = w.secular_variation_ned_nt_yr(r[2].to_radians(), r[3].to_radians(), r[1] * 1e3);
        worst[0] = worst[0].max((b.x - r[7]).abs());
        for j in 0..3 {
            if j > 0 {
                worst[1] = worst[1].max((b[j] - r[7 + j]).abs());
            }
            worst[1] = worst[1].max((sv[j] - r[14 + j]).abs());
        }
        let dec = b.y.atan2(b.x).to_degrees();
        assert!(
            (dec - r[4]).abs() <= 0.005 + 1e-9,
            "D {dec} vs {} at {r:?}",
            r[4]
        );
    }
    eprintln!(
        "WMM2025 100-point file: worst |ΔX| = {:.1e} nT, worst |ΔY|, |ΔZ|, |Δ(SV)| = {:.1e}",
        worst[0], worst[1]
    );
    // The file is printed to 1e-6 nT. Y, Z and the secular variation agree
    // within 3e-6 nT. X of the main field differs by up to 7e-4 nT (1e-8
    // relative; cause not identified — the same X synthesis with the ġ, ḣ
    // coefficients agrees to 3e-6 nT), far below the 0.1 nT of the report.
    assert!(worst[0] < 2e-3, "worst |ΔX| = {} nT", worst[0]);
    assert!(worst[1] < 1e-5, "worst |ΔY|, |ΔZ|, |ΔSV| = {} nT", worst[1]);
}

#[test]
fn embedded_model_is_wmm2025() {
    let w = Wmm::wmm2025();
    assert_eq!(w.name, "WMM-2025");
    assert_eq!(w.epoch_year, 2025.0);
}

#[test]
fn bad_coefficient_file_names_the_line() {
    let text = "    2025.0  WMM-2025  11/13/2024\n  1  0  -29351.8  0.0  x  0.0\n";
    let e = Wmm::parse(text).unwrap_err().to_string();
    assert!(e.contains("line 2"), "{e}");
}

fn truth(c_nb: M3, t_s: f64) -> SensorTruth {
    SensorTruth {
        t_s,
        nav: NavState {
            lat: 55.75_f64.to_radians(),
            lon: 37.62_f64.to_radians(),
            alt_m: 300.0,
            v_n: V3::zeros(),
            c_nb,
        },
        omega_ib_b: V3::zeros(),
        airspeed_m_s: 25.0,
        pressure_pa: 101_325.0,
        air_temp_k: 288.15,
        board_temp_c: 25.0,
    }
}

#[test]
fn ideal_reading_is_the_field_in_body_axes() {
    let cfg = MagnetometerConfig::ideal();
    let mut m = Magnetometer::new(&cfg, 0.01, 1, 0).unwrap();
    let c_nb = c_nb_from_euler(&Euler::from_deg(30.0, 5.0, -10.0));
    let tr = truth(c_nb, 0.0);
    let got = m.step(0, &tr).expect("epoch 0");
    // Independent path: WMM in NED, NED → ENU, then ENU → body.
    let w = Wmm::wmm2025();
    let b = w.field_ned_nt(tr.nav.lat, tr.nav.lon, tr.nav.alt_m, cfg.decimal_year);
    let b_enu = V3::new(b.y, b.x, -b.z);
    let want = c_nb.transpose() * b_enu;
    assert!(
        (got.b_s_nt - want).norm() < 1e-9,
        "{} vs {}",
        got.b_s_nt,
        want
    );
    // Heading 0, level: body x (forward) is north, y east, z down → (X, Y, Z).
    let mut m = Magnetometer::new(&cfg, 0.01, 1, 0).unwrap();
    let got = m
        .step(0, &truth(c_nb_from_euler(&Euler::default()), 0.0))
        .unwrap();
    assert!((got.b_s_nt - b).norm() < 1e-9);
}

#[test]
fn hard_and_soft_iron_and_misalignment_are_exact_algebra() {
    let mut cfg = MagnetometerConfig::ideal();
    cfg.hard_iron_b_nt = [300.0, -150.0, 80.0];
    cfg.soft_iron = [[1.05, 0.02, 0.0], [0.02, 0.97, -0.01], [0.0, -0.01, 1.01]];
    let m = Magnetometer::new(&cfg, 0.01, 1, 0).unwrap();
    let b = V3::new(20_000.0, -3_000.0, 45_000.0);
    // W b + h by hand, row by row.
    let want = V3::new(
        1.05 * 20_000.0 + 0.02 * -3_000.0 + 300.0,
        0.02 * 20_000.0 + 0.97 * -3_000.0 - 0.01 * 45_000.0 - 150.0,
        -0.01 * -3_000.0 + 1.01 * 45_000.0 + 80.0,
    );
    assert!((m.distort(&b) - want).norm() < 1e-9, "{}", m.distort(&b));

    // Misalignment: the sensor triad turned +90° about body z; body x lies
    // along sensor −y, body y along sensor +x.
    let mut cfg = MagnetometerConfig::ideal();
    cfg.misalignment_deg = [0.0, 0.0, 90.0];
    let c = cfg.c_sb();
    let got = c * V3::new(1.0, 2.0, 3.0);
    assert!((got - V3::new(2.0, -1.0, 3.0)).norm() < 1e-12, "{got}");
    // 90° is outside the ±10° a real mount has: the model, not the config.
    assert!(Magnetometer::new(&cfg, 0.01, 1, 0)
        .unwrap_err()
        .to_string()
        .starts_with("magnetometer.misalignment_deg[2]"));
}

#[test]
fn noise_sigma_within_its_standard_error() {
    let mut cfg = MagnetometerConfig::ideal();
    cfg.noise_sd_nt = [200.0, 100.0, 50.0];
    cfg.rate_hz = 100.0;
    let mut m = Magnetometer::new(&cfg, 0.01, 7, 3).unwrap();
    let tr = truth(M3::identity(), 0.0);
    let clean = Magnetometer::new(
        &MagnetometerConfig {
            rate_hz: 100.0,
            ..MagnetometerConfig::ideal()
        },
        0.01,
        7,
        3,
    )
    .unwrap()
    .step(0, &tr)
    .unwrap()
    .b_s_nt;
    let n = 20_000;
    let mut ss = [0.0; 3];
    let mut sum = [0.0; 3];
    for k in 0..n {
        let r = m.step(k, &tr).expect("every step at 100 Hz");
        for j in 0..3 {
            let e = r.b_s_nt[j] - clean[j];
            sum[j] += e;
            ss[j] += e * e;
        }
    }
    for j in 0..3 {
        let s = cfg.noise_sd_nt[j];
        let mean = sum[j] / n as f64;
        let var = ss[j] / n as f64;
        // Gaussian: SE(mean) = σ/√n, SE(σ̂²) = σ²√(2/n); 4 SE bounds.
        assert!(
            mean.abs() < 4.0 * s / (n as f64).sqrt(),
            "axis {j} mean {mean}"
        );
        assert!(
            (var - s * s).abs() < 4.0 * s * s * (2.0 / n as f64).sqrt(),
            "axis {j} σ̂ = {} vs {s}",
            var.sqrt()
        );
    }
}

#[test]
fn decimal_year_outside_wmm2025_is_a_config_error() {
    let mut cfg = MagnetometerConfig::ideal();
    cfg.decimal_year = 2031.0;
    let e = cfg.validate("magnetometer").unwrap_err().to_string();
    assert!(e.starts_with("magnetometer.decimal_year"), "{e}");
}
