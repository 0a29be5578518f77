//! IMU temperature: thermal dynamics, the on-board temperature sensor,
//! temperature-dependent sensor errors, thermal-chamber calibration and
//! compensation (equations and parameters in docs/arch-thermal.md).
//!
//! Data flow each step (DESIGN.md §4):
//!
//! ```text
//! altitude ─► ThermalModel ─► T_true, dT/dt ─► ThermalErrors ─► SensorPerturbation ─► IMU model
//!                                   │
//!                                   └─► TempSensor ─► T_meas ─► Compensator (raw → corrected) ─► SINS
//! ```
//!
//! The compensation only ever sees `T_meas`; the errors only ever see the truth.
//! [`ThermalStage`] bundles the first three stages for the closed loop.
//!
//! Modules, each one model: `model` (dynamics), `sensor` (temperature
//! sensor), `errors` (temperature → bias, scale factor), `compensation` (the
//! table and its inverse of the sensor equation), `chamber` (the simulated
//! thermal-chamber run), `fit` (least squares → table with covariance),
//! `calibration` (where the compensation table comes from: chamber + fit,
//! truth or a given table). A [`ThermalConfig`] is checked once, by
//! [`ThermalConfig::params`]; every run-time constructor takes the
//! resulting [`ThermalParams`].

pub mod calibration;
pub mod chamber;
pub mod compensation;
pub mod errors;
pub mod fit;
pub mod model;
pub mod sensor;

pub use calibration::{
    calibrate, calibrate_with, CalibrationScope, CompensationConfig, CompensationParams,
    CompensationSource,
};
pub use chamber::{
    chamber_plan, run_chamber, run_chamber_with, ChamberConfig, ChamberData, ChamberParams,
    ChamberPlan, ChamberProfile, ChamberSensor,
};
pub use compensation::{CompensationTable, Compensator, SensorPolys};
pub use errors::{AccelThermalConfig, GyroThermalConfig, ThermalErrors};
pub use fit::{AxisFit, CalibrationResult, SensorFit};
pub use model::{ThermalModel, ThermalModelConfig};
pub use sensor::{TempSensor, TempSensorConfig};

use crate::attitude::V3;
use crate::error::{Error, Result};
use crate::imu::SensorPerturbation;
use serde::{Deserialize, Serialize, Serializer};
use std::ops::Deref;

/// The flight the `thesis` preset's coefficients are set for: (time s,
/// altitude m) breakpoints, linear in between — 10 min on the ground, climb at
/// 3 m/s to 1 000 m, cruise to 1 h.
pub const THESIS_REFERENCE_FLIGHT: [(f64, f64); 4] = [
    (0.0, 0.0),
    (600.0, 0.0),
    (600.0 + 1000.0 / 3.0, 1000.0),
    (3600.0, 1000.0),
];

/// Thermal description of one IMU: dynamics, temperature sensor and the
/// temperature-dependent error coefficients (the truth the simulation applies).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ThermalConfig {
    /// Reference temperature of the error polynomials, °C (x = T − t_ref_c).
    pub t_ref_c: f64,
    /// Temperature reversal over which the hysteresis switches branch, °C.
    pub hysteresis_width_c: f64,
    pub model: ThermalModelConfig,
    pub sensor: TempSensorConfig,
    pub accel: AccelThermalConfig,
    pub gyro: GyroThermalConfig,
}

impl Default for ThermalConfig {
    /// A thermally perfect IMU (no temperature-dependent errors) with typical
    /// dynamics and sensor; presets give the errors.
    fn default() -> Self {
        Self {
            t_ref_c: 25.0,
            hysteresis_width_c: 2.0,
            model: ThermalModelConfig::default(),
            sensor: TempSensorConfig::default(),
            accel: AccelThermalConfig::default(),
            gyro: GyroThermalConfig::default(),
        }
    }
}

impl ThermalConfig {
    /// The thermal part of the `thesis` IMU preset. The thesis gives no thermal
    /// coefficients, only its result table (DESIGN.md §2), so these are chosen
    /// for its POST figures — temperature-induced bias ranges 0.014649 /
    /// 0.024414 / 0.012878 m/s² and 2.4e-8 / 2.7e-8 / 5e-9 rad/s — over the
    /// *reference flight* [`THESIS_REFERENCE_FLIGHT`]: power-on at the ISA
    /// ground temperature (15 °C), 10 min on the ground (self-heating 12 °C,
    /// warm-up 120 s, case τ 600 s), climb at 3 m/s to 1 000 m, cruise to 1 h.
    /// The IMU then goes 15.0 → 22.5 °C and cools back by the lapse rate; with
    /// b = c1·(x + q·x²), q = 0.005 /°C, x = T − 25 °C, the range of (x + q x²)
    /// over that flight is 7.014 °C, so c1 = POST / 7.014 °C. c1 ≈ 2e-3 m/s²/°C
    /// ≈ 0.2 mg/°C is typical of MEMS accelerometers (Bosch BMI088 datasheet:
    /// offset TCO ≤ 0.2 mg/K); the gyro figures are navigation grade
    /// (≈ 7e-4 °/h/°C). Accelerometer scale factor 5 ppm/°C on every axis (it
    /// adds ~3 % to the z range through g); no gyro thermal scale factor and
    /// no thermal-gradient term (docs/arch-thermal.md, "`thesis` preset").
    pub fn thesis() -> Self {
        let post_a = [0.014_649, 0.024_414, 0.012_878];
        let post_g = [2.4e-8, 2.7e-8, 5e-9];
        let range = 7.014;
        let q = 0.005;
        let poly = |p: f64| [p / range, q * p / range, 0.0];
        Self {
            t_ref_c: 25.0,
            hysteresis_width_c: 2.0,
            model: ThermalModelConfig {
                start_temp_c: None,
                tau_s: 600.0,
                warmup_tau_s: 120.0,
                self_heating_c: 12.0,
                day_offset_c: 0.0,
            },
            sensor: TempSensorConfig {
                noise_c: 0.05,
                resolution_c: 1.0 / 256.0,
                lag_s: 2.0,
                period_s: 0.1,
            },
            accel: AccelThermalConfig {
                bias_poly_m_s2_per_c: post_a.map(poly),
                scale_poly_ppm_per_c: [[5.0, 0.0, 0.0]; 3],
                // No thermal-gradient (∝ dT/dt) term: a static polynomial
                // compensation cannot remove it, so any such term leaves a
                // temperature-induced residual after compensation, against the
                // thesis's POST = 0 with compensation (a term sized for the
                // compensated SIGMA row left POST 0.004–0.008 m/s²).
                dtdt_bias_m_s2_per_c_s: [0.0; 3],
                hysteresis_m_s2: [0.0; 3],
            },
            gyro: GyroThermalConfig {
                bias_poly_rad_s_per_c: post_g.map(poly),
                // No thermal gyro scale factor: the thesis's gyro POST
                // (≤ 2.7e-8 rad/s) bounds it. In the thesis flight the body
                // rates reach ~0.5 rad/s, so 5 ppm/°C over its ~7 °C range
                // already gives a 2.5e-4 rad/s temperature-induced range.
                scale_poly_ppm_per_c: [[0.0; 3]; 3],
                dtdt_bias_rad_s_per_c_s: [0.0; 3],
                hysteresis_rad_s: [0.0; 3],
            },
        }
    }

    /// A named preset: `none` (no thermal errors) or `thesis`.
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "none" | "default" => Ok(Self::default()),
            "thesis" => Ok(Self::thesis()),
            _ => Err(Error::config(
                "thermal.preset",
                format!("unknown preset {name:?} (expected one of: none, thesis)"),
            )),
        }
    }

    /// Check ranges — the one check of a thermal configuration — and wrap
    /// the result; errors name the key under `prefix` (e.g. `thermal`).
    pub fn params(&self, prefix: &str) -> Result<ThermalParams> {
        self.validate(prefix)?;
        Ok(ThermalParams { cfg: self.clone() })
    }

    fn validate(&self, prefix: &str) -> Result<()> {
        finite(prefix, "t_ref_c", self.t_ref_c)?;
        positive(prefix, "hysteresis_width_c", self.hysteresis_width_c)?;
        self.model.validate(&join(prefix, "model"))?;
        self.sensor.validate(&join(prefix, "sensor"))?;
        self.accel.validate(&join(prefix, "accel"))?;
        self.gyro.validate(&join(prefix, "gyro"))?;
        Ok(())
    }
}

/// A validated [`ThermalConfig`], made only by [`ThermalConfig::params`]:
/// what the thermal model, sensor, errors, stage and chamber are built from.
/// Reads as the configuration (`Deref`) and serialises as it.
#[derive(Clone, Debug, PartialEq)]
pub struct ThermalParams {
    cfg: ThermalConfig,
}

impl Deref for ThermalParams {
    type Target = ThermalConfig;
    fn deref(&self) -> &ThermalConfig {
        &self.cfg
    }
}

impl Serialize for ThermalParams {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.cfg.serialize(s)
    }
}

impl ThermalParams {
    /// A named preset (see [`ThermalConfig::preset`]), validated.
    pub fn preset(name: &str) -> Result<Self> {
        ThermalConfig::preset(name)?.params("thermal")
    }

    /// Parse from a TOML table (deny unknown keys) and validate; errors name
    /// the key path below `prefix`.
    pub fn from_toml_value(value: toml::Value, prefix: &str) -> Result<Self> {
        let cfg: ThermalConfig = crate::scenario::from_toml_value(value, prefix)?;
        cfg.params(prefix)
    }

    /// The configuration these parameters were validated from.
    pub fn config(&self) -> &ThermalConfig {
        &self.cfg
    }
}

/// The thermal stages that run before the IMU model: dynamics, sensor, errors.
#[derive(Clone, Debug)]
pub struct ThermalStage {
    pub model: ThermalModel,
    pub sensor: TempSensor,
    pub errors: ThermalErrors,
}

/// What the thermal stages produce in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThermalOutput {
    /// True IMU temperature, °C.
    pub temp_c: f64,
    /// Its rate, °C/s.
    pub dtdt_c_s: f64,
    /// Reading of the on-board temperature sensor, °C (all compensation sees).
    pub temp_meas_c: f64,
    /// Temperature-dependent errors for the IMU model to add.
    pub perturbation: SensorPerturbation,
}

impl ThermalStage {
    /// Build at the initial altitude; `dt_s` is the simulation step. The sensor
    /// noise comes from `rng::stream(seed, run, "thermal.sensor")`.
    pub fn new(p: &ThermalParams, dt_s: f64, alt0_m: f64, seed: u64, run: u64) -> Result<Self> {
        let model = ThermalModel::new(p, dt_s, alt0_m)?;
        let sensor = TempSensor::new(p, dt_s, model.temp_c(), seed, run)?;
        let errors = ThermalErrors::new(p, model.temp_c());
        Ok(Self {
            model,
            sensor,
            errors,
        })
    }

    /// Advance one step at altitude `alt_m` (geometric, m).
    #[inline]
    pub fn step(&mut self, alt_m: f64) -> ThermalOutput {
        let (temp_c, dtdt_c_s) = self.model.step(alt_m);
        self.finish(temp_c, dtdt_c_s)
    }

    /// Advance one step with the ambient temperature given directly (chamber).
    #[inline]
    pub fn step_ambient(&mut self, ambient_c: f64) -> ThermalOutput {
        let (temp_c, dtdt_c_s) = self.model.step_ambient(ambient_c);
        self.finish(temp_c, dtdt_c_s)
    }

    /// As [`ThermalStage::step_ambient`] when nothing reads the output (the
    /// chamber's dwells): the same state afterwards — model, sensor (its noise
    /// stream advances alike) and hysteresis — without evaluating the error
    /// polynomials, which were most of a dwell's cost.
    #[inline]
    pub fn advance_ambient(&mut self, ambient_c: f64) {
        let (temp_c, _) = self.model.step_ambient(ambient_c);
        self.sensor.step(temp_c);
        self.errors.advance(temp_c);
    }

    #[inline]
    fn finish(&mut self, temp_c: f64, dtdt_c_s: f64) -> ThermalOutput {
        let temp_meas_c = self.sensor.step(temp_c);
        let perturbation = self.errors.step(temp_c, dtdt_c_s);
        ThermalOutput {
            temp_c,
            dtdt_c_s,
            temp_meas_c,
            perturbation,
        }
    }
}

/// The thermal stages' outputs along an altitude profile, one entry per step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ThermalSeries {
    /// True IMU temperature, °C.
    pub temp_c: Vec<f64>,
    /// On-board temperature reading, °C.
    pub temp_meas_c: Vec<f64>,
    /// dT/dt, °C/s.
    pub dtdt_c_s: Vec<f64>,
    /// Ambient air temperature, °C.
    pub ambient_c: Vec<f64>,
    /// Temperature-dependent errors per step.
    pub accel_bias_m_s2: Vec<V3>,
    pub accel_scale: Vec<V3>,
    pub gyro_bias_rad_s: Vec<V3>,
    pub gyro_scale: Vec<V3>,
}

/// Run a [`ThermalStage`] powered on at `alt_m[0]` through the altitude
/// profile `alt_m` (one step of `dt_s` per entry, geometric m).
pub fn thermal_series(
    p: &ThermalParams,
    alt_m: &[f64],
    dt_s: f64,
    seed: u64,
    run: u64,
) -> Result<ThermalSeries> {
    let Some(&alt0) = alt_m.first() else {
        return Err(Error::input("alt_m: empty"));
    };
    let mut stage = ThermalStage::new(p, dt_s, alt0, seed, run)?;
    let n = alt_m.len();
    let mut s = ThermalSeries {
        temp_c: Vec::with_capacity(n),
        temp_meas_c: Vec::with_capacity(n),
        dtdt_c_s: Vec::with_capacity(n),
        ambient_c: Vec::with_capacity(n),
        ..Default::default()
    };
    for &h in alt_m {
        let o = stage.step(h);
        s.temp_c.push(o.temp_c);
        s.temp_meas_c.push(o.temp_meas_c);
        s.dtdt_c_s.push(o.dtdt_c_s);
        s.ambient_c.push(stage.model.ambient_c());
        s.accel_bias_m_s2.push(o.perturbation.accel_bias_m_s2);
        s.accel_scale.push(o.perturbation.accel_scale);
        s.gyro_bias_rad_s.push(o.perturbation.gyro_bias_rad_s);
        s.gyro_scale.push(o.perturbation.gyro_scale);
    }
    Ok(s)
}

// ---- config helpers (shared by the thermal configs) ----

pub(crate) use crate::scenario::join_key as join;

pub(crate) fn finite(prefix: &str, key: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::config(
            join(prefix, key),
            format!("must be a finite number, got {v}"),
        ))
    }
}

pub(crate) fn positive(prefix: &str, key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            join(prefix, key),
            format!("must be > 0, got {v}"),
        ))
    }
}

pub(crate) fn non_negative(prefix: &str, key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            join(prefix, key),
            format!("must be ≥ 0, got {v}"),
        ))
    }
}

pub(crate) fn finite_all(prefix: &str, key: &str, v: &[f64]) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::config(
                format!("{}[{i}]", join(prefix, key)),
                format!("must be a finite number, got {x}"),
            ));
        }
    }
    Ok(())
}

pub(crate) fn finite_rows<const N: usize>(
    prefix: &str,
    key: &str,
    v: &[[f64; N]; 3],
) -> Result<()> {
    for (i, row) in v.iter().enumerate() {
        finite_all(prefix, &format!("{key}[{i}]"), row)?;
    }
    Ok(())
}
