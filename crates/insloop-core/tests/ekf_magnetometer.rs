//! Magnetometer heading aiding of the error-state EKF: heading bounded and
//! consistent through a long GNSS outage, the heading NIS in its χ² band, and
//! the configuration check.

use insloop_core::navigator::filter::chi2_quantile;
use insloop_core::sim::{run, RunOutput, RunStatus, Scenario};
use rayon::prelude::*;

mod common;
use common::mission::{mission_head, BOX_1500};

/// A box mission at 300 m, 25 m/s, calm air (the ekf_loop.rs flight), the
/// EKF with a white GNSS lost over `outage`, the HMC5883L-class
/// magnetometer (200 nT white noise, no iron: what the filter assumes)
/// always in the loop; the filter uses it when `use_mag`.
fn scenario(duration_s: f64, outage: (f64, f64), use_mag: bool) -> Scenario {
    // The truth IMU is the filter's model (white noise and turn-on biases
    // drawn per run). Its z gyro (1 °/√h, 30 °/h turn-on) drifts the heading
    // by degrees over minutes when nothing observes it; the horizontal pair
    // is 20× quieter so that the tilt stays small through the outage: the
    // tilt-compensated azimuth errs by (Z/H)·tilt (Z/H ≈ 3 at Moscow), and
    // with GNSS lost nothing but the SINS holds the tilt.
    let head = mission_head("ekf-mag-test", duration_s, &BOX_1500);
    let text = format!(
        r#"{head}[imu]
preset = "ideal"
gyro.arw_deg_rt_h = [0.05, 0.05, 1.0]
gyro.turn_on_bias_sigma_deg_h = [1.0, 1.0, 30.0]
accel.vrw_m_s_rt_h = [0.1, 0.1, 0.1]
accel.turn_on_bias_sigma_mg = [1.0, 1.0, 1.0]
[sensors.gnss]
preset = "ideal"
rate_hz = 5.0
latency_s = 0.1
pos_white_sd_m = [0.5, 0.5, 1.0]
vel_white_sd_m_s = [0.05, 0.05, 0.1]
outages_s = [[{o0}, {o1}]]
[sensors.magnetometer]
preset = "hmc5883l"
# The height held to the truth: a free vertical channel runs away in a
# 19-minute outage (time constant √(R/2g) ≈ 570 s) and the heading is
# what is under test.
[ins]
vertical = "fixed"
[navigation]
source = "sins"
filter = "ekf"
[navigation.ekf]
init_pos_sd_m = [0.01, 0.01, 0.01]
init_vel_sd_m_s = [0.001, 0.001, 0.001]
init_att_sd_deg = [0.001, 0.001, 0.001]
magnetometer = {use_mag}
# No iron in the truth: the sensor's noise is all there is.
mag_iron_sd_deg = 0.0
"#,
        o0 = outage.0,
        o1 = outage.1,
    );
    Scenario::from_toml(&text, "t.toml").unwrap()
}

fn runs(sc: &Scenario, n: u64) -> Vec<RunOutput> {
    (0..n)
        .into_par_iter()
        .map(|r| {
            let out = run(sc, r).unwrap();
            assert_eq!(out.status, Some(RunStatus::Ok), "run {r}");
            out
        })
        .collect()
}

/// (fraction of rows in [t0, t1) with |heading error| ≤ 3σ, RMS heading
/// error there, deg, mean filter σ in the last `tail_s` of it, deg).
fn heading_stats(outs: &[RunOutput], t0: f64, t1: f64, tail_s: f64) -> (f64, f64, f64, f64) {
    let (mut inside, mut total, mut sq) = (0usize, 0usize, 0.0);
    let (mut tail_sq, mut tail_n) = (0.0, 0usize);
    let mut sd_tail = 0.0;
    for out in outs {
        let t = &out.t_s;
        let e = out.channel("err_heading_deg").unwrap();
        let s = out.channel("sd_heading_deg").unwrap();
        for k in 0..t.len() {
            if t[k] >= t0 && t[k] < t1 {
                total += 1;
                inside += usize::from(e[k].abs() <= 3.0 * s[k]);
                sq += e[k] * e[k];
                if t[k] >= t1 - tail_s {
                    tail_sq += e[k] * e[k];
                    tail_n += 1;
                    sd_tail += s[k];
                }
            }
        }
    }
    (
        inside as f64 / total as f64,
        (sq / total as f64).sqrt(),
        (tail_sq / tail_n as f64).sqrt(),
        sd_tail / tail_n as f64,
    )
}

#[test]
fn val_ekf_mag_heading_bounded_and_inside_3_sigma_in_a_long_outage() {
    // GNSS for 60 s, then lost for 19 minutes. Paired runs (same seeds, same
    // truth and sensor noise, the filter with and without the magnetometer):
    // with it the heading error must stay inside ±3σ ≥ 99 % of the outage's
    // rows (all seeds) and stay bounded by the sensor: its RMS over the last
    // 2 minutes and the filter's σ there below the heading noise of a single
    // reading, 200 nT over the local horizontal field (≈ 15.9 µT at Moscow,
    // WMM2025: 0.72°). Without it the same runs' σ must grow past 3× the
    // aided one and their error past 2×: the aiding, not the flight, bounds
    // the heading.
    let (t0, t1) = (60.0, 1200.0);
    let seeds = 8;
    let with = runs(&scenario(t1, (t0, t1), true), seeds);
    let without = runs(&scenario(t1, (t0, t1), false), seeds);
    let (frac_w, rms_w, tail_w, sd_w) = heading_stats(&with, t0 + 1.0, t1, 120.0);
    let (frac_o, rms_o, tail_o, sd_o) = heading_stats(&without, t0 + 1.0, t1, 120.0);
    eprintln!(
        "with magnetometer: {frac_w:.4} inside ±3σ, RMS {rms_w:.3}°, last 2 min RMS {tail_w:.3}° (σ {sd_w:.3}°)"
    );
    eprintln!(
        "without: {frac_o:.4} inside ±3σ, RMS {rms_o:.3}°, last 2 min RMS {tail_o:.3}° (σ {sd_o:.3}°)"
    );
    let noise_deg = (200.0f64 / 15_900.0).to_degrees();
    assert!(frac_w >= 0.99, "only {frac_w} of the outage inside ±3σ");
    assert!(
        tail_w < noise_deg && sd_w < noise_deg,
        "heading RMS {tail_w}° (σ {sd_w}°) at the end of the outage with the magnetometer, one reading's noise {noise_deg}°"
    );
    assert!(
        tail_o > 2.0 * tail_w && sd_o > 3.0 * sd_w,
        "without the magnetometer the heading error ({tail_o}°, σ {sd_o}°) does not grow past the aided one ({tail_w}°, σ {sd_w}°)"
    );
}

#[test]
fn val_ekf_mag_nis_in_95_percent_band() {
    // 24 runs of 3 minutes, GNSS lost after the first minute: the time
    // average of the magnetometer NIS (1 dof) over all runs' updates must
    // lie inside the 95 % band of χ²(N)/N, N the number of updates
    // (Bar-Shalom, Li & Kirubarajan 2001, §5.4.2; independent updates).
    let sc = scenario(180.0, (60.0, 180.0), true);
    let outs = runs(&sc, 24);
    let (mut sum, mut n) = (0.0, 0usize);
    for out in &outs {
        for &x in out.channel("nis_mag").unwrap() {
            if x.is_finite() {
                sum += x;
                n += 1;
            }
        }
    }
    let k = n as f64;
    let (lo, hi) = (chi2_quantile(0.025, k) / k, chi2_quantile(0.975, k) / k);
    let nis = sum / k;
    eprintln!("magnetometer NIS {nis:.3} over {n} updates (band {lo:.3}–{hi:.3})");
    // 1-Hz updates over 180 s: at least 150 per run reach the record.
    assert!(n >= 24 * 150, "only {n} magnetometer updates recorded");
    assert!(nis > lo && nis < hi, "NIS {nis} outside [{lo}, {hi}]");
}

#[test]
fn mag_aiding_without_a_magnetometer_is_a_config_error() {
    let sc = scenario(10.0, (5.0, 6.0), true);
    let mut t = sc.to_toml().unwrap();
    t["sensors"].as_table_mut().unwrap().remove("magnetometer");
    let e = Scenario::from_table(t, "mag.toml").unwrap_err().to_string();
    assert!(e.contains("navigation.ekf.magnetometer"), "{e}");
    assert!(e.contains("[sensors.magnetometer]"), "{e}");
}

#[test]
fn mag_iron_allowance_out_of_range_names_its_key() {
    let sc = scenario(10.0, (5.0, 6.0), true);
    let mut t = sc.to_toml().unwrap();
    t["navigation"]["ekf"]
        .as_table_mut()
        .unwrap()
        .insert("mag_iron_sd_deg".into(), (-1.0).into());
    let e = Scenario::from_table(t, "mag.toml").unwrap_err().to_string();
    assert!(e.contains("navigation.ekf.mag_iron_sd_deg"), "{e}");
}
