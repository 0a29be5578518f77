//! Temperature-dependent errors and their compensation: the ≥ 10× cut with a
//! matching model order, and the residual at the hysteresis level.

mod common;

use common::thermal::{cp, tp};
use insloop_core::attitude::V3;
use insloop_core::thermal::calibrate;
use insloop_core::thermal::{
    ChamberConfig, CompensationTable, Compensator, ThermalConfig, ThermalErrors, ThermalStage,
};

fn imu() -> ThermalConfig {
    let mut t = common::thermal::third_order_imu();
    t.model.tau_s = 300.0;
    t.model.warmup_tau_s = 60.0;
    t.model.self_heating_c = 15.0;
    t
}

fn chamber() -> ChamberConfig {
    ChamberConfig {
        soak_temps_c: vec![-10.0, 0.0, 10.0, 20.0, 30.0, 40.0],
        soak_dwell_s: 1500.0,
        record_s: 60.0,
        rate_table_deg_s: 10.0,
        ..ChamberConfig::default()
    }
}

/// The error polynomials are evaluated as written (Horner vs direct powers),
/// the dT/dt term is linear, and the hysteresis branches differ by h.
#[test]
fn errors_follow_the_stated_model() {
    let mut t = imu();
    t.accel.dtdt_bias_m_s2_per_c_s = [0.1, 0.0, 0.0];
    t.accel.hysteresis_m_s2 = [0.004, 0.0, 0.0];
    t.hysteresis_width_c = 2.0;
    let mut e = ThermalErrors::new(&tp(&t), 25.0);
    let p = e.step(31.0, 0.0); // 6 °C of heating: z = +1
    let x: f64 = 6.0;
    let c = t.accel.bias_poly_m_s2_per_c[1];
    let direct = c[0] * x + c[1] * x.powi(2) + c[2] * x.powi(3);
    assert!((p.accel_bias_m_s2.y - direct).abs() < 1e-15);
    let d = t.gyro.scale_poly_ppm_per_c[2];
    let direct = (d[0] * x + d[1] * x.powi(2) + d[2] * x.powi(3)) * 1e-6;
    assert!((p.gyro_scale.z - direct).abs() < 1e-18);
    let heating = p.accel_bias_m_s2.x;
    let with_rate = e.eval(31.0, 0.05).accel_bias_m_s2.x;
    assert!((with_rate - heating - 0.1 * 0.05).abs() < 1e-15);
    // A reversal of w/4 moves the play operator a quarter of the way: z = 0.5.
    e.step(30.5, 0.0);
    assert!((e.hysteresis_state() - 0.5).abs() < 1e-15);
    // Cool by more than the width w: the state moves to the cooling branch.
    e.step(27.0, 0.0);
    let p = e.step(25.0, 0.0);
    assert_eq!(e.hysteresis_state(), -1.0);
    // At x = 0 only the hysteresis term is left: −h/2 on the cooling branch.
    assert!((p.accel_bias_m_s2.x + 0.002).abs() < 1e-15);
    // The heating value at x = 6 was the polynomial + h/2.
    assert!((heating - direct_bias(&t, 0, 6.0) - 0.002).abs() < 1e-15);
}

fn direct_bias(t: &ThermalConfig, axis: usize, x: f64) -> f64 {
    let c = t.accel.bias_poly_m_s2_per_c[axis];
    c[0] * x + c[1] * x * x + c[2] * x * x * x
}

/// Compensation inverts raw = (1 + s)·true + b exactly for rates and increments.
#[test]
fn compensation_inverts_the_measurement_model() {
    let t = imu();
    let table = CompensationTable::from_truth(&t);
    let mut comp = Compensator::new(&table, true);
    let e = ThermalErrors::new(&tp(&t), 40.0);
    let p = e.eval(40.0, 0.0);
    let w = V3::new(0.1, -0.2, 0.3);
    let f = V3::new(1.0, -2.0, -9.8);
    let mut w_raw = w + w.component_mul(&p.gyro_scale) + p.gyro_bias_rad_s;
    let mut f_raw = f + f.component_mul(&p.accel_scale) + p.accel_bias_m_s2;
    comp.apply_rates(40.0, &mut w_raw, &mut f_raw);
    assert!((w_raw - w).norm() < 1e-15 && (f_raw - f).norm() < 1e-14);
    let dt = 0.01;
    let mut dth = (w + w.component_mul(&p.gyro_scale) + p.gyro_bias_rad_s) * dt;
    let mut dv = (f + f.component_mul(&p.accel_scale) + p.accel_bias_m_s2) * dt;
    comp.apply_increments(40.0, dt, &mut dth, &mut dv);
    assert!((dth - w * dt).norm() < 1e-17 && (dv - f * dt).norm() < 1e-15);
    // The residual helper: zero with the true table, b + s∘u with none.
    let (rg, ra) = comp.thermal_residual(40.0, &w, &f, &p);
    assert!(rg.norm() < 1e-15 && ra.norm() < 1e-14);
    let (rg, ra) = Compensator::disabled().thermal_residual(40.0, &w, &f, &p);
    assert!((rg - (w.component_mul(&p.gyro_scale) + p.gyro_bias_rad_s)).norm() < 1e-16);
    assert!((ra - (f.component_mul(&p.accel_scale) + p.accel_bias_m_s2)).norm() < 1e-14);
    let mut off = Compensator::new(&table, false);
    let (mut a, mut b) = (w, f);
    off.apply_rates(40.0, &mut a, &mut b);
    assert_eq!((a, b), (w, f));
}

/// A flight's temperature history: power-on warm-up on the ground (heating),
/// then a climb to 3 km (cooling by the ISA lapse), cruise. Returns per step
/// the temperature-induced errors of a level, static-attitude IMU (f = −g on
/// z, Earth rate plus a slow turn on the gyros), raw − true, before and after
/// compensation with `table`, and whether the IMU was cooling.
fn fly(t: &ThermalConfig, table: &CompensationTable) -> Vec<([f64; 6], [f64; 6], f64)> {
    let dt = 0.01;
    let mut stage = ThermalStage::new(&tp(t), dt, 0.0, 11, 0).unwrap();
    let mut comp = Compensator::new(table, true);
    let w = V3::new(0.0, 4.2e-5, -0.05);
    let f = V3::new(0.3, -0.2, -9.81);
    let mut out = Vec::new();
    let n = (5400.0 / dt) as usize;
    for k in 0..n {
        let time = k as f64 * dt;
        let alt = if time < 1500.0 {
            0.0
        } else {
            (3.0 * (time - 1500.0)).min(3000.0)
        };
        let o = stage.step(alt);
        let p = o.perturbation;
        let w_raw = w + w.component_mul(&p.gyro_scale) + p.gyro_bias_rad_s;
        let f_raw = f + f.component_mul(&p.accel_scale) + p.accel_bias_m_s2;
        let (mut wc, mut fc) = (w_raw, f_raw);
        comp.apply_rates(o.temp_meas_c, &mut wc, &mut fc);
        if k % 100 == 0 {
            let before = [
                f_raw.x - f.x,
                f_raw.y - f.y,
                f_raw.z - f.z,
                w_raw.x - w.x,
                w_raw.y - w.y,
                w_raw.z - w.z,
            ];
            let after = [
                fc.x - f.x,
                fc.y - f.y,
                fc.z - f.z,
                wc.x - w.x,
                wc.y - w.y,
                wc.z - w.z,
            ];
            out.push((before, after, o.dtdt_c_s));
        }
    }
    out
}

fn peak(v: &[([f64; 6], [f64; 6], f64)], axis: usize, after: bool, cooling_only: bool) -> f64 {
    v.iter()
        .filter(|r| !cooling_only || r.2 < -1e-3)
        .map(|r| if after { r.1[axis] } else { r.0[axis] }.abs())
        .fold(0.0, f64::max)
}

/// Matching order (3 = 3), no hysteresis, no dT/dt term: a chamber-fitted
/// table cuts the temperature-induced error by ≥ 10× on every axis, (a) over
/// the calibrated operating range of IMU temperatures (static sweep, T_meas =
/// T) and (b) along a flight with the on-board sensor's noise, lag and LSB.
/// The measured factors are printed (≈ 10²–10³: the fit's uncertainty and the
/// sensor's lag are what remain).
#[test]
fn val_compensation_cuts_temperature_error_tenfold_with_matching_order() {
    let t = imu();
    let c = chamber();
    let cal = calibrate(&tp(&t), &cp(&c), 5, 0).unwrap();
    let mut comp = Compensator::new(&cal.table, true);
    let e = ThermalErrors::new(&tp(&t), 25.0);
    // (a) operating range: chamber air −10…40 °C + 15 °C self-heating.
    let (lo, hi) = (-10.0 + 15.0, 40.0 + 15.0);
    let f = V3::new(9.81, -9.81, 9.81);
    let w = V3::new(0.5, -0.5, 0.5);
    let mut before = [0.0f64; 6];
    let mut after = [0.0f64; 6];
    for i in 0..=200 {
        let temp = lo + (hi - lo) * i as f64 / 200.0;
        let p = e.eval(temp, 0.0);
        let mut w_raw = w + w.component_mul(&p.gyro_scale) + p.gyro_bias_rad_s;
        let mut f_raw = f + f.component_mul(&p.accel_scale) + p.accel_bias_m_s2;
        let b = [f_raw - f, w_raw - w];
        comp.apply_rates(temp, &mut w_raw, &mut f_raw);
        let a = [f_raw - f, w_raw - w];
        for s in 0..2 {
            for ax in 0..3 {
                before[3 * s + ax] = before[3 * s + ax].max(b[s][ax].abs());
                after[3 * s + ax] = after[3 * s + ax].max(a[s][ax].abs());
            }
        }
    }
    for k in 0..6 {
        let ratio = before[k] / after[k];
        println!(
            "operating range, channel {k}: max |error| {:.3e} → {:.3e} (×{ratio:.0})",
            before[k], after[k]
        );
        assert!(ratio >= 10.0, "channel {k}: only ×{ratio:.1}");
    }
    // (b) along a flight.
    let rec = fly(&t, &cal.table);
    for k in 0..6 {
        let (b, a) = (peak(&rec, k, false, false), peak(&rec, k, true, false));
        println!(
            "flight, channel {k}: max |error| {b:.3e} → {a:.3e} (×{:.0})",
            b / a
        );
        assert!(b / a >= 10.0, "channel {k}: only ×{:.1}", b / a);
    }
}

/// With hysteresis h (heating-branch bias − cooling-branch bias) on the
/// accelerometers, a table fitted in a heating soak cannot know the branch:
/// on the cooling part of the flight (the climb) the compensated residual sits
/// at the hysteresis level, |residual| ≈ h (asserted within 0.6 h…1.4 h: the
/// first soak point sits between branches, pulling the fit by up to h/2 at the
/// cold end), while the same IMU without hysteresis leaves < h/10.
#[test]
fn val_compensation_residual_is_at_the_hysteresis_level() {
    let h = 0.004;
    let mut t = imu();
    let cal_clean = calibrate(&tp(&t), &cp(&chamber()), 5, 0).unwrap();
    let clean = fly(&t, &cal_clean.table);
    t.accel.hysteresis_m_s2 = [h; 3];
    t.hysteresis_width_c = 1.0;
    let cal = calibrate(&tp(&t), &cp(&chamber()), 5, 0).unwrap();
    let rec = fly(&t, &cal.table);
    for ax in 0..3 {
        let resid = peak(&rec, ax, true, true);
        let resid_clean = peak(&clean, ax, true, true);
        println!("axis {ax}: cooling residual {resid:.4e} (h = {h}), without hysteresis {resid_clean:.2e}");
        assert!(
            resid > 0.6 * h && resid < 1.4 * h,
            "axis {ax}: residual {resid}"
        );
        assert!(
            resid_clean < 0.1 * h,
            "axis {ax}: residual without hysteresis {resid_clean}"
        );
    }
}
