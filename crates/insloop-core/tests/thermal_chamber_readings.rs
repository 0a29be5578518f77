//! The chamber's temperature readings under the bin-rate draw
//! (`ChamberSensor::White`) against the sample-by-sample run
//! (`WhiteSampled`), with the sensor's noise on. Without noise the two agree
//! bit for bit (tests/thermal_calibration.rs); with it, what the bin-rate draw
//! must reproduce is the *hold schedule*: each noisy reading is held for the
//! steps up to the next one, so a bin's mean reading T̄_meas averages a few
//! readings with weights n_i/N (its variance σ_T² Σ(n_i/N)²), and a reading
//! held across a bin boundary correlates the two bins. A schedule that
//! redrew a reading per bin, or per step, or weighted it wrongly, changes
//! those second moments; this test compares them between the two forms.

mod common;

use common::thermal::{cp, tp};
use insloop_core::thermal::{run_chamber_with, ChamberConfig, ChamberSensor, ThermalConfig};

/// Runs per form (disjoint run indices: independent noise).
const RUNS: u64 = 300;

fn sensor_imu(noise_c: f64) -> ThermalConfig {
    let mut t = common::thermal::third_order_imu();
    t.model.tau_s = 100.0;
    t.model.self_heating_c = 5.0;
    t.sensor.noise_c = noise_c;
    // A 0.3-s register against 1-s bins: readings straddle bin boundaries
    // (held 30 steps at 100 Hz, 3⅓ readings a bin); no quantisation, so the
    // reading noise is Gaussian and the second moments are the whole story.
    t.sensor.period_s = 0.3;
    t.sensor.resolution_c = 0.0;
    t
}

fn chamber() -> ChamberConfig {
    ChamberConfig {
        soak_temps_c: vec![-10.0, 10.0, 30.0, 50.0],
        soak_dwell_s: 30.0,
        // An incomplete last bin in every record (dropped from the fit).
        record_s: 10.5,
        accel_noise_m_s2: 0.0,
        gyro_noise_rad_s: 0.0,
        ..ChamberConfig::default()
    }
}

/// Deviation of every bin's T̄_meas from the noise-free run, per run.
fn deviations(sensor: ChamberSensor<'_>, runs: std::ops::Range<u64>) -> Vec<Vec<f64>> {
    let c = cp(&chamber());
    let clean = run_chamber_with(&tp(&sensor_imu(0.0)), &c, sensor, 7, 0).unwrap();
    let noisy = tp(&sensor_imu(0.05));
    runs.map(|r| {
        let d = run_chamber_with(&noisy, &c, sensor, 7, r).unwrap();
        assert_eq!(d.bins.len(), clean.bins.len());
        d.bins
            .iter()
            .zip(&clean.bins)
            .map(|(a, b)| a.temp_meas_c - b.temp_meas_c)
            .collect()
    })
    .collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn var(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64
}

fn welch_t(a: &[f64], b: &[f64]) -> f64 {
    (mean(a) - mean(b)) / (var(a) / a.len() as f64 + var(b) / b.len() as f64).sqrt()
}

/// Overall level 1 % (Bonferroni), two-sided, reference values from
/// scipy.stats:
/// - per run, the sum of squared bin deviations E = Σ d_j² (the bins'
///   variances) and the lag-one sum L = Σ d_j d_{j+1} (the straddling
///   readings' covariance): equal means by Welch t, α = 0.0025 each,
///   |t| ≤ 3.0362 (t.ppf(1 − 0.00125, 598));
/// - every bin's variance by the ratio F(299, 299), α = 0.005/240 each:
///   F within [0.6095, 1.6407] (f.ppf(α/2, 299, 299), f.ppf(1 − α/2, …)).
///
/// Fails for a bin-rate draw that redraws each held reading per bin (the
/// covariance of adjacent bins vanishes: L's t = −9.1) and for one that draws a
/// reading per step (E drops by ×27, t = −179).
#[test]
fn val_bin_rate_readings_have_the_sampled_hold_schedule() {
    let fast = deviations(ChamberSensor::White, 1000..1000 + RUNS);
    let slow = deviations(ChamberSensor::WhiteSampled, 0..RUNS);
    let nbins = fast[0].len();
    // 4 set-points × 6 positions × 10 whole bins (the half bin at the end of
    // each record is not a bin, but its steps still hold readings).
    assert_eq!(nbins, 240, "the thresholds below are for 240 bins");
    let energy = |d: &Vec<Vec<f64>>| -> Vec<f64> {
        d.iter().map(|r| r.iter().map(|v| v * v).sum()).collect()
    };
    let lag1 = |d: &Vec<Vec<f64>>| -> Vec<f64> {
        d.iter()
            .map(|r| r.windows(2).map(|w| w[0] * w[1]).sum())
            .collect()
    };
    let (ef, es) = (energy(&fast), energy(&slow));
    let (lf, ls) = (lag1(&fast), lag1(&slow));
    let (te, tl) = (welch_t(&ef, &es), welch_t(&lf, &ls));
    println!(
        "E: {:.4e} vs {:.4e} (t = {te:.2}); L: {:.4e} vs {:.4e} (t = {tl:.2})",
        mean(&ef),
        mean(&es),
        mean(&lf),
        mean(&ls)
    );
    // The schedule is not trivial: the straddling readings correlate
    // adjacent bins (L ≈ 5 % of E here: a reading shared by two bins
    // weighs n_a·n_b/N² against Σ(n_i/N)² ≈ 0.27 within one).
    assert!(mean(&ls) > 0.02 * mean(&es), "no covariance between bins");
    assert!(te.abs() <= 3.0362, "bin variances differ: t = {te:.2}");
    assert!(
        tl.abs() <= 3.0362,
        "adjacent-bin covariances differ: t = {tl:.2}"
    );
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for j in 0..nbins {
        let col = |d: &Vec<Vec<f64>>| d.iter().map(|r| r[j]).collect::<Vec<f64>>();
        let f = var(&col(&fast)) / var(&col(&slow));
        lo = lo.min(f);
        hi = hi.max(f);
        assert!(
            (0.6095..=1.6407).contains(&f),
            "bin {j}: T_meas variance ratio F = {f:.3}"
        );
    }
    println!("per-bin variance ratio F within [{lo:.3}, {hi:.3}]");
}
