//! GNSS receiver model tests: timing, Gauss–Markov statistics against theory,
//! outages, dropouts, lever arm.

use insloop_core::attitude::{c_nb_from_euler, Euler, V3};
use insloop_core::earth::{Earth, OMEGA_IE};
use insloop_core::nav::NavState;
use insloop_core::sensors::gnss::{Gnss, GnssConfig, GnssMeasurement};
use insloop_core::sensors::SensorTruth;

fn truth_at(k: u64, dt: f64) -> SensorTruth {
    SensorTruth {
        t_s: k as f64 * dt,
        nav: NavState {
            lat: 45.0_f64.to_radians(),
            lon: 30.0_f64.to_radians(),
            alt_m: 500.0,
            v_n: V3::new(10.0, 5.0, -1.0),
            c_nb: c_nb_from_euler(&Euler::from_deg(90.0, 0.0, 0.0)),
        },
        omega_ib_b: V3::zeros(),
        airspeed_m_s: 25.0,
        pressure_pa: 95_000.0,
        air_temp_k: 285.0,
        board_temp_c: 30.0,
    }
}

/// Position error of a fix, m, [E, N, U], against the truth it was sampled from
/// (the inverse of the receiver's metres → radians with the same WGS-84 radii).
fn pos_err(m: &GnssMeasurement, tr: &SensorTruth) -> [f64; 3] {
    let n = &tr.nav;
    Earth::wgs84().enu_offset_m(m.lat, m.lon, m.alt_m, n.lat, n.lon, n.alt_m)
}

#[test]
fn rate_and_latency_are_exact() {
    for &(dt, rate, latency, lat_steps) in &[
        (0.01, 5.0, 0.1, 10u64),
        (0.005, 20.0, 0.05, 10),
        (0.01, 1.0, 0.0, 0),
    ] {
        let cfg = GnssConfig {
            rate_hz: rate,
            latency_s: latency,
            ..GnssConfig::ideal()
        };
        let mut g = Gnss::new(&cfg, dt, 1, 0).unwrap();
        let period = (1.0 / (rate * dt)).round() as u64;
        let n_steps = 20 * period;
        let mut got = Vec::new();
        for k in 0..n_steps {
            if let Some(m) = g.step(k, &truth_at(k, dt)) {
                got.push((k, m.t_valid_s));
            }
        }
        let want: Vec<(u64, f64)> = (0..20)
            .map(|i| (i * period + lat_steps, (i * period) as f64 * dt))
            .filter(|(k, _)| *k < n_steps)
            .collect();
        assert_eq!(got.len(), want.len(), "dt {dt}, {rate} Hz");
        for ((k, t), (kw, tw)) in got.iter().zip(&want) {
            assert_eq!(k, kw, "delivery step, dt {dt}, {rate} Hz");
            assert!((t - tw).abs() < 1e-12, "t_valid {t} vs {tw}");
        }
    }
}

#[test]
fn ideal_fix_is_the_truth_and_carries_its_sigmas() {
    let dt = 0.01;
    let mut g = Gnss::new(&GnssConfig::ideal(), dt, 1, 0).unwrap();
    let tr = truth_at(0, dt);
    let m = g.step(0, &tr).unwrap();
    assert_eq!(
        (m.lat, m.lon, m.alt_m),
        (tr.nav.lat, tr.nav.lon, tr.nav.alt_m)
    );
    assert_eq!(m.v_n, tr.nav.v_n);
    let cfg = GnssConfig::standard();
    let mut g = Gnss::new(&cfg, dt, 1, 0).unwrap();
    let m = (0..100).find_map(|k| g.step(k, &truth_at(k, dt))).unwrap();
    for j in 0..3 {
        let want = (cfg.pos_gm_sd_m[j].powi(2) + cfg.pos_white_sd_m[j].powi(2)).sqrt();
        assert!((m.pos_sd_m[j] - want).abs() < 1e-12);
        assert_eq!(m.vel_sd_m_s[j], cfg.vel_white_sd_m_s[j]);
    }
}

#[test]
fn gauss_markov_variance_and_autocorrelation_match_theory() {
    // Across independent runs (run index = sample), at a fixed epoch and a fixed
    // lag: Var x = σ², corr(x_i, x_{i+L}) = exp(−L·T/τ) (first-order
    // Gauss–Markov; Brown & Hwang 4th ed. ch. 2). Standard errors for n samples:
    // SE(σ̂²) = σ²√(2/n); SE(ρ̂) = (1 − ρ²)/√n (Fisher); bounds 4 SE.
    let dt = 0.1;
    let cfg = GnssConfig {
        rate_hz: 1.0,
        latency_s: 0.0,
        pos_gm_sd_m: [2.0, 3.0, 5.0],
        pos_gm_tau_s: [50.0, 100.0, 200.0],
        pos_white_sd_m: [0.0; 3],
        ..GnssConfig::ideal()
    };
    let (i0, lag) = (5usize, 20usize);
    let runs = 4000;
    let mut a = vec![[0.0; 3]; runs];
    let mut b = vec![[0.0; 3]; runs];
    for run in 0..runs {
        let mut g = Gnss::new(&cfg, dt, 42, run as u64).unwrap();
        let mut epoch = 0;
        for k in 0..=((i0 + lag) as u64 * 10) {
            let tr = truth_at(k, dt);
            if let Some(m) = g.step(k, &tr) {
                if epoch == i0 {
                    a[run] = pos_err(&m, &tr);
                }
                if epoch == i0 + lag {
                    b[run] = pos_err(&m, &tr);
                }
                epoch += 1;
            }
        }
    }
    let n = runs as f64;
    for j in 0..3 {
        let s2 = cfg.pos_gm_sd_m[j].powi(2);
        let rho = (-(lag as f64) / cfg.pos_gm_tau_s[j]).exp();
        let (mut saa, mut sbb, mut sab, mut sa, mut sb) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for r in 0..runs {
            saa += a[r][j] * a[r][j];
            sbb += b[r][j] * b[r][j];
            sab += a[r][j] * b[r][j];
            sa += a[r][j];
            sb += b[r][j];
        }
        let (ma, mb) = (sa / n, sb / n);
        let va = saa / n - ma * ma;
        let vb = sbb / n - mb * mb;
        let r_hat = (sab / n - ma * mb) / (va * vb).sqrt();
        let se_var = s2 * (2.0 / n).sqrt();
        assert!((va - s2).abs() < 4.0 * se_var, "axis {j}: var {va} vs {s2}");
        assert!((vb - s2).abs() < 4.0 * se_var, "axis {j}: var {vb} vs {s2}");
        let se_r = (1.0 - rho * rho) / n.sqrt();
        assert!(
            (r_hat - rho).abs() < 4.0 * se_r,
            "axis {j}: ρ̂ {r_hat} vs {rho} (±{se_r})"
        );
    }
}

#[test]
fn outages_give_none_and_leave_other_epochs_unchanged() {
    let dt = 0.01;
    let plain = GnssConfig::standard();
    let cfg = GnssConfig {
        outages_s: vec![[10.0, 20.0], [30.0, 30.5]],
        ..plain.clone()
    };
    let mut g = Gnss::new(&cfg, dt, 3, 1).unwrap();
    let mut h = Gnss::new(&plain, dt, 3, 1).unwrap();
    let lat_steps = (plain.latency_s / dt).round() as u64;
    let (mut inside, mut outside) = (0, 0);
    for k in 0..4000u64 {
        let tr = truth_at(k, dt);
        let a = g.step(k, &tr);
        let b = h.step(k, &tr).map(|m| (m.lat, m.lon, m.alt_m, m.v_n));
        // Epochs are sampled every 20 steps; availability is that of the last one.
        if k.is_multiple_of(20) {
            let t = tr.t_s;
            let out = (10.0..20.0).contains(&t) || (30.0..30.5).contains(&t);
            assert_eq!(g.available(), !out, "t = {t}");
        }
        if k >= lat_steps && (k - lat_steps).is_multiple_of(20) {
            let tv = (k - lat_steps) as f64 * dt;
            if (10.0..20.0).contains(&tv) || (30.0..30.5).contains(&tv) {
                assert!(a.is_none(), "fix inside an outage at t_valid = {tv}");
                inside += 1;
            } else {
                let a = a.expect("fix outside the outages");
                assert_eq!(Some((a.lat, a.lon, a.alt_m, a.v_n)), b, "t_valid = {tv}");
                outside += 1;
            }
        } else {
            assert!(a.is_none());
        }
    }
    assert_eq!(inside, 50 + 3);
    assert!(outside > 100);
}

#[test]
fn dropout_fraction_within_binomial_bounds() {
    let dt = 0.05;
    let p = 0.2;
    let cfg = GnssConfig {
        rate_hz: 20.0,
        dropout_probability: p,
        ..GnssConfig::ideal()
    };
    let mut g = Gnss::new(&cfg, dt, 9, 0).unwrap();
    let n = 20_000u64;
    let mut lost = 0u64;
    for k in 0..n {
        if g.step(k, &truth_at(k, dt)).is_none() {
            lost += 1;
            assert!(!g.available());
        }
    }
    // Binomial(n, p): SD of the fraction √(p(1 − p)/n); bound 4 SD.
    let frac = lost as f64 / n as f64;
    let sd = (p * (1.0 - p) / n as f64).sqrt();
    assert!(
        (frac - p).abs() < 4.0 * sd,
        "dropout fraction {frac} vs {p} ± {sd}"
    );
}

#[test]
fn lever_arm_against_a_hand_computed_case() {
    // Heading 90° (nose east), level: body forward = East, right = South,
    // down = Down. Antenna r^b = (1, 0, −0.5) m (1 m forward, 0.5 m up):
    // C_nb r^b = (E 1, N 0, U 0.5). Yaw rate ω_ib^b = (0, 0, 0.1) rad/s:
    // ω × r = (0, 0.1, 0) in FRD = 0.1 m/s to the right = (0, −0.1, 0) ENU.
    // Earth rate ω_ie^n = Ω(0, cos φ, sin φ): ω_ie × (1, 0, 0.5) =
    // Ω(0.5 cos φ, sin φ, −cos φ), subtracted.
    let dt = 0.01;
    let cfg = GnssConfig {
        lever_arm_b_m: [1.0, 0.0, -0.5],
        ..GnssConfig::ideal()
    };
    let mut g = Gnss::new(&cfg, dt, 1, 0).unwrap();
    let mut tr = truth_at(0, dt);
    tr.omega_ib_b = V3::new(0.0, 0.0, 0.1);
    let m = g.step(0, &tr).unwrap();
    let (s, c) = tr.nav.lat.sin_cos();
    let w = OMEGA_IE;
    let v_want = tr.nav.v_n + V3::new(0.0, -0.1, 0.0) - V3::new(0.5 * w * c, w * s, -w * c);
    assert!((m.v_n - v_want).norm() < 1e-12, "{} vs {}", m.v_n, v_want);
    let d = pos_err(&m, &tr);
    assert!(
        (d[0] - 1.0).abs() < 1e-9 && d[1].abs() < 1e-9 && (d[2] - 0.5).abs() < 1e-12,
        "{d:?}"
    );
}

#[test]
fn same_seed_same_fixes_other_run_other_fixes() {
    let dt = 0.01;
    let cfg = GnssConfig::standard();
    let collect = |run: u64| -> Vec<f64> {
        let mut g = Gnss::new(&cfg, dt, 5, run).unwrap();
        (0..1000)
            .filter_map(|k| g.step(k, &truth_at(k, dt)))
            .map(|m| m.lat)
            .collect()
    };
    assert_eq!(collect(0), collect(0));
    assert_ne!(collect(0), collect(1));
}

#[test]
fn bad_config_names_the_key() {
    let cfg = GnssConfig {
        outages_s: vec![[1.0, 2.0], [5.0, 4.0]],
        ..GnssConfig::standard()
    };
    let e = Gnss::new(&cfg, 0.01, 1, 0).unwrap_err().to_string();
    assert!(e.starts_with("gnss.outages_s[1]"), "{e}");
    let cfg = GnssConfig {
        rate_hz: 50.0,
        ..GnssConfig::standard()
    };
    assert!(cfg
        .validate("gnss")
        .unwrap_err()
        .to_string()
        .starts_with("gnss.rate_hz"));
    let cfg = GnssConfig {
        pos_gm_tau_s: [100.0, 0.0, 100.0],
        ..GnssConfig::standard()
    };
    assert!(cfg
        .validate("gnss")
        .unwrap_err()
        .to_string()
        .starts_with("gnss.pos_gm_tau_s[1]"));
    let e = toml::from_str::<GnssConfig>("rate_hz = 5.0\nrate = 4.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `rate`"), "{e}");
    let cfg: GnssConfig = toml::from_str("outages_s = [[10.0, 20.0]]\n").unwrap();
    assert_eq!(cfg.rate_hz, GnssConfig::standard().rate_hz);
    assert!(GnssConfig::preset("rtk").is_ok());
    assert!(GnssConfig::preset("nope")
        .unwrap_err()
        .to_string()
        .contains("known: ideal, standard, rtk"));
}
