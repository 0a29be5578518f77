//! The thermal model and the IMU model together: the perturbation the thermal
//! stage hands to `imu::Imu` is exactly what the compensation inverts, and a
//! chamber calibration of the `thesis` IMU removes the temperature-induced
//! accelerometer error in flight.

// Per-axis loops index several parallel arrays (as in the library).
#![allow(clippy::needless_range_loop)]

mod common;

use insloop_core::attitude::{M3, V3};
use insloop_core::imu::{Axes, Imu, ImuConfig, SensorPerturbation};
use insloop_core::thermal::chamber::CHAMBER_IMU_SESSION;
use insloop_core::thermal::{
    calibrate_with, ChamberConfig, ChamberSensor, CompensationConfig, CompensationSource,
    CompensationTable, Compensator, ThermalConfig, ThermalStage,
};

const EPS: f64 = f64::EPSILON;

/// The shared third-order thermal IMU with a perfect temperature sensor (no
/// noise, LSB, lag or hold: T_meas = T); no dT/dt or hysteresis term (those
/// cannot be tabulated against T_meas).
fn cubic_thermal() -> ThermalConfig {
    let mut t = common::thermal::third_order_imu();
    t.model.tau_s = 100.0;
    t.sensor.noise_c = 0.0;
    t.sensor.resolution_c = 0.0;
    t.sensor.lag_s = 0.0;
    t.sensor.period_s = 0.0;
    t
}

/// A manoeuvring input (rad/s, m/s²) at time t.
fn input(t: f64) -> (V3, V3) {
    (
        V3::new(
            0.3 * t.sin(),
            -0.2 * (0.7 * t).cos(),
            0.1 + 0.05 * (0.3 * t).sin(),
        ),
        V3::new(
            1.0 + t.sin(),
            -2.0 + 0.5 * (1.3 * t).cos(),
            -9.8 + 0.5 * t.cos(),
        ),
    )
}

/// Air temperature of a chamber-like ramp, −20 → 60 °C over `span_s`.
fn air(t: f64, span_s: f64) -> f64 {
    -20.0 + 80.0 * (t / span_s).min(1.0)
}

/// What each sensing axis of `imu` picks up from airframe-axis input `x`:
/// u = (I + M)·C_sb·x — the quantity the compensation model raw = (1 + s)∘u + b
/// is written in (imu/mod.rs pipeline step 2).
fn sensed(imu: &Imu, cross: &M3, x: &V3) -> V3 {
    let x_s = imu.c_sb * x;
    x_s + cross * x_s
}

/// The exact compensation table of `imu` + `thermal`: the thermal polynomials
/// and, as c0 / d0, the IMU's own constant bias and scale factor.
fn exact_table(thermal: &ThermalConfig, imu: &Imu) -> CompensationTable {
    let mut t = CompensationTable::from_truth(thermal);
    for i in 0..3 {
        t.gyro_bias_poly_rad_s[i][0] = imu.gyro.bias[i];
        t.gyro_scale_poly_ppm[i][0] = imu.gyro.scale[i] * 1e6;
        t.accel_bias_poly_m_s2[i][0] = imu.accel.bias[i];
        t.accel_scale_poly_ppm[i][0] = imu.accel.scale[i] * 1e6;
    }
    t
}

/// Drive `imu_cfg` (no noise) through a ThermalStage over the ramp, rates and
/// increments, compensate with the exact table and return the worst
/// |corrected − u| / (ε·(max|x| + |b|)) (the rounding bound's multiple) and the
/// smallest worst-case uncompensated thermal error (to show the test can fail).
fn exact_inversion(imu_cfg: &ImuConfig) -> (f64, f64) {
    let thermal = cubic_thermal();
    let rate_hz = 100.0;
    let dt = 1.0 / rate_hz;
    let span = 1200.0;
    let mut stage = ThermalStage::new(&thermal.params("thermal").unwrap(), dt, 0.0, 7, 0).unwrap();
    let imu_p = imu_cfg.params("imu").unwrap();
    let mut imu_r = Imu::new(&imu_p, rate_hz, 7, 0).unwrap();
    let mut imu_i = Imu::new(&imu_p, rate_hz, 7, 0).unwrap();
    let table = exact_table(&thermal, &imu_r);
    let mut comp = Compensator::new(&table, true);
    let (mg, ma) = (imu_r.gyro.cross, imu_r.accel.cross);
    let (mut worst, mut raw_err) = (0.0_f64, [0.0_f64; 2]);
    let (mut t_lo, mut t_hi) = (f64::MAX, f64::MIN);
    for k in 1..=(span / dt) as usize {
        let t = k as f64 * dt;
        let o = stage.step_ambient(air(t, span));
        assert_eq!(o.temp_meas_c, o.temp_c, "perfect sensor");
        t_lo = t_lo.min(o.temp_c);
        t_hi = t_hi.max(o.temp_c);
        let p = &o.perturbation;
        let (w, f) = input(t);
        let (u_g, u_a) = (sensed(&imu_r, &mg, &w), sensed(&imu_r, &ma, &f));
        let b_g = (imu_r.gyro.bias + p.gyro_bias_rad_s).abs();
        let b_a = (imu_r.accel.bias + p.accel_bias_m_s2).abs();
        // Rates.
        let out = imu_r.step_rates(&w, &f, p);
        let (mut g, mut a) = (out.gyro, out.accel);
        raw_err[0] = raw_err[0].max((g - u_g).amax());
        raw_err[1] = raw_err[1].max((a - u_a).amax());
        comp.apply_rates(o.temp_meas_c, &mut g, &mut a);
        // Increments over the step (ideal Δθ = ω·Δt, Δv = f·Δt).
        let out = imu_i.step_increments(&(w * dt), &(f * dt), p);
        let (mut dth, mut dv) = (out.gyro, out.accel);
        comp.apply_increments(o.temp_meas_c, dt, &mut dth, &mut dv);
        for i in 0..3 {
            // Rounding scale of a component: the largest input it is mixed
            // from (installation and cross-axis terms mix the axes; Δx/Δt·Δt
            // rounds the increments' input) plus the bias.
            let bound_g = EPS * (w.amax().max(u_g.amax()) + b_g[i]);
            let bound_a = EPS * (f.amax().max(u_a.amax()) + b_a[i]);
            worst = worst
                .max((g[i] - u_g[i]).abs() / bound_g)
                .max((a[i] - u_a[i]).abs() / bound_a)
                .max((dth[i] - u_g[i] * dt).abs() / (bound_g * dt))
                .max((dv[i] - u_a[i] * dt).abs() / (bound_a * dt));
        }
    }
    // The ramp covers the calibrated range it is meant to test.
    assert!(t_lo < 0.0 && t_hi > 60.0, "IMU went {t_lo} … {t_hi} °C");
    (worst, raw_err[0].min(raw_err[1]))
}

/// raw = (1 + s(T))∘u + b(T) from the IMU pipeline, corrected =
/// (raw − b̂)/(1 + ŝ) with the true table: the compensation is the exact
/// inverse (thermal/compensation.rs, PX4 `TemperatureCompensation`), so the
/// output equals the ideal input to rounding — within 8 ε (max|x| + |b|) per
/// component (a few ulps from the products and the division; the
/// uncompensated error is ~1e12 times that).
#[test]
fn thermal_perturbation_is_undone_exactly_by_the_true_table() {
    let (worst, raw) = exact_inversion(&ImuConfig::default());
    println!(
        "ideal IMU: worst |corrected − input| = {worst:.2} ε(max|x|+|b|), raw error ≥ {raw:.2e}"
    );
    assert!(worst <= 8.0, "{worst} × the rounding bound");
    assert!(
        raw > 1e-4,
        "the thermal error is there before compensation ({raw})"
    );
}

/// The same with the IMU's own constant errors on — bias, scale factor, the
/// seed's cross-axis terms, general non-orthogonality and installation
/// misalignment (no noise): with c0, d0 = the IMU's bias and scale factor the
/// compensation returns u = (I + M)·C_sb·x, the input after installation and
/// cross-axis coupling, to rounding. This pins the pipeline's order: the
/// channel gain (1 + k + s) scales everything the axis senses, the bias is
/// added after it. (Scaling only the axis's own input, as a first-order model
/// would, leaves k·M·x ≈ 2e-3·3e-3·10 m/s² = 6e-5 m/s², ~1e11 ε.)
#[test]
fn compensation_returns_the_sensed_input_with_the_imus_own_errors_on() {
    let mut c = ImuConfig {
        install_misalignment_deg: Axes::from([0.2, -0.1, 0.3]),
        ..ImuConfig::default()
    };
    c.gyro.bias_deg_h = Axes::from([36.0, -18.0, 72.0]);
    c.gyro.scale_factor_ppm = Axes::from([2000.0, -1500.0, 1000.0]);
    c.gyro.cross_axis_skew_mrad = Axes::from([1.0, -2.0, 3.0]);
    c.gyro.misalignment_mrad = Axes::Many(vec![0.5, -0.4, 0.3, 0.2, -0.1, 0.6]);
    c.accel.bias_mg = Axes::from([5.0, -3.0, 2.0]);
    c.accel.scale_factor_ppm = Axes::from([-2000.0, 3000.0, 1500.0]);
    c.accel.cross_axis_skew_mrad = Axes::from([-1.0, 2.0, 1.5]);
    c.accel.misalignment_mrad = Axes::Many(vec![0.3, 0.2, -0.5, 0.4, 0.1, -0.2]);
    let (worst, raw) = exact_inversion(&c);
    println!("IMU with constant errors: worst {worst:.2} ε(max|x|+|b|), raw error ≥ {raw:.2e}");
    assert!(worst <= 8.0, "{worst} × the rounding bound");
    assert!(raw > 1e-4);
}

/// The temperature-induced accelerometer error in flight of the `thesis` IMU
/// (IMU preset: MO bias, AR(1) noise) with the `thesis` thermal preset
/// (second order, no hysteresis), before and after compensation with a table
/// from the simulated chamber (default soak, −10…50 °C, fitted at the matching
/// order 2, the chamber running the same IMU model). "Temperature-induced" =
/// output − the output of the same IMU without the thermal perturbation (same
/// seed and run: its noise is identical and additive, so it cancels exactly;
/// after compensation the constant offset c0 ≈ MO is removed too, which the
/// peak-to-peak ignores). The flight ramp (air 15 → 40 °C over 1 h, IMU 15 →
/// ≈ 50 °C) stays inside the calibrated range.
///
/// Expected cut: the uncompensated range is c1·ΔT ≈ (2…3.5e-3 m/s²/°C)·35 °C
/// ≈ 0.07–0.12 m/s² (+ 5 ppm/°C scale through g); after compensation what is
/// left is the reading noise of T_meas (0.05 °C ⇒ σ ≈ 1.7e-4 m/s² on y,
/// ±4.5σ over 36 000 readings ≈ 1.5e-3 m/s² peak-to-peak) and the fit error
/// (σ(ĉ) ~1e-5 m/s²), i.e. a ratio ~80 — so ≥ 10× holds with margin, while a
/// wrong sign or unit of any coefficient, a table used at the wrong
/// temperature or a compensation not applied fails it.
#[test]
fn val_thesis_chamber_calibration_cuts_thermal_accel_error_tenfold() {
    let (seed, run) = (11, 0);
    // The static polynomial is what a chamber calibrates; the preset's
    // thermal-gradient term (∝ dT/dt) is by design beyond it, so it is off.
    let mut thermal = ThermalConfig::thesis();
    thermal.accel.dtdt_bias_m_s2_per_c_s = [0.0; 3];
    let thermal = thermal.params("thermal").unwrap();
    let imu_p = ImuConfig::preset("thesis").unwrap().params("imu").unwrap();
    let comp_cfg = CompensationConfig {
        enabled: true,
        source: CompensationSource::Chamber,
        calibration: Default::default(),
        table: None,
        chamber: ChamberConfig {
            order: 2,
            ..ChamberConfig::default()
        },
    };
    let mut comp = comp_cfg
        .params("compensation")
        .unwrap()
        .build_with(&thermal, ChamberSensor::Imu(&imu_p), seed, run)
        .unwrap();
    let rate_hz = 100.0;
    let dt = 1.0 / rate_hz;
    let span = 3600.0;
    let mut stage = ThermalStage::new(&thermal, dt, 0.0, seed, run).unwrap();
    let mut imu = Imu::new(&imu_p, rate_hz, seed, run).unwrap();
    let mut reference = Imu::new(&imu_p, rate_hz, seed, run).unwrap();
    let none = SensorPerturbation::default();
    // A tilted, stationary IMU: every accelerometer carries part of g.
    let f_b = V3::new(0.3, -0.4, -0.866) * 9.81;
    let w_b = V3::new(1e-5, 2e-5, -3e-5);
    let (mut lo, mut hi) = ([[f64::MAX; 3]; 2], [[f64::MIN; 3]; 2]);
    let (mut sum, mut sum2) = ([[0.0; 3]; 2], [[0.0; 3]; 2]);
    let n = (span / dt) as usize;
    for k in 1..=n {
        let t = k as f64 * dt;
        let o = stage.step_ambient(15.0 + 25.0 * t / span);
        let raw = imu.step_rates(&w_b, &f_b, &o.perturbation);
        let base = reference.step_rates(&w_b, &f_b, &none).accel;
        let (mut g, mut a) = (raw.gyro, raw.accel);
        comp.apply_rates(o.temp_meas_c, &mut g, &mut a);
        for (j, e) in [raw.accel - base, a - base].iter().enumerate() {
            for i in 0..3 {
                lo[j][i] = lo[j][i].min(e[i]);
                hi[j][i] = hi[j][i].max(e[i]);
                sum[j][i] += e[i];
                sum2[j][i] += e[i] * e[i];
            }
        }
    }
    assert!(stage.model.temp_c() > 45.0, "the IMU warmed up");
    for i in 0..3 {
        let ptp = |j: usize| hi[j][i] - lo[j][i];
        let sd = |j: usize| {
            let m = sum[j][i] / n as f64;
            (sum2[j][i] / n as f64 - m * m).max(0.0).sqrt()
        };
        let (before, after) = (ptp(0), ptp(1));
        println!(
            "accel {}: peak-to-peak {before:.3e} → {after:.3e} m/s² ({:.0}×), s.d. {:.3e} → {:.3e} ({:.0}×)",
            ["x", "y", "z"][i],
            before / after,
            sd(0),
            sd(1),
            sd(0) / sd(1)
        );
        assert!(
            before > 0.05,
            "axis {i}: thermal error {before} too small to test"
        );
        assert!(
            before >= 10.0 * after,
            "axis {i}: only {:.1}×",
            before / after
        );
    }
}

/// The chamber running the IMU model (thesis preset: white-like AR(1)
/// noise, no cross-axis terms, so the fit's model is complete) recovers the
/// thermal polynomial and, as c0, the IMU's systematic bias MO = 0.00049 m/s²
/// (DESIGN.md §2), each within 4σ of the fit (P(fail) ≈ 6e-5 per coefficient
/// for a correct σ under Gauss–Markov). It reports the unit's constant errors,
/// refuses the white-noise sensor's constant-error keys, and its noise is not
/// the flight IMU's (another power-on: streams `thermal.chamber.imu.*`).
#[test]
fn chamber_with_the_imu_model_recovers_the_thesis_coefficients() {
    // The static polynomial is what a chamber calibrates; the preset's
    // thermal-gradient term (∝ dT/dt) is by design beyond it, so it is off.
    let mut thermal = ThermalConfig::thesis();
    thermal.accel.dtdt_bias_m_s2_per_c_s = [0.0; 3];
    let thermal = thermal.params("thermal").unwrap();
    let imu_p = ImuConfig::preset("thesis").unwrap().params("imu").unwrap();
    let chamber = ChamberConfig {
        order: 2,
        soak_dwell_s: 1500.0,
        ..ChamberConfig::default()
    };
    let chamber_p = chamber.params("chamber").unwrap();
    let r = calibrate_with(&thermal, &chamber_p, ChamberSensor::Imu(&imu_p), 5, 0).unwrap();
    assert_eq!(r.data.accel_bias0_m_s2, [0.00049; 3]);
    assert_eq!(r.data.accel_scale0, [0.0; 3]);
    let tab = &r.table;
    let sig = tab.accel_bias_poly_sigma_m_s2.unwrap();
    for i in 0..3 {
        let truth = [
            0.00049,
            thermal.accel.bias_poly_m_s2_per_c[i][0],
            thermal.accel.bias_poly_m_s2_per_c[i][1],
        ];
        for k in 0..3 {
            let (e, s) = (tab.accel_bias_poly_m_s2[i][k], sig[i][k]);
            assert!(
                (e - truth[k]).abs() <= 4.0 * s,
                "axis {i} c{k}: {e:e} vs {:e} ± {s:e}",
                truth[k]
            );
        }
    }
    // Same (seed, run) → same table; the white-noise chamber differs.
    let again = calibrate_with(&thermal, &chamber_p, ChamberSensor::Imu(&imu_p), 5, 0).unwrap();
    assert_eq!(again.table, r.table);
    let white = calibrate_with(&thermal, &chamber_p, ChamberSensor::White, 5, 0).unwrap();
    assert_ne!(white.table, r.table);
    // The chamber's IMU is another power-on of the flight unit: same scale
    // factor and misalignment draws, own turn-on bias and noise.
    let consumer = ImuConfig::preset("consumer")
        .unwrap()
        .params("imu")
        .unwrap();
    let mut flight = Imu::new(&consumer, 100.0, 5, 0).unwrap();
    let mut bench = Imu::power_on(&consumer, 100.0, 5, 0, CHAMBER_IMU_SESSION).unwrap();
    assert_eq!(flight.accel.scale, bench.accel.scale);
    assert_eq!(flight.gyro.cross, bench.gyro.cross);
    assert_ne!(flight.accel.bias, bench.accel.bias);
    let z = V3::zeros();
    let none = SensorPerturbation::default();
    let (a, b) = (
        flight.step_rates(&z, &z, &none),
        bench.step_rates(&z, &z, &none),
    );
    assert_ne!(a.gyro_err - flight.gyro.bias, b.gyro_err - bench.gyro.bias);
    // Constant errors belong to the IMU config, not the chamber.
    let bad = ChamberConfig {
        accel_bias0_m_s2: [0.01, 0.0, 0.0],
        ..chamber
    };
    let bad = bad.params("chamber").unwrap();
    let e = calibrate_with(&thermal, &bad, ChamberSensor::Imu(&imu_p), 5, 0).unwrap_err();
    assert!(e.to_string().starts_with("chamber.accel_bias0_m_s2"), "{e}");
}
