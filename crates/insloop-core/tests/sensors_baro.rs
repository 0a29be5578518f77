//! Barometer model tests: standard and non-standard days against the
//! U.S. Standard Atmosphere 1976, lag, noise, quantisation, temperature error.

use insloop_core::attitude::{M3, V3};
use insloop_core::environment::atmosphere::{Isa, G0, R0_M, R_AIR, T0_K};
use insloop_core::nav::NavState;
use insloop_core::sensors::baro::{
    altitude_per_pascal_m, isa_offset_day_pressure_pa, pressure_altitude_m, Baro, BaroConfig,
};
use insloop_core::sensors::SensorTruth;

fn truth(k: u64, dt: f64, pressure_pa: f64, board_temp_c: f64) -> SensorTruth {
    SensorTruth {
        t_s: k as f64 * dt,
        nav: NavState {
            lat: 0.9,
            lon: 0.5,
            alt_m: 1000.0,
            v_n: V3::zeros(),
            c_nb: M3::identity(),
        },
        omega_ib_b: V3::zeros(),
        airspeed_m_s: 25.0,
        pressure_pa,
        air_temp_k: 281.65,
        board_temp_c,
    }
}

fn ideal_every_step() -> BaroConfig {
    BaroConfig {
        rate_hz: 100.0,
        ..BaroConfig::ideal()
    }
}

#[test]
fn standard_day_pressure_altitude_is_the_true_height() {
    let isa = Isa {
        temperature_offset_k: 0.0,
    };
    let dt = 0.01;
    for &h in &[-300.0, 0.0, 500.0, 1000.0, 3000.0, 8000.0, 10_900.0] {
        let p = isa.sample(h).pressure_pa;
        let mut b = Baro::new(&ideal_every_step(), dt, 1, 0).unwrap();
        let m = b.step(0, &truth(0, dt, p, 25.0)).unwrap();
        assert_eq!(m.pressure_pa, p);
        assert!(
            (m.pressure_alt_m - h).abs() < 1e-6,
            "h {h}: {}",
            m.pressure_alt_m
        );
    }
}

/// Hydrostatic pressure at `z_m` of an ISA + ΔT column by RK4 on
/// dp/dz = −p g(z)/(R (T_std(z) + ΔT)), g(z) = g0 (r0/(r0 + z))² (the gravity
/// behind the geopotential H = r0 z/(r0 + z), USSA 1976 eq. 18), from P0 at z = 0.
fn hydrostatic_pa(z_m: f64, dt_k: f64) -> f64 {
    let f = |z: f64, p: f64| {
        let g = G0 * (R0_M / (R0_M + z)).powi(2);
        -p * g / (R_AIR * (Isa::standard_temperature_k(z) + dt_k))
    };
    let n = 2000;
    let h = z_m / n as f64;
    let mut p = 101_325.0;
    for i in 0..n {
        let z = i as f64 * h;
        let k1 = f(z, p);
        let k2 = f(z + h / 2.0, p + h / 2.0 * k1);
        let k3 = f(z + h / 2.0, p + h / 2.0 * k2);
        let k4 = f(z + h, p + h * k3);
        p += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    p
}

#[test]
fn offset_day_pressure_is_hydrostatic() {
    for &(z, dt_k) in &[(1000.0, 10.0), (3000.0, -15.0), (500.0, 0.0)] {
        let p = isa_offset_day_pressure_pa(z, dt_k);
        let q = hydrostatic_pa(z, dt_k);
        assert!(((p - q) / q).abs() < 1e-9, "z {z}, ΔT {dt_k}: {p} vs {q}");
    }
    // With ΔT = 0 it is the standard atmosphere.
    let isa = Isa {
        temperature_offset_k: 0.0,
    };
    assert!(
        (isa_offset_day_pressure_pa(2000.0, 0.0) - isa.sample(2000.0).pressure_pa).abs() < 1e-8
    );
}

#[test]
fn warm_day_pressure_altitude_error_matches_the_analytic_result() {
    // ISA + ΔT with standard sea-level pressure: (T0 + L H_p)/T0 =
    // (T0 + ΔT + L H)/(T0 + ΔT), so H_p = H T0/(T0 + ΔT) in geopotential
    // metres: the altimeter reads low on a warm day, ≈ 3.4 % at +10 K
    // (the "4 % per 10 °C" rule of altimetry).
    let dt = 0.01;
    for &(z, dt_k) in &[(1000.0, 10.0), (1000.0, -20.0), (2500.0, 15.0)] {
        let p = isa_offset_day_pressure_pa(z, dt_k);
        let mut b = Baro::new(&ideal_every_step(), dt, 1, 0).unwrap();
        let m = b.step(0, &truth(0, dt, p, 25.0)).unwrap();
        let h = R0_M * z / (R0_M + z);
        let hp = h * T0_K / (T0_K + dt_k);
        let zp = R0_M * hp / (R0_M - hp);
        assert!(
            (m.pressure_alt_m - zp).abs() < 1e-6,
            "z {z}, ΔT {dt_k}: {} vs {zp}",
            m.pressure_alt_m
        );
        if z == 1000.0 && dt_k == 10.0 {
            // 1000 m at ISA + 10 K reads 966.5 m.
            assert!(
                (m.pressure_alt_m - 966.5).abs() < 0.1,
                "{}",
                m.pressure_alt_m
            );
        }
    }
}

#[test]
fn lag_step_response_is_first_order() {
    // y_k = y_{k−1} + (1 − e^{−Δt/τ})(p_k − y_{k−1}): after a step of the truth
    // at K, y_{K+n} = p1 + (p0 − p1) e^{−(n+1)Δt/τ} exactly.
    let dt = 0.01;
    let tau = 0.5;
    let cfg = BaroConfig {
        lag_tau_s: tau,
        ..ideal_every_step()
    };
    let mut b = Baro::new(&cfg, dt, 1, 0).unwrap();
    let (p0, p1, kstep) = (95_000.0, 94_000.0, 50u64);
    for k in 0..300u64 {
        let p = if k < kstep { p0 } else { p1 };
        let m = b.step(k, &truth(k, dt, p, 25.0)).unwrap();
        let want = if k < kstep {
            p0
        } else {
            p1 + (p0 - p1) * (-((k - kstep + 1) as f64) * dt / tau).exp()
        };
        assert!(
            (m.pressure_pa - want).abs() < 1e-6,
            "k {k}: {} vs {want}",
            m.pressure_pa
        );
    }
}

#[test]
fn noise_sigma_within_its_standard_error() {
    let dt = 0.01;
    let s = 2.0;
    let cfg = BaroConfig {
        noise_sd_pa: s,
        ..ideal_every_step()
    };
    let mut b = Baro::new(&cfg, dt, 11, 2).unwrap();
    let n = 20_000;
    let (mut sum, mut ss) = (0.0, 0.0);
    for k in 0..n {
        let e = b
            .step(k, &truth(k, dt, 90_000.0, 25.0))
            .unwrap()
            .pressure_pa
            - 90_000.0;
        sum += e;
        ss += e * e;
    }
    let nf = n as f64;
    // SE(mean) = σ/√n, SE(σ̂²) = σ²√(2/n); 4 SE.
    assert!((sum / nf).abs() < 4.0 * s / nf.sqrt());
    assert!(
        (ss / nf - s * s).abs() < 4.0 * s * s * (2.0 / nf).sqrt(),
        "σ̂ {}",
        (ss / nf).sqrt()
    );
}

#[test]
fn quantisation_step_and_its_error() {
    // No noise, a slow ramp across many steps q: every output is a multiple of
    // q, the error is within ±q/2, and its variance is that of a uniform
    // error, q²/12 (the ramp visits the quantum evenly).
    let dt = 0.01;
    let q = 1.0;
    let cfg = BaroConfig {
        quantisation_pa: q,
        ..ideal_every_step()
    };
    let mut b = Baro::new(&cfg, dt, 1, 0).unwrap();
    let n = 10_000;
    let mut ss = 0.0;
    for k in 0..n {
        let p = 95_000.0 + 0.0137 * k as f64;
        let m = b.step(k, &truth(k, dt, p, 25.0)).unwrap();
        let r = m.pressure_pa / q;
        assert!(
            (r - r.round()).abs() < 1e-9,
            "{} is not a multiple of {q}",
            m.pressure_pa
        );
        let e = m.pressure_pa - p;
        assert!(e.abs() <= q / 2.0 + 1e-9);
        ss += e * e;
    }
    let var = ss / n as f64;
    assert!(
        (var - q * q / 12.0).abs() < 0.02 * q * q / 12.0,
        "var {var}"
    );
    // The measurement's own σ is q/√12 here.
    let m = Baro::new(&cfg, dt, 1, 0)
        .unwrap()
        .step(0, &truth(0, dt, 95_000.0, 25.0))
        .unwrap();
    assert!((m.pressure_sd_pa - q / 12f64.sqrt()).abs() < 1e-12);
}

#[test]
fn temperature_coefficient_and_bias() {
    let dt = 0.01;
    let cfg = BaroConfig {
        temp_coeff_pa_per_c: 1.5,
        bias_pa: -20.0,
        ..ideal_every_step()
    };
    let mut b = Baro::new(&cfg, dt, 1, 0).unwrap();
    // 45 °C board, 25 °C reference: +1.5 · 20 = +30 Pa, bias −20 Pa.
    let m = b.step(0, &truth(0, dt, 90_000.0, 45.0)).unwrap();
    assert!((m.pressure_pa - 90_010.0).abs() < 1e-9, "{}", m.pressure_pa);

    // Per-run bias draws: mean 0, SD bias_sd_pa across runs (4 SE).
    let cfg = BaroConfig {
        bias_sd_pa: 50.0,
        ..ideal_every_step()
    };
    let runs = 4000;
    let (mut sum, mut ss) = (0.0, 0.0);
    for run in 0..runs {
        let mut b = Baro::new(&cfg, dt, 3, run).unwrap();
        let e0 = b
            .step(0, &truth(0, dt, 90_000.0, 25.0))
            .unwrap()
            .pressure_pa
            - 90_000.0;
        let e1 = b
            .step(1, &truth(1, dt, 90_000.0, 25.0))
            .unwrap()
            .pressure_pa
            - 90_000.0;
        assert_eq!(e0, e1, "bias is constant within a run");
        assert!((e0 - b.bias_pa()).abs() < 1e-9);
        sum += e0;
        ss += e0 * e0;
    }
    let n = runs as f64;
    assert!((sum / n).abs() < 4.0 * 50.0 / n.sqrt());
    assert!((ss / n - 2500.0).abs() < 4.0 * 2500.0 * (2.0 / n).sqrt());
}

#[test]
fn rate_latency_and_altitude_sigma() {
    let dt = 0.01;
    let cfg = BaroConfig::ms5611(); // 50 Hz, 0.01 s
    let mut b = Baro::new(&cfg, dt, 1, 0).unwrap();
    let p = Isa {
        temperature_offset_k: 0.0,
    }
    .sample(800.0)
    .pressure_pa;
    let got: Vec<(u64, f64)> = (0..100u64)
        .filter_map(|k| b.step(k, &truth(k, dt, p, 25.0)).map(|m| (k, m.t_valid_s)))
        .collect();
    assert_eq!(got.len(), 50);
    for (i, (k, t)) in got.iter().enumerate() {
        assert_eq!(*k, 2 * i as u64 + 1);
        assert!((t - 2.0 * i as f64 * dt).abs() < 1e-12);
    }
    // |dH/dp| against a central difference of the inverse.
    let d = (pressure_altitude_m(p - 1.0) - pressure_altitude_m(p + 1.0)) / 2.0;
    assert!(
        (altitude_per_pascal_m(p) - d).abs() < 1e-3 * d,
        "{} vs {d}",
        altitude_per_pascal_m(p)
    );
}

#[test]
fn bad_config_names_the_key() {
    let cfg = BaroConfig {
        noise_sd_pa: -1.0,
        ..BaroConfig::ms5611()
    };
    let e = Baro::new(&cfg, 0.01, 1, 0).unwrap_err().to_string();
    assert!(e.starts_with("baro.noise_sd_pa"), "{e}");
    let cfg = BaroConfig {
        rate_hz: 200.0,
        ..BaroConfig::ms5611()
    };
    let e = Baro::new(&cfg, 0.01, 1, 0).unwrap_err().to_string();
    assert!(
        e.starts_with("baro.rate_hz") && e.contains("faster than the IMU"),
        "{e}"
    );
    let e = toml::from_str::<BaroConfig>("noise_pa = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `noise_pa`"), "{e}");
    assert!(BaroConfig::preset("bmp388").is_ok());
    assert!(BaroConfig::preset("x")
        .unwrap_err()
        .to_string()
        .starts_with("baro.preset"));
}
