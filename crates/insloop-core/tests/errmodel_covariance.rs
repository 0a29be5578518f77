//! Covariance propagation of the error model against closed-form error
//! responses of a stationary INS, and the Van Loan Q_d against the
//! closed-form growth of white-noise-driven states.
//!
//! Formulas: Titterton & Weston, *Strapdown Inertial Navigation Technology*
//! 2nd ed., §12.3 (single-channel model with the Earth rate neglected):
//! accelerometer bias b → δN = b·R/g·(1 − cos ω_s t); gyro drift ε →
//! δN = −R·ε·(t − sin(ω_s t)/ω_s); ω_s = √(g/R); §12.3.4 vertical channel:
//! δh = b/κ²·(cosh κt − 1), κ² = −∂g/∂h ≈ 2g/R. For a covariance the same
//! relations hold for the standard deviations (linear map of one random
//! variable). White noise of PSD N² integrated once: σ² = N² t (IEEE Std 952
//! Annex C, angle random walk); a random walk of PSD K² integrated once more:
//! σ² = K² t³/3; a Gauss–Markov state from zero: σ²(1 − e^{−2t/τ}) (Groves 2nd
//! ed. §B.4.3). To isolate one channel, the Earth rate is set to zero (the
//! textbook's assumption); at the equator the heading error is then decoupled.

use insloop_core::attitude::{c_nb_from_euler, Euler, V3};
use insloop_core::earth::Earth;
use insloop_core::errmodel::{
    discretise, transition, Budget, ErrorModel, MarkovTriad, Sample, SensorNoise, Source, ATT, BA,
    BG, POS, VEL,
};
use insloop_core::nav::NavState;
use insloop_core::trajectory::{ideal_imu, KinematicPoint};
use nalgebra::DMatrix;

/// Stationary, level, heading north at latitude `lat_deg`; Earth rate zero.
fn at_rest(lat_deg: f64) -> (Earth, Sample) {
    let mut earth = Earth::krasovsky();
    earth.omega_ie = 0.0;
    let c_nb = c_nb_from_euler(&Euler::from_deg(0.0, 0.0, 0.0));
    let p = KinematicPoint {
        lat: lat_deg.to_radians(),
        lon: 0.3,
        alt_m: 0.0,
        v_n: V3::zeros(),
        a_n: V3::zeros(),
        c_nb,
        omega_nb_b: V3::zeros(),
    };
    let (w, f) = ideal_imu(&earth, &p);
    let nav = NavState {
        lat: p.lat,
        lon: p.lon,
        alt_m: 0.0,
        v_n: V3::zeros(),
        c_nb,
    };
    (
        earth,
        Sample {
            nav,
            f_b: f,
            omega_ib_b: w,
        },
    )
}

/// σ of state `i` every `every` steps of `dt` for `steps` steps, from P0.
fn sigma_series(
    model: &ErrorModel,
    earth: &Earth,
    s: &Sample,
    p0: DMatrix<f64>,
    dt: f64,
    steps: usize,
    i: usize,
) -> Vec<(f64, f64)> {
    let f = model.system_matrix(earth, &s.nav, &s.f_b, &s.omega_ib_b);
    let (phi, qd) = discretise(&f, &model.q_continuous(&s.nav), dt);
    let mut p = p0;
    let mut out = Vec::new();
    for k in 1..=steps {
        p = &phi * &p * phi.transpose() + &qd;
        out.push((k as f64 * dt, p[(i, i)].sqrt()));
    }
    out
}

#[test]
fn accelerometer_bias_gives_the_schuler_oscillation() {
    let (earth, s) = at_rest(45.0);
    let model = ErrorModel::default();
    let (rho1, _) = earth.radii(s.nav.lat);
    let g = earth.gravity(s.nav.lat, 0.0);
    let ws = (g / rho1).sqrt();
    let sb = 100e-6 * 9.806_65; // 100 µg on the north (body x) accelerometer
    let mut p0 = DMatrix::zeros(model.dim(), model.dim());
    p0[(BA, BA)] = sb * sb;
    let peak = 2.0 * sb * rho1 / g;
    let mut worst: f64 = 0.0;
    for (t, sn) in sigma_series(&model, &earth, &s, p0, 10.0, 1000, POS + 1) {
        let want = sb * rho1 / g * (1.0 - (ws * t).cos());
        worst = worst.max((sn - want).abs() / peak);
    }
    println!("Schuler accel: peak {peak:.1} m, worst |σ − formula|/peak {worst:.2e}");
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn gyro_drift_gives_the_schuler_ramp() {
    let (earth, s) = at_rest(45.0);
    let model = ErrorModel::default();
    let (rho1, _) = earth.radii(s.nav.lat);
    let g = earth.gravity(s.nav.lat, 0.0);
    let ws = (g / rho1).sqrt();
    let se = 0.01f64.to_radians() / 3600.0; // 0.01 °/h on the east (body y) gyro
    let mut p0 = DMatrix::zeros(model.dim(), model.dim());
    p0[(BG + 1, BG + 1)] = se * se;
    let mut worst: f64 = 0.0;
    let series = sigma_series(&model, &earth, &s, p0, 10.0, 1000, POS + 1);
    for &(t, sn) in &series {
        let want = rho1 * se * (t - (ws * t).sin() / ws);
        worst = worst.max((sn - want).abs() / want.max(1.0));
    }
    println!(
        "Schuler gyro: σ_N(10⁴ s) = {:.1} m, worst rel. {worst:.2e}",
        series[999].1
    );
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn vertical_channel_diverges_with_kappa_from_the_gravity_model() {
    let (earth, s) = at_rest(45.0);
    let model = ErrorModel::default();
    let h = 1.0;
    let kappa2 = -(earth.gravity(s.nav.lat, h) - earth.gravity(s.nav.lat, -h)) / (2.0 * h);
    let (rho1, rho2) = earth.radii(s.nav.lat);
    let g = earth.gravity(s.nav.lat, 0.0);
    // κ² ≈ 2g/R (T&W §12.3.4) with R the mean radius √(ρ1ρ2): within 1 %.
    assert!((kappa2 / (2.0 * g / (rho1 * rho2).sqrt()) - 1.0).abs() < 0.01);
    let k = kappa2.sqrt();
    let sb = 100e-6 * 9.806_65; // body z (down) accelerometer
    let mut p0 = DMatrix::zeros(model.dim(), model.dim());
    p0[(BA + 2, BA + 2)] = sb * sb;
    for (t, su) in sigma_series(&model, &earth, &s, p0, 10.0, 180, POS + 2) {
        let want = sb / kappa2 * ((k * t).cosh() - 1.0);
        assert!((su - want).abs() <= 1e-6 * want, "t {t}: {su} vs {want}");
    }
}

fn white_model(n_gyro: f64, k_gyro: f64) -> ErrorModel {
    ErrorModel::new(
        false,
        SensorNoise {
            white_psd: [0.0, 0.0, n_gyro * n_gyro],
            bias_rw_psd: [0.0, 0.0, k_gyro * k_gyro],
            markov: vec![],
        },
        SensorNoise::default(),
    )
}

#[test]
fn angle_random_walk_grows_as_n2_t_for_any_step() {
    // At the equator with Earth rate zero the heading error φ_U is driven by
    // the z gyro only: σ² = N² t exactly, whatever Δt.
    let (earth, s) = at_rest(0.0);
    let n = 0.15f64.to_radians() / 60.0; // 0.15 °/√h in rad/√s
    let model = white_model(n, 0.0);
    for dt in [0.1, 1.0, 30.0] {
        let steps = (600.0 / dt) as usize;
        let p0 = DMatrix::zeros(model.dim(), model.dim());
        let (t, sig) = *sigma_series(&model, &earth, &s, p0, dt, steps, ATT + 2)
            .last()
            .unwrap();
        assert!((sig * sig / (n * n * t) - 1.0).abs() < 1e-9, "dt {dt}");
    }
}

#[test]
fn rate_random_walk_adds_k2_t3_over_3_and_the_bias_walks() {
    let (earth, s) = at_rest(0.0);
    let n = 0.15f64.to_radians() / 60.0;
    let k = 3.0f64.to_radians() / 3600.0 / 60.0; // 3 °/h/√h in rad/s/√s
    let model = white_model(n, k);
    let p0 = DMatrix::zeros(model.dim(), model.dim());
    let f = model.system_matrix(&earth, &s.nav, &s.f_b, &s.omega_ib_b);
    let (phi, qd) = discretise(&f, &model.q_continuous(&s.nav), 5.0);
    let mut p = p0;
    for _ in 0..240 {
        p = &phi * &p * phi.transpose() + &qd;
    }
    let t = 1200.0;
    let att = n * n * t + k * k * t.powi(3) / 3.0;
    assert!((p[(ATT + 2, ATT + 2)] / att - 1.0).abs() < 1e-9);
    assert!((p[(BG + 2, BG + 2)] / (k * k * t) - 1.0).abs() < 1e-9);
}

#[test]
fn gauss_markov_state_relaxes_to_its_variance() {
    let (earth, s) = at_rest(0.0);
    let (sigma, tau) = (20e-6 * 9.806_65, 300.0);
    let model = ErrorModel::new(
        false,
        SensorNoise::default(),
        SensorNoise {
            white_psd: [0.0; 3],
            bias_rw_psd: [0.0; 3],
            markov: vec![MarkovTriad {
                sigma: [sigma; 3],
                tau_s: [tau; 3],
            }],
        },
    );
    let i = model.accel_markov(0);
    let p0 = DMatrix::zeros(model.dim(), model.dim());
    for (t, sm) in sigma_series(&model, &earth, &s, p0, 7.0, 300, i) {
        let want = sigma * (1.0 - (-2.0 * t / tau).exp()).sqrt();
        assert!((sm / want - 1.0).abs() < 1e-9, "t {t}");
    }
}

#[test]
fn budget_contributions_sum_to_the_total_covariance() {
    // A moving, turning sample with every source on: the per-source budget
    // must add up to one propagation with the summed P0 and Q.
    let earth = Earth::krasovsky();
    let p = KinematicPoint {
        lat: 0.9,
        lon: 0.3,
        alt_m: 800.0,
        v_n: V3::new(20.0, 15.0, 1.0),
        a_n: V3::new(0.3, -0.4, 0.0),
        c_nb: c_nb_from_euler(&Euler::from_deg(53.0, 2.0, 20.0)),
        omega_nb_b: V3::new(0.0, 0.01, 0.1),
    };
    let (w, f) = ideal_imu(&earth, &p);
    let s = Sample {
        nav: NavState {
            lat: p.lat,
            lon: p.lon,
            alt_m: p.alt_m,
            v_n: p.v_n,
            c_nb: p.c_nb,
        },
        f_b: f,
        omega_ib_b: w,
    };
    let cfg = insloop_core::imu::ImuConfig::preset("tactical").unwrap();
    let model = ErrorModel::from_imu(&cfg.params("imu").unwrap(), 0.01, true);
    // The bias-instability bank as three Gauss–Markov triads per sensor.
    assert_eq!(model.gyro.markov.len(), 3);
    assert_eq!(model.dim(), 21 + 18);
    let n = model.dim();
    let mut p_pos = DMatrix::zeros(n, n);
    for i in 0..3 {
        p_pos[(POS + i, POS + i)] = 25.0;
        p_pos[(VEL + i, VEL + i)] = 0.01;
    }
    let p_mk = model.markov_stationary_p();
    let mut budget = Budget::new(
        model.clone(),
        vec![
            ("initial_nav".into(), p_pos.clone()),
            ("markov_on".into(), p_mk.clone()),
        ],
    );
    assert!(budget
        .noise
        .iter()
        .any(|(src, _)| *src == Source::GyroWhite));
    let dt = 2.0;
    let mut total = p_pos + p_mk;
    let fm = model.system_matrix(&earth, &s.nav, &s.f_b, &s.omega_ib_b);
    let (phi, qd) = discretise(&fm, &model.q_continuous(&s.nav), dt);
    assert!((transition(&fm, dt) - &phi).amax() < 1e-12 * phi.amax());
    for _ in 0..50 {
        budget.step(&earth, &s, dt);
        total = &phi * &total * phi.transpose() + &qd;
    }
    let diff = (budget.total() - &total).amax();
    assert!(diff <= 1e-9 * total.amax(), "{diff} vs {}", total.amax());
    // Every contribution is a covariance: symmetric, non-negative diagonal.
    for (label, c) in budget.contributions() {
        assert!(
            (c - c.transpose()).amax() <= 1e-12 * c.amax().max(1e-300),
            "{label}"
        );
        assert!((0..n).all(|i| c[(i, i)] >= -1e-18), "{label}");
    }
}
