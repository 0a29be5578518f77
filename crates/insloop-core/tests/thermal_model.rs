//! Thermal dynamics and temperature sensor against analytic solutions and the
//! U.S. Standard Atmosphere 1976.

use insloop_core::environment::atmosphere::Isa;
use insloop_core::thermal::{
    TempSensor, TempSensorConfig, ThermalConfig, ThermalModel, ThermalModelConfig, ThermalParams,
};

/// The ambient the thermal model takes from the shared ISA, °C.
fn isa_temperature_c(h_m: f64, day_offset_c: f64) -> f64 {
    Isa {
        temperature_offset_k: day_offset_c,
    }
    .temperature_k(h_m)
        - 273.15
}

fn cfg(tau_s: f64, warmup_tau_s: f64, self_heating_c: f64, start: f64) -> ThermalModelConfig {
    ThermalModelConfig {
        start_temp_c: Some(start),
        tau_s,
        warmup_tau_s,
        self_heating_c,
        day_offset_c: 0.0,
    }
}

/// Checked parameters of an IMU with these dynamics (the rest default).
fn with_model(model: &ThermalModelConfig) -> ThermalParams {
    let t = ThermalConfig {
        model: model.clone(),
        ..ThermalConfig::default()
    };
    t.params("thermal").unwrap()
}

/// Checked parameters of an IMU with this temperature sensor.
fn with_sensor(sensor: &TempSensorConfig) -> ThermalParams {
    let t = ThermalConfig {
        sensor: sensor.clone(),
        ..ThermalConfig::default()
    };
    t.params("thermal").unwrap()
}

/// Step response of a first-order lag (Incropera & DeWitt 6th ed. eq. 5.6):
/// T(t) = T∞ + (T0 − T∞) e^{−t/τ}, T∞ = T_ISA(0) + S = 15 + 10 °C. The
/// discretisation is exact, so only round-off separates the two (1e-9 °C).
#[test]
fn val_first_order_step_matches_analytic_solution() {
    let (tau, dt) = (300.0, 0.01);
    let mut m = ThermalModel::new(&with_model(&cfg(tau, 0.0, 10.0, -5.0)), dt, 0.0).unwrap();
    let t_inf = 25.0;
    let mut worst: f64 = 0.0;
    let mut worst_rate: f64 = 0.0;
    for k in 1..=360_000 {
        let (t, dtdt) = m.step(0.0);
        let time = k as f64 * dt;
        let exact = t_inf + (-5.0 - t_inf) * (-time / tau).exp();
        let exact_rate = -(-5.0 - t_inf) / tau * (-time / tau).exp();
        worst = worst.max((t - exact).abs());
        worst_rate = worst_rate.max((dtdt - exact_rate).abs());
    }
    assert!(worst < 1e-9, "max |T − analytic| = {worst:e} °C");
    assert!(
        worst_rate < 1e-12,
        "max |dT/dt − analytic| = {worst_rate:e} °C/s"
    );
}

/// Power-on warm-up with a self-heating rise of its own time constant:
/// x' = (y − x)/τ, y = y0 e^{−t/τw} (x = T − T_amb − S_f, y = S − S_f) has the
/// closed form x = (x0 − A) e^{−t/τ} + A e^{−t/τw}, A = τw y0 /(τw − τ)
/// (linear ODE with exponential forcing, e.g. Boyce & DiPrima §3.5). Checked
/// for τw ≠ τ and for the degenerate τw = τ, x = (x0 + y0 t/τ) e^{−t/τ}.
#[test]
fn val_warmup_transient_matches_analytic_solution() {
    for (tau, tau_w) in [(600.0, 120.0), (200.0, 200.0)] {
        let (dt, s_f, t0) = (0.05, 12.0, 15.0);
        let mut m = ThermalModel::new(&with_model(&cfg(tau, tau_w, s_f, t0)), dt, 0.0).unwrap();
        let amb = isa_temperature_c(0.0, 0.0);
        let (x0, y0) = (t0 - amb - s_f, -s_f);
        let mut worst: f64 = 0.0;
        for k in 1..=72_000 {
            let (t, _) = m.step(0.0);
            let time = k as f64 * dt;
            let x = if tau_w == tau {
                (x0 + y0 * time / tau) * (-time / tau).exp()
            } else {
                let a = tau_w * y0 / (tau_w - tau);
                (x0 - a) * (-time / tau).exp() + a * (-time / tau_w).exp()
            };
            worst = worst.max((t - (amb + s_f + x)).abs());
        }
        assert!(worst < 1e-8, "τ={tau}, τw={tau_w}: max error {worst:e} °C");
    }
}

/// U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562), Table I, temperature at
/// geometric altitude Z: 0 m 288.150 K, 1 000 m 281.651 K, 5 000 m 255.676 K,
/// 10 000 m 223.252 K, 15 000 m 216.650 K. Table values are given to 1 mK.
#[test]
fn val_isa_temperature_matches_us_standard_atmosphere_1976() {
    for (z, t_k) in [
        (0.0, 288.150),
        (1000.0, 281.651),
        (5000.0, 255.676),
        (10_000.0, 223.252),
        (15_000.0, 216.650),
    ] {
        // The thermal model's ambient at power-on and after a step there.
        let mut m = ThermalModel::new(&with_model(&cfg(600.0, 0.0, 0.0, 20.0)), 0.1, z).unwrap();
        let t = m.ambient_c() + 273.15;
        assert!((t - t_k).abs() < 1.5e-3, "Z = {z} m: {t} K vs {t_k} K");
        m.step(z);
        assert_eq!(m.ambient_c(), m.ambient_at_c(z));
        assert!((isa_temperature_c(z, 0.0) + 273.15 - t_k).abs() < 1.5e-3);
    }
    let mut warm = cfg(600.0, 0.0, 0.0, 20.0);
    warm.day_offset_c = 7.5;
    let hot = ThermalModel::new(&with_model(&warm), 0.1, 1000.0)
        .unwrap()
        .ambient_c();
    assert!((hot - isa_temperature_c(1000.0, 0.0) - 7.5).abs() < 1e-12);
}

/// Temperature follows altitude through the ISA lapse rate: in a steady climb
/// at v the ambient falls at r = −0.0065·v K/s and a first-order lag settles
/// at T = T_target − r·τ (ramp response, Ogata *Modern Control Engineering*
/// 5th ed. §5-3); after the climb it settles at T_ISA(h_end) + S.
#[test]
fn val_temperature_follows_altitude_through_isa_lapse() {
    let (tau, dt, v, s_f) = (100.0, 0.1, 2.0, 8.0);
    let mut m = ThermalModel::new(&with_model(&cfg(tau, 0.0, s_f, 15.0 + s_f)), dt, 0.0).unwrap();
    let r = -0.0065 * v;
    let steps = (3000.0 / dt) as usize; // climb to 6 km
    let mut h = 0.0;
    for _ in 0..steps {
        h += v * dt;
        m.step(h);
    }
    let target = isa_temperature_c(h, 0.0) + s_f;
    // With geopotential altitude the lapse per geometric metre is scaled by
    // (r0/(r0 + h))² (USSA 1976 eq. 18); the ambient is held at its step-end
    // value, which leads the continuous ramp by Δt/2.
    let r_eff = r * (6_356_766.0_f64 / (6_356_766.0 + h)).powi(2);
    let expected = -r_eff * (tau - dt / 2.0);
    let lag = m.temp_c() - target;
    assert!(
        (lag - expected).abs() < 2e-4,
        "lag {lag} °C vs −rτ = {expected}"
    );
    for _ in 0..(20.0 * tau / dt) as usize {
        m.step(h);
    }
    assert!((m.temp_c() - target).abs() < 1e-6);
    // 6 km of climb cools the IMU by 6.5 K/km (less the geopotential 0.6 %).
    let drop = 15.0 + s_f - m.temp_c();
    assert!(
        (drop - 0.0065 * 6000.0 * 0.9991).abs() < 0.01,
        "drop {drop} K"
    );
}

/// Sensor lag is a first-order response (exact), the noise has the configured
/// σ (N = 100 000 readings: σ̂ has relative s.d. 1/√(2N) = 0.22 %, tolerance
/// 1.5 %), and readings are multiples of the resolution.
#[test]
fn val_temperature_sensor_lag_noise_resolution() {
    let dt = 0.01;
    let lag = TempSensorConfig {
        noise_c: 0.0,
        resolution_c: 0.0,
        lag_s: 3.0,
        period_s: 0.0,
    };
    let mut s = TempSensor::new(&with_sensor(&lag), dt, 0.0, 1, 0).unwrap();
    for k in 1..=3000 {
        let y = s.step(10.0);
        let exact = 10.0 * (1.0 - (-(k as f64) * dt / 3.0).exp());
        assert!((y - exact).abs() < 1e-10);
    }
    let noisy = TempSensorConfig {
        noise_c: 0.2,
        resolution_c: 0.0,
        lag_s: 0.0,
        period_s: 0.0,
    };
    let mut s = TempSensor::new(&with_sensor(&noisy), dt, 20.0, 7, 3).unwrap();
    let n = 100_000;
    let v: Vec<f64> = (0..n).map(|_| s.step(20.0) - 20.0).collect();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    assert!((sd / 0.2 - 1.0).abs() < 0.015, "σ̂ = {sd}");
    assert!(mean.abs() < 4.0 * 0.2 / (n as f64).sqrt(), "mean {mean}");
    let quant = TempSensorConfig {
        noise_c: 0.3,
        resolution_c: 0.0625,
        lag_s: 0.0,
        period_s: 0.1,
    };
    let mut s = TempSensor::new(&with_sensor(&quant), dt, 20.0, 7, 3).unwrap();
    let mut prev = s.reading_c();
    let mut changes = 0;
    for _ in 0..1000 {
        let y = s.step(20.0);
        let q = y / 0.0625;
        assert!(
            (q - q.round()).abs() < 1e-9,
            "{y} not a multiple of the LSB"
        );
        if y != prev {
            changes += 1;
        }
        prev = y;
    }
    // Sampled every 10 steps: at most 100 changes in 1000 steps.
    assert!(changes <= 100 && changes > 50, "{changes} changes");
}

/// Same seed → same readings; another run index → other readings.
#[test]
fn sensor_noise_is_keyed_by_seed_and_run() {
    let c = TempSensorConfig::default();
    let read = |seed, run| {
        let mut s = TempSensor::new(&with_sensor(&c), 0.01, 20.0, seed, run).unwrap();
        (0..100).map(|_| s.step(20.0)).collect::<Vec<_>>()
    };
    assert_eq!(read(3, 1), read(3, 1));
    assert_ne!(read(3, 1), read(3, 2));
}
