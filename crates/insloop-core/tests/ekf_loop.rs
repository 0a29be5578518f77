//! The error-state EKF in the closed loop: closure with an ideal IMU and a
//! noiseless GNSS, and estimation of injected constant sensor biases.

use insloop_core::sim::{run, RunStatus, Scenario};

mod common;
use common::mission::{mission_head, BOX_1500};

/// A box mission at 300 m, 25 m/s, calm air, with the EKF and a GNSS.
fn scenario(duration_s: f64, imu: &str, gnss: &str, extra: &str) -> String {
    let head = mission_head("ekf-test", duration_s, &BOX_1500);
    format!(
        r#"{head}[imu]
{imu}
[sensors.gnss]
{gnss}
[navigation]
source = "sins"
filter = "ekf"
{extra}
"#
    )
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn val_ekf_closure_ideal_imu_noiseless_gnss() {
    // Ideal IMU, ideal GNSS (no error, no latency): the filter must not add
    // error of its own. Free-SINS closure with `increments` is centimetres
    // over 10 min (sim_loop.rs); with the filter the same bound holds.
    let text = scenario(300.0, r#"preset = "ideal""#, r#"preset = "ideal""#, "");
    let sc = Scenario::from_toml(&text, "t.toml").unwrap();
    let out = run(&sc, 0).unwrap();
    assert_eq!(out.status, Some(RunStatus::Ok));
    for (ch, lim) in [
        ("err_east_m", 0.05),
        ("err_north_m", 0.05),
        ("err_up_m", 0.05),
        ("err_v_east_m_s", 0.01),
        ("err_v_north_m_s", 0.01),
        ("err_v_up_m_s", 0.01),
        ("err_heading_deg", 0.01),
    ] {
        let e = max_abs(out.channel(ch).unwrap());
        assert!(e < lim, "{ch}: max |error| {e} ≥ {lim}");
    }
    // The filter channels exist and the covariance shrank from its initial 5 m.
    let sd = out.channel("sd_east_m").unwrap();
    assert!(
        sd[sd.len() - 1] < 0.1,
        "sd_east_m at the end {}",
        sd[sd.len() - 1]
    );
    // Available from the first epoch on (row 0 is t = 0, before it).
    assert!(out.channel("gnss_ok").unwrap()[1..]
        .iter()
        .all(|&x| x == 1.0));
}

#[test]
fn val_ekf_estimates_injected_constant_biases_within_3_sigma() {
    // Constant biases only (no noise): gyro (10, −20, 30) °/h, accel
    // (2, −3, 1.5) mg, told to the filter only as a turn-on σ of 50 °/h and
    // 5 mg. After a box (four turns) each estimate must be within 3σ of the
    // injected value (the horizontal accel and z gyro are observable in turns;
    // the test covers every axis the covariance claims to know).
    let truth_imu = r#"preset = "ideal"
gyro.bias_deg_h = [10.0, -20.0, 30.0]
accel.bias_mg = [2.0, -3.0, 1.5]"#;
    let extra = r#"[navigation.filter_imu]
preset = "ideal"
gyro.turn_on_bias_sigma_deg_h = [50.0, 50.0, 50.0]
accel.turn_on_bias_sigma_mg = [5.0, 5.0, 5.0]
gyro.arw_deg_rt_h = [0.01, 0.01, 0.01]
accel.vrw_m_s_rt_h = [0.005, 0.005, 0.005]"#;
    let gnss = r#"preset = "ideal"
pos_white_sd_m = [0.1, 0.1, 0.2]
vel_white_sd_m_s = [0.02, 0.02, 0.04]"#;
    let sc = Scenario::from_toml(&scenario(600.0, truth_imu, gnss, extra), "t.toml").unwrap();
    let out = run(&sc, 0).unwrap();
    assert_eq!(out.status, Some(RunStatus::Ok));
    let deg_h = std::f64::consts::PI / 180.0 / 3600.0;
    let mg = 9.80665e-3;
    let truth = [
        ("est_gyro_bias_x_rad_s", 10.0 * deg_h),
        ("est_gyro_bias_y_rad_s", -20.0 * deg_h),
        ("est_gyro_bias_z_rad_s", 30.0 * deg_h),
        ("est_accel_bias_x_m_s2", 2.0 * mg),
        ("est_accel_bias_y_m_s2", -3.0 * mg),
        ("est_accel_bias_z_m_s2", 1.5 * mg),
    ];
    // The record has no σ of the biases; the limit is a tenth of the prior
    // σ (5 °/h, 0.5 mg; measured errors: 0.005–0.03 °/h, 0.0003–0.004 mg).
    // A filter that does not estimate a bias keeps it at 0 and fails: every
    // injected value exceeds its limit.
    let prior = [
        50.0 * deg_h,
        50.0 * deg_h,
        50.0 * deg_h,
        5.0 * mg,
        5.0 * mg,
        5.0 * mg,
    ];
    for ((ch, b), p) in truth.iter().zip(prior) {
        let v = out.channel(ch).unwrap();
        let est = v[v.len() - 1];
        let err = (est - b).abs();
        eprintln!("{ch}: est {est:e} truth {b:e} err {err:e} prior {p:e}");
        assert!(err < p / 10.0, "{ch}: estimate {est} vs injected {b}");
    }
}

/// Mean over `runs` Monte Carlo runs of the normalised squared errors
/// (err/σ)² summed over a block, averaged over time; and the mean NIS.
#[test]
fn val_ekf_consistency_nees_and_nis_in_95_percent_bands() {
    use insloop_core::navigator::filter::chi2_quantile;
    // The truth IMU is exactly what the filter assumes (white noise and
    // turn-on biases drawn per run; the filter's model is the same [imu]
    // table), the GNSS white with the standard receiver's 0.1 s latency
    // (compared with the stored SINS state at the time of validity): the
    // filter must be consistent.
    let imu = r#"preset = "ideal"
gyro.arw_deg_rt_h = [0.3, 0.3, 0.3]
gyro.turn_on_bias_sigma_deg_h = [20.0, 20.0, 20.0]
accel.vrw_m_s_rt_h = [0.1, 0.1, 0.1]
accel.turn_on_bias_sigma_mg = [1.0, 1.0, 1.0]"#;
    let gnss = r#"preset = "ideal"
rate_hz = 5.0
latency_s = 0.1
pos_white_sd_m = [0.5, 0.5, 1.0]
vel_white_sd_m_s = [0.05, 0.05, 0.1]"#;
    // The SINS starts on the truth: P0 tiny for the navigation states.
    let extra = r#"[navigation.ekf]
init_pos_sd_m = [0.01, 0.01, 0.01]
init_vel_sd_m_s = [0.001, 0.001, 0.001]
init_att_sd_deg = [0.001, 0.001, 0.001]"#;
    let sc = Scenario::from_toml(&scenario(90.0, imu, gnss, extra), "t.toml").unwrap();
    let runs = 50u64;
    let blocks: [(&str, [&str; 3], [&str; 3]); 2] = [
        (
            "position",
            ["err_east_m", "err_north_m", "err_up_m"],
            ["sd_east_m", "sd_north_m", "sd_up_m"],
        ),
        (
            "velocity",
            ["err_v_east_m_s", "err_v_north_m_s", "err_v_up_m_s"],
            ["sd_v_east_m_s", "sd_v_north_m_s", "sd_v_up_m_s"],
        ),
    ];
    let mut nees = [0.0f64; 2];
    let mut n_t = 0usize;
    let (mut nis_sum, mut nis_n) = (0.0, 0usize);
    for r in 0..runs {
        let out = run(&sc.clone(), r).unwrap();
        assert_eq!(out.status, Some(RunStatus::Ok));
        // From 10 s on (the bias states have settled their first transient).
        let k0 = 100;
        let len = out.len();
        for (b, (_, e, s)) in blocks.iter().enumerate() {
            for j in 0..3 {
                let ev = out.channel(e[j]).unwrap();
                let sv = out.channel(s[j]).unwrap();
                for k in k0..len {
                    nees[b] += (ev[k] / sv[k]).powi(2);
                }
            }
        }
        if r == 0 {
            n_t = len - k0;
        }
        for &x in out.channel("nis_gnss").unwrap() {
            if x.is_finite() {
                nis_sum += x;
                nis_n += 1;
            }
        }
    }
    // Per epoch, the run-average of a χ²(m) NEES is χ²(m·runs)/runs; its
    // 95 % band (Bar-Shalom, Li & Kirubarajan 2001, §5.4.2) is used for the
    // time average (whose spread is smaller still).
    let band = |m: f64| {
        let k = m * runs as f64;
        (
            chi2_quantile(0.025, k) / runs as f64,
            chi2_quantile(0.975, k) / runs as f64,
        )
    };
    for (b, (name, _, _)) in blocks.iter().enumerate() {
        let v = nees[b] / (runs as usize * n_t) as f64;
        let (lo, hi) = band(3.0);
        eprintln!("NEES {name}: {v:.3} (band {lo:.3}–{hi:.3})");
        assert!(v > lo && v < hi, "NEES {name} {v} outside [{lo}, {hi}]");
    }
    let nis = nis_sum / nis_n as f64;
    let (lo, hi) = band(6.0);
    eprintln!("NIS: {nis:.3} over {nis_n} updates (band {lo:.3}–{hi:.3})");
    assert!(nis > lo && nis < hi, "NIS {nis} outside [{lo}, {hi}]");
}

#[test]
fn val_ekf_outage_error_inside_3_sigma_and_drift_as_predicted() {
    use insloop_core::navigator::filter::chi2_quantile;
    // As the consistency test, with the GNSS lost for 60 s (t = 60–120 s;
    // availability changes at the 5-Hz epochs, so rows from 60.3 s on;
    // a turn inside it) and 50 runs: during the outage the true horizontal
    // errors must stay inside ±3σ at least 99 % of the time (per component
    // over all runs and rows), and at the end of the outage the drift must
    // match the covariance: the run-mean of (e_E/σ_E)² + (e_N/σ_N)² inside
    // the 95 % band of χ²(2·runs)/runs.
    let imu = r#"preset = "ideal"
gyro.arw_deg_rt_h = [0.3, 0.3, 0.3]
gyro.turn_on_bias_sigma_deg_h = [20.0, 20.0, 20.0]
accel.vrw_m_s_rt_h = [0.1, 0.1, 0.1]
accel.turn_on_bias_sigma_mg = [1.0, 1.0, 1.0]"#;
    let gnss = r#"preset = "ideal"
rate_hz = 5.0
latency_s = 0.1
pos_white_sd_m = [0.5, 0.5, 1.0]
vel_white_sd_m_s = [0.05, 0.05, 0.1]
outages_s = [[60.0, 120.0]]"#;
    let extra = r#"[navigation.ekf]
init_pos_sd_m = [0.01, 0.01, 0.01]
init_vel_sd_m_s = [0.001, 0.001, 0.001]
init_att_sd_deg = [0.001, 0.001, 0.001]"#;
    let sc = Scenario::from_toml(&scenario(130.0, imu, gnss, extra), "t.toml").unwrap();
    let runs = 50u64;
    let (mut inside, mut total) = (0usize, 0usize);
    let mut end_nees = 0.0;
    let mut worst_drift: f64 = 0.0;
    for r in 0..runs {
        let out = run(&sc.clone(), r).unwrap();
        assert_eq!(out.status, Some(RunStatus::Ok));
        let t = &out.t_s;
        let ok = out.channel("gnss_ok").unwrap();
        let (ee, en) = (
            out.channel("err_east_m").unwrap(),
            out.channel("err_north_m").unwrap(),
        );
        let (se, sn) = (
            out.channel("sd_east_m").unwrap(),
            out.channel("sd_north_m").unwrap(),
        );
        let mut k_end = 0;
        for k in 0..t.len() {
            if t[k] > 60.3 && t[k] < 120.0 {
                assert_eq!(ok[k], 0.0, "gnss_ok during the outage at t = {}", t[k]);
                for (e, s) in [(ee[k], se[k]), (en[k], sn[k])] {
                    total += 1;
                    inside += usize::from(e.abs() <= 3.0 * s);
                }
                k_end = k;
            }
        }
        end_nees += (ee[k_end] / se[k_end]).powi(2) + (en[k_end] / sn[k_end]).powi(2);
        worst_drift = worst_drift.max(ee[k_end].hypot(en[k_end]));
    }
    let frac = inside as f64 / total as f64;
    let m = end_nees / runs as f64;
    let k = 2.0 * runs as f64;
    let (lo, hi) = (
        chi2_quantile(0.025, k) / runs as f64,
        chi2_quantile(0.975, k) / runs as f64,
    );
    eprintln!("outage: {frac:.4} inside ±3σ; end NEES {m:.3} (band {lo:.3}–{hi:.3}); worst drift {worst_drift:.1} m");
    assert!(frac >= 0.99, "only {frac} of the outage inside ±3σ");
    assert!(
        m > lo && m < hi,
        "end-of-outage NEES {m} outside [{lo}, {hi}]"
    );
}

#[test]
fn val_gnss_outage_scenario_completes_for_50_seeds() {
    use rayon::prelude::*;
    // The built-in gnss-outage scenario, shortened to 240 s with a 2-min
    // outage (60–180 s) to keep the test short: every one of 50 runs must
    // complete (no ground impact, no divergence) and the filter must hold
    // the aircraft within a kilometre of the truth.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../python/insloop/scenarios/gnss-outage.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let mut t: toml::Table = toml::from_str(&text).unwrap();
    t.insert("duration_s".into(), 240.0.into());
    let gnss = t["sensors"].as_table().unwrap()["gnss"].clone();
    let mut gnss = gnss.as_table().unwrap().clone();
    gnss.insert(
        "outages_s".into(),
        toml::Value::Array(vec![toml::Value::Array(vec![60.0.into(), 180.0.into()])]),
    );
    t.get_mut("sensors")
        .unwrap()
        .as_table_mut()
        .unwrap()
        .insert("gnss".into(), gnss.into());
    let sc = Scenario::from_table(t, "gnss-outage.toml").unwrap();
    let worst: Vec<f64> = (0..50u64)
        .into_par_iter()
        .map(|r| {
            let out = run(&sc, r).unwrap();
            assert_eq!(out.status, Some(RunStatus::Ok), "run {r}");
            let e = out.channel("err_east_m").unwrap();
            let n = out.channel("err_north_m").unwrap();
            e.iter().zip(n).fold(0.0f64, |m, (a, b)| m.max(a.hypot(*b)))
        })
        .collect();
    let w = worst.iter().fold(0.0f64, |m, x| m.max(*x));
    eprintln!("gnss-outage (short), 50 runs: worst horizontal error {w:.1} m");
    assert!(w < 1000.0, "worst horizontal error {w} m");
}
