//! Statistical tests of the IMU noise terms: the seed's AR(1), white-noise
//! discretisation, Gauss–Markov variance, determinism and independence.
//! Tolerances are k·(standard error) for the sample size used, stated at
//! each assertion; seeds are fixed, so each test is deterministic.

use insloop_core::attitude::V3;
use insloop_core::imu::{Axes, Imu, ImuConfig, SensorPerturbation};

const P: SensorPerturbation = SensorPerturbation {
    gyro_bias_rad_s: V3::new(0.0, 0.0, 0.0),
    gyro_scale: V3::new(0.0, 0.0, 0.0),
    accel_bias_m_s2: V3::new(0.0, 0.0, 0.0),
    accel_scale: V3::new(0.0, 0.0, 0.0),
};

/// Error records (gyro, accel) of a static IMU, n samples × 3 axes each.
fn record(cfg: &ImuConfig, rate: f64, n: usize, seed: u64, run: u64) -> [Vec<Vec<f64>>; 2] {
    let mut imu = Imu::new(&cfg.params("imu").unwrap(), rate, seed, run).unwrap();
    let mut g: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(n)).collect();
    let mut a: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        let o = imu.step_rates(&V3::zeros(), &V3::zeros(), &P);
        for j in 0..3 {
            g[j].push(o.gyro_err[j]);
            a[j].push(o.accel_err[j]);
        }
    }
    [g, a]
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn var(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64
}

/// Lag-k sample autocorrelation.
fn acf(x: &[f64], k: usize) -> f64 {
    let m = mean(x);
    let num: f64 = x.windows(k + 1).map(|w| (w[0] - m) * (w[k] - m)).sum();
    let den: f64 = x.iter().map(|v| (v - m) * (v - m)).sum();
    num / den
}

/// Sample correlation coefficient of two equally long series.
fn corr(x: &[f64], y: &[f64]) -> f64 {
    let (mx, my) = (mean(x), mean(y));
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let syy: f64 = y.iter().map(|b| (b - my) * (b - my)).sum();
    sxy / (sxx * syy).sqrt()
}

#[test]
fn ar1_thesis_values_give_the_thesis_c_and_d() {
    // Seed: accel C = 0.003 m/s², d = 1.5e-7; gyro C ≈ 0.00057 rad/s, d = 0.00187.
    // Estimates: d̂ = lag-1 autocorrelation (s.e. ≈ 1/√N), Ĉ = σ̂·√(1 − d̂²)
    // with σ̂² the sample variance (relative s.e. of σ̂² ≈ √(2/N) for d ≈ 0).
    let n = 400_000;
    // The preset's extra accelerometer white noise (fitted to the compensated
    // SIGMA row, presets.rs) is off: this checks the seed's AR(1) alone.
    let mut c = ImuConfig::preset("thesis").unwrap();
    c.accel.noise_density_ug_rt_hz = Axes::One(0.0);
    let [g, a] = record(&c, 100.0, n, 11, 0);
    let se_d = 1.0 / (n as f64).sqrt();
    let se_var = (2.0 / n as f64).sqrt();
    for (rec, c_ref, d_ref) in [(&a, 0.003, 1.5e-7), (&g, 0.00057, 0.00187)] {
        for x in rec.iter() {
            let d = acf(x, 1);
            let s2 = var(x);
            let c_hat = (s2 * (1.0 - d * d)).sqrt();
            assert!((d - d_ref).abs() < 4.0 * se_d, "d̂ = {d} vs {d_ref}");
            // Ĉ relative s.e. = ½·√(2/N) (delta method); allow 4 s.e.
            assert!(
                (c_hat / c_ref - 1.0).abs() < 4.0 * 0.5 * se_var,
                "Ĉ = {c_hat} vs {c_ref}"
            );
        }
    }
}

#[test]
fn ar1_sigma_f_form_keeps_the_physics_across_rates() {
    // (σ, f) form: d = exp(−2π f Δt), stationary variance σ² at every rate.
    // For an AR(1) with coefficient d, Var(σ̂²)/σ⁴ ≈ (2/N)(1 + d²)/(1 − d²)
    // (Priestley 1981, eq. 5.3.22) and s.e.(d̂) ≈ √((1 − d²)/N) (Box & Jenkins).
    let sigma = 2e-3;
    let f_hz = 3.0;
    let mut c = ImuConfig::default();
    c.gyro.ar1_sigma_rad_s = Axes::One(sigma);
    c.gyro.ar1_f_hz = Axes::One(f_hz);
    let n = 400_000;
    for rate in [100.0, 400.0] {
        let d_ref = (-2.0 * std::f64::consts::PI * f_hz / rate).exp();
        let [g, _] = record(&c, rate, n, 3, 0);
        for x in g.iter() {
            let d = acf(x, 1);
            let se_d = ((1.0 - d_ref * d_ref) / n as f64).sqrt();
            assert!(
                (d - d_ref).abs() < 4.0 * se_d,
                "rate {rate}: d̂ {d} vs {d_ref}"
            );
            let se_v = (2.0 / n as f64 * (1.0 + d_ref * d_ref) / (1.0 - d_ref * d_ref)).sqrt();
            let rel = var(x) / (sigma * sigma) - 1.0;
            assert!(
                rel.abs() < 4.0 * se_v,
                "rate {rate}: var rel err {rel} (se {se_v})"
            );
        }
    }
}

#[test]
fn white_noise_is_discretised_for_the_rate_and_for_increments() {
    // ARW N (°/√h) → σ_rate = N/√Δt per rate sample, σ_inc = N·√Δt per Δθ
    // (IEEE Std 952 Annex C); the same for VRW. Relative s.e. of the sample
    // standard deviation = 1/√(2N); allow 4 s.e.
    let arw_deg_rt_h = 0.3;
    let vrw_m_s_rt_h = 0.05;
    let mut c = ImuConfig::default();
    c.gyro.arw_deg_rt_h = Axes::One(arw_deg_rt_h);
    c.accel.vrw_m_s_rt_h = Axes::One(vrw_m_s_rt_h);
    let n_gyro = arw_deg_rt_h.to_radians() / 60.0; // rad/√s
    let n_acc = vrw_m_s_rt_h / 60.0; // m/s/√s
    let n = 200_000;
    let tol = 4.0 / (2.0 * n as f64).sqrt();
    for rate in [100.0, 1000.0] {
        let dt = 1.0 / rate;
        let [g, a] = record(&c, rate, n, 9, 0);
        for j in 0..3 {
            let s = var(&g[j]).sqrt() / (n_gyro / dt.sqrt());
            assert!((s - 1.0).abs() < tol, "gyro rate {rate}: {s}");
            let s = var(&a[j]).sqrt() / (n_acc / dt.sqrt());
            assert!((s - 1.0).abs() < tol, "accel rate {rate}: {s}");
        }
        let mut imu = Imu::new(&c.params("imu").unwrap(), rate, 9, 0).unwrap();
        let x: Vec<f64> = (0..n)
            .map(|_| {
                imu.step_increments(&V3::zeros(), &V3::zeros(), &P)
                    .gyro_err
                    .x
            })
            .collect();
        let s = var(&x).sqrt() / (n_gyro * dt.sqrt());
        assert!((s - 1.0).abs() < tol, "increments rate {rate}: {s}");
    }
}

#[test]
fn gauss_markov_has_its_sigma_and_tau() {
    // Single GM (σ, τ): stationary variance σ² and lag correlation
    // exp(−lag/τ). With M = 8 independent runs of length L = 200τ the sample
    // variance has relative s.e. ≈ √(2τ/L)/√M = 0.035 (Bartlett, for an
    // exponential autocorrelation); allow 4 s.e.
    let (sigma_deg_h, tau) = (5.0, 2.0);
    let mut c = ImuConfig::default();
    c.gyro.gm_sigma_deg_h = Axes::One(sigma_deg_h);
    c.gyro.gm_tau_s = Axes::One(tau);
    let rate = 100.0;
    let n = (200.0 * tau * rate) as usize;
    let runs = 8;
    let sigma = sigma_deg_h.to_radians() / 3600.0;
    let (mut v, mut r) = (0.0, 0.0);
    for run in 0..runs {
        let [g, _] = record(&c, rate, n, 21, run);
        v += var(&g[0]) / runs as f64;
        r += acf(&g[0], (tau * rate) as usize) / runs as f64;
    }
    let se = (2.0 * tau / (n as f64 / rate)).sqrt() / (runs as f64).sqrt();
    assert!(
        (v / (sigma * sigma) - 1.0).abs() < 4.0 * se,
        "var ratio {}",
        v / (sigma * sigma)
    );
    // ρ(τ) = e⁻¹ (the hold of ≤ τ/20 changes it by < 5 % of the lag); s.e. of a
    // correlation estimate over L/τ = 200 correlation times ≈ √(1/200)/√M.
    let se_r = (1.0 / 200.0f64).sqrt() / (runs as f64).sqrt();
    assert!(
        (r - (-1.0f64).exp()).abs() < 4.0 * se_r + 0.02,
        "ρ(τ) = {r}"
    );
}

#[test]
fn same_seed_same_output_and_independent_streams() {
    let c = ImuConfig::preset("consumer").unwrap();
    let n = 50_000;
    let a = record(&c, 100.0, n, 42, 0);
    let b = record(&c, 100.0, n, 42, 0);
    assert_eq!(a, b, "same (seed, run) must give identical output");
    let other_run = record(&c, 100.0, n, 42, 1);
    let other_seed = record(&c, 100.0, n, 43, 0);
    assert_ne!(a[0][0], other_run[0][0]);
    assert_ne!(a[0][0], other_seed[0][0]);
    // Independence: the white part dominates the consumer record at 100 Hz,
    // and the correlation coefficient of two independent series has
    // s.e. 1/√N, so |ρ| < 4/√N. Remove the per-run constant (turn-on bias)
    // by differencing, which keeps independent series independent.
    let d = |x: &Vec<f64>| -> Vec<f64> { x.windows(2).map(|w| w[1] - w[0]).collect() };
    let lim = 4.0 / ((n - 1) as f64).sqrt();
    let pairs: Vec<(&Vec<f64>, &Vec<f64>, &str)> = vec![
        (&a[0][0], &a[0][1], "gyro x/y"),
        (&a[0][1], &a[0][2], "gyro y/z"),
        (&a[0][0], &a[1][0], "gyro x/accel x"),
        (&a[1][0], &a[1][2], "accel x/z"),
        (&a[0][0], &other_run[0][0], "run 0/1 gyro x"),
        (&a[1][2], &other_run[1][2], "run 0/1 accel z"),
        (&a[0][0], &other_seed[0][0], "seed 42/43 gyro x"),
    ];
    for (x, y, what) in pairs {
        let r = corr(&d(x), &d(y));
        assert!(r.abs() < lim, "{what}: ρ = {r} (limit {lim})");
    }
}

#[test]
fn per_run_turn_on_bias_spread_matches_its_sigma() {
    // Turn-on bias drawn per run: over M = 400 runs the sample s.d. has
    // relative s.e. 1/√(2M) = 0.035; allow 4 s.e.
    let mut c = ImuConfig::default();
    c.gyro.turn_on_bias_sigma_deg_h = Axes::One(10.0);
    c.accel.scale_factor_sigma_ppm = Axes::One(300.0);
    let m = 400;
    let (mut b, mut k) = (Vec::new(), Vec::new());
    for run in 0..m {
        let imu = Imu::new(&c.params("imu").unwrap(), 100.0, 77, run).unwrap();
        b.push(imu.gyro.bias.y);
        k.push(imu.accel.scale.z);
    }
    let tol = 4.0 / (2.0 * m as f64).sqrt();
    let sb = var(&b).sqrt() / (10.0f64.to_radians() / 3600.0);
    let sk = var(&k).sqrt() / 300e-6;
    assert!((sb - 1.0).abs() < tol, "turn-on bias s.d. ratio {sb}");
    assert!((sk - 1.0).abs() < tol, "scale-factor s.d. ratio {sk}");
}

#[test]
fn white_plus_ar1_has_the_sum_of_their_autocovariances() {
    // White (σ_w) and AR(1) (σ_v, d) on one axis are generated as one
    // ARMA(1,1) stream; its autocovariance must be γ0 = σ_w² + σ_v²,
    // γk = d^k σ_v² (k ≥ 1). Lag-k correlation estimates have s.e. ≈ 1/√N
    // times √(1 + 2Σρ²) ≤ 1.2 here; variance relative s.e. ≈ √(2/N)·1.2.
    let (sigma_w, sigma_v, f_hz, rate): (f64, f64, f64, f64) = (2e-3, 3e-3, 2.0, 100.0);
    let mut c = ImuConfig::default();
    c.gyro.noise_density_deg_s_rt_hz = Axes::One((sigma_w / rate.sqrt()).to_degrees());
    c.gyro.ar1_sigma_rad_s = Axes::One(sigma_v);
    c.gyro.ar1_f_hz = Axes::One(f_hz);
    let n = 400_000;
    let d = (-2.0 * std::f64::consts::PI * f_hz / rate).exp();
    let g0 = sigma_w * sigma_w + sigma_v * sigma_v;
    let [g, _] = record(&c, rate, n, 17, 0);
    let se = 1.2 / (n as f64).sqrt();
    for x in g.iter() {
        let rel = var(x) / g0 - 1.0;
        assert!(
            rel.abs() < 4.0 * 2f64.sqrt() * se,
            "variance rel. error {rel}"
        );
        for k in 1..4 {
            let want = d.powi(k as i32) * sigma_v * sigma_v / g0;
            let got = acf(x, k);
            assert!((got - want).abs() < 4.0 * se, "lag {k}: ρ̂ {got} vs {want}");
        }
    }
}
