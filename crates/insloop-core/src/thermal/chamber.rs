//! The simulated thermal-chamber run of a static IMU: the data the fit
//! ([`super::fit`]) turns into a compensation table.
//!
//! The air temperature follows a soak profile (set-points held for a dwell,
//! then recorded) or a ramp; the IMU's temperature follows the air through
//! its own thermal model (+ self-heating), read by its own sensor. The IMU is
//! set in six positions — each axis up and down (IEEE Std 1293-1998 Annex A
//! and IEEE Std 836 six-position test; Titterton & Weston 2nd ed. §8.4.2.3) —
//! so each accelerometer sees +g, −g and 0, and each gyro ±Ω sinφ (± the
//! rate-table rate, if any) and the horizontal Earth rate: bias and scale
//! factor separate at every temperature. Samples are averaged over bins of
//! `average_s`; each bin is one least-squares row.
//!
//! What produces the raw samples ([`ChamberSensor`]):
//! - `White` (the default of [`run_chamber`]): the sensor equation
//!   ([`SensorError::raw`]) raw = (1 + s0 + s(T))∘u + b0 + b(T) + white noise,
//!   σ per sample, from the streams `thermal.chamber.gyro` /
//!   `thermal.chamber.accel`, with b0, s0 the chamber keys `*_bias0_*`,
//!   `*_scale0_ppm`;
//! - `Imu(&ImuParams)`: the IMU model ([`Imu`]) with the thermal errors added
//!   through [`crate::imu::SensorPerturbation`] — the same pipeline as in
//!   flight (cross-axis, AR(1), bias instability, quantisation …). It is
//!   another power-on of the same unit ([`Imu::power_on`]): the unit's
//!   scale-factor and misalignment draws equal the flight IMU's of the same
//!   (seed, run); turn-on bias and noise come from `thermal.chamber.imu.*`
//!   streams. No installation misalignment: the fixture holds the IMU case.
//!
//! The temperature reading uses the stream `thermal.chamber.sensor`.

use super::errors::ThermalErrors;
use super::model::ThermalModel;
use super::sensor::TempSensor;
use super::{finite, finite_all, join, non_negative, positive, ThermalParams, ThermalStage};
use crate::attitude::{M3, V3};
use crate::earth::Earth;
use crate::error::{Error, Result};
use crate::imu::{Imu, ImuParams, SensorError, SensorPerturbation};
use crate::rng;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize, Serializer};
use std::ops::Deref;

/// Temperature profile of the chamber.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum ChamberProfile {
    /// Hold each set-point for a dwell, then record every position.
    #[default]
    Soak,
    /// For each position: settle at the start, ramp to the end while recording.
    Ramp,
}

impl ChamberProfile {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "soak" => Some(Self::Soak),
            "ramp" => Some(Self::Ramp),
            _ => None,
        }
    }
}

/// The chamber run and the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ChamberConfig {
    pub profile: ChamberProfile,
    /// Polynomial order of the fit, 1..3.
    pub order: usize,
    /// Number of static positions (six-position: each axis up and down).
    pub positions: usize,
    /// Soak: air set-points, °C, in the order visited.
    pub soak_temps_c: Vec<f64>,
    /// Dwell before recording at a set-point (soak) or before a ramp, s.
    pub soak_dwell_s: f64,
    /// Soak: recording time per position per set-point, s.
    pub record_s: f64,
    /// Ramp: air temperature at start and end, °C, and rate, °C/min.
    pub ramp_start_c: f64,
    pub ramp_end_c: f64,
    pub ramp_rate_c_per_min: f64,
    /// IMU sample rate in the chamber, Hz.
    pub sample_rate_hz: f64,
    /// Samples are averaged over bins of this length; each bin is one LS row, s.
    pub average_s: f64,
    /// Chamber site.
    pub lat_deg: f64,
    pub alt_m: f64,
    /// Rate of a rate table turning about the vertical, °/s (0 = static).
    pub rate_table_deg_s: f64,
    /// White noise of one sample, per axis (white-noise sensor only; the IMU
    /// model has its own noise).
    pub accel_noise_m_s2: f64,
    pub gyro_noise_rad_s: f64,
    /// Temperature-independent bias and scale error of the IMU under test
    /// (the fit's c0, d0 recover them; white-noise sensor only — must stay
    /// zero with the IMU model, whose configuration holds them).
    pub accel_bias0_m_s2: [f64; 3],
    pub gyro_bias0_rad_s: [f64; 3],
    pub accel_scale0_ppm: [f64; 3],
    pub gyro_scale0_ppm: [f64; 3],
}

impl Default for ChamberConfig {
    fn default() -> Self {
        Self {
            profile: ChamberProfile::Soak,
            order: 3,
            positions: 6,
            soak_temps_c: vec![-10.0, 0.0, 10.0, 20.0, 30.0, 40.0, 50.0],
            soak_dwell_s: 3000.0,
            record_s: 60.0,
            ramp_start_c: -10.0,
            ramp_end_c: 50.0,
            ramp_rate_c_per_min: 0.5,
            sample_rate_hz: 100.0,
            average_s: 1.0,
            lat_deg: 55.75,
            alt_m: 150.0,
            rate_table_deg_s: 0.0,
            // Thesis AR(1) drive levels C (DESIGN.md §2), white here.
            accel_noise_m_s2: 0.003,
            gyro_noise_rad_s: 5.7e-4,
            accel_bias0_m_s2: [0.0; 3],
            gyro_bias0_rad_s: [0.0; 3],
            accel_scale0_ppm: [0.0; 3],
            gyro_scale0_ppm: [0.0; 3],
        }
    }
}

impl ChamberConfig {
    /// Check ranges — the one check of a chamber configuration — and wrap
    /// the result; errors name the key under `prefix` (e.g. `chamber`).
    pub fn params(&self, prefix: &str) -> Result<ChamberParams> {
        self.validate(prefix)?;
        Ok(ChamberParams { cfg: self.clone() })
    }

    pub(super) fn validate(&self, prefix: &str) -> Result<()> {
        let key = |k: &str| join(prefix, k);
        if !(1..=3).contains(&self.order) {
            return Err(Error::config(
                key("order"),
                format!("must be 1, 2 or 3, got {}", self.order),
            ));
        }
        if self.positions != 6 {
            return Err(Error::config(
                key("positions"),
                format!(
                    "only the six-position test is implemented, got {}",
                    self.positions
                ),
            ));
        }
        positive(prefix, "sample_rate_hz", self.sample_rate_hz)?;
        positive(prefix, "average_s", self.average_s)?;
        if self.average_s * self.sample_rate_hz < 1.0 {
            return Err(Error::config(key("average_s"), "shorter than one sample"));
        }
        non_negative(prefix, "soak_dwell_s", self.soak_dwell_s)?;
        finite(prefix, "lat_deg", self.lat_deg)?;
        if self.lat_deg.abs() > 90.0 {
            return Err(Error::config(
                key("lat_deg"),
                format!("{} is outside ±90°", self.lat_deg),
            ));
        }
        finite(prefix, "alt_m", self.alt_m)?;
        finite(prefix, "rate_table_deg_s", self.rate_table_deg_s)?;
        non_negative(prefix, "accel_noise_m_s2", self.accel_noise_m_s2)?;
        non_negative(prefix, "gyro_noise_rad_s", self.gyro_noise_rad_s)?;
        finite_all(prefix, "accel_bias0_m_s2", &self.accel_bias0_m_s2)?;
        finite_all(prefix, "gyro_bias0_rad_s", &self.gyro_bias0_rad_s)?;
        finite_all(prefix, "accel_scale0_ppm", &self.accel_scale0_ppm)?;
        finite_all(prefix, "gyro_scale0_ppm", &self.gyro_scale0_ppm)?;
        match self.profile {
            ChamberProfile::Soak => {
                finite_all(prefix, "soak_temps_c", &self.soak_temps_c)?;
                let mut distinct = self.soak_temps_c.clone();
                distinct.sort_by(f64::total_cmp);
                distinct.dedup();
                if distinct.len() < self.order + 1 {
                    return Err(Error::config(
                        key("soak_temps_c"),
                        format!(
                            "{} distinct set-points cannot fit a polynomial of order {} (need {})",
                            distinct.len(),
                            self.order,
                            self.order + 1
                        ),
                    ));
                }
                positive(prefix, "record_s", self.record_s)?;
            }
            ChamberProfile::Ramp => {
                finite(prefix, "ramp_start_c", self.ramp_start_c)?;
                finite(prefix, "ramp_end_c", self.ramp_end_c)?;
                positive(prefix, "ramp_rate_c_per_min", self.ramp_rate_c_per_min)?;
                if self.ramp_start_c == self.ramp_end_c {
                    return Err(Error::config(key("ramp_end_c"), "equals ramp_start_c"));
                }
            }
        }
        Ok(())
    }

    /// Whether the gyro scale factor is fitted (needs a rate table).
    pub fn fits_gyro_scale(&self) -> bool {
        self.rate_table_deg_s != 0.0
    }
}

/// A validated [`ChamberConfig`], made only by [`ChamberConfig::params`]:
/// what a chamber run takes. Reads as the configuration (`Deref`) and
/// serialises as it.
#[derive(Clone, Debug, PartialEq)]
pub struct ChamberParams {
    cfg: ChamberConfig,
}

impl Deref for ChamberParams {
    type Target = ChamberConfig;
    fn deref(&self) -> &ChamberConfig {
        &self.cfg
    }
}

impl Serialize for ChamberParams {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.cfg.serialize(s)
    }
}

impl ChamberParams {
    /// The configuration these parameters were validated from.
    pub fn config(&self) -> &ChamberConfig {
        &self.cfg
    }
}

/// One averaged bin of chamber data (one LS row per axis).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChamberBin {
    /// Position index 0..6 (+x up, −x up, +y up, −y up, +z up, −z up… see [`position_c_nb`]).
    pub position: usize,
    pub temp_c: f64,
    pub temp_meas_c: f64,
    pub dtdt_c_s: f64,
    pub gyro_true_rad_s: V3,
    pub accel_true_m_s2: V3,
    pub gyro_raw_rad_s: V3,
    pub accel_raw_m_s2: V3,
}

/// All bins of a chamber run, in time order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChamberData {
    pub bins: Vec<ChamberBin>,
    pub average_s: f64,
    /// Temperature-independent bias and scale error (dimensionless) of the
    /// unit under test — what the fit's c0 and d0 estimate: the chamber keys
    /// for the white-noise sensor, the IMU's constant + turn-on bias and scale
    /// factor (with its per-run draw) for the IMU model.
    pub accel_bias0_m_s2: [f64; 3],
    pub accel_scale0: [f64; 3],
    pub gyro_bias0_rad_s: [f64; 3],
    pub gyro_scale0: [f64; 3],
}

/// What produces the chamber's raw samples (see the module documentation).
#[derive(Clone, Copy, Debug, Default)]
pub enum ChamberSensor<'a> {
    /// Ideal sensor + the chamber's constant errors + white noise.
    #[default]
    White,
    /// The IMU model with these parameters.
    Imu(&'a ImuParams),
}

/// Stream prefix of the chamber's IMU power-on (turn-on bias and noise).
pub const CHAMBER_IMU_SESSION: &str = "thermal.chamber.imu";

/// The raw-sample generator of a chamber run.
enum Source {
    /// Gyro and accelerometer noise streams.
    White(Box<[rng::StreamRng; 2]>),
    Imu(Box<Imu>),
}

/// Body(FRD) → ENU DCM of six-position `p` at table angle 0: body axis i = p/2
/// points up (p even) or down (p odd); axis (i+1) mod 3 points East.
pub fn position_c_nb(p: usize) -> M3 {
    let i = p / 2;
    let s = match p % 2 {
        0 => 1.0,
        _ => -1.0,
    };
    let up = V3::new(0.0, 0.0, 1.0);
    let east = V3::new(1.0, 0.0, 0.0);
    let north = V3::new(0.0, 1.0, 0.0);
    let mut c = M3::zeros();
    // Columns are the body axes expressed in n; e_k = e_i × e_j keeps it right-handed.
    c.set_column(i, &(s * up));
    c.set_column((i + 1) % 3, &east);
    c.set_column((i + 2) % 3, &(s * north));
    c
}

/// Rotation about Up by angle a (ENU), for the rate table.
fn rot_up(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

struct Chamber<'a> {
    cfg: &'a ChamberConfig,
    dt: f64,
    stage: ThermalStage,
    source: Source,
    omega_ie_n: V3,
    g: f64,
    rate: f64,
    per_bin: usize,
    bins: Vec<ChamberBin>,
}

impl Chamber<'_> {
    /// Step the IMU's thermal state (and the IMU model's noise) without recording.
    fn dwell(&mut self, duration_s: f64, ambient_c: f64) {
        let n = (duration_s / self.dt).round() as usize;
        match &mut self.source {
            // Nothing is recorded: only the thermal state needs to advance.
            Source::White(_) => {
                for _ in 0..n {
                    self.stage.advance_ambient(ambient_c);
                }
            }
            Source::Imu(imu) => {
                for _ in 0..n {
                    let o = self.stage.step_ambient(ambient_c);
                    // Slow noise (bias instability, random walk) keeps evolving.
                    imu.step_rates(&V3::zeros(), &V3::zeros(), &o.perturbation);
                }
            }
        }
    }

    /// Raw (gyro, accel) outputs for true body rate `w_b` and force `f_b`.
    #[inline]
    fn raw(&mut self, w_b: &V3, f_b: &V3, pert: &SensorPerturbation) -> (V3, V3) {
        match &mut self.source {
            Source::White(rngs) => {
                let [rng_g, rng_a] = &mut **rngs;
                let cfg = self.cfg;
                let ng = V3::from_fn(|_, _| rng_g.sample::<f64, _>(StandardNormal));
                let na = V3::from_fn(|_, _| rng_a.sample::<f64, _>(StandardNormal));
                let s0g = V3::from(cfg.gyro_scale0_ppm) * 1e-6;
                let s0a = V3::from(cfg.accel_scale0_ppm) * 1e-6;
                // The sensor equation with the unit's constant bias and the
                // total scale error, then the thermal bias and the noise.
                let gyro = SensorError {
                    scale: s0g + pert.gyro_scale,
                    bias: V3::from(cfg.gyro_bias0_rad_s),
                };
                let accel = SensorError {
                    scale: s0a + pert.accel_scale,
                    bias: V3::from(cfg.accel_bias0_m_s2),
                };
                let g = gyro.raw(w_b) + pert.gyro_bias_rad_s + ng * cfg.gyro_noise_rad_s;
                let a = accel.raw(f_b) + pert.accel_bias_m_s2 + na * cfg.accel_noise_m_s2;
                (g, a)
            }
            Source::Imu(imu) => {
                let o = imu.step_rates(w_b, f_b, pert);
                (o.gyro, o.accel)
            }
        }
    }

    /// Record `n` samples at position `p`; the air temperature at sample k is
    /// `ambient(k)`.
    fn record(&mut self, p: usize, n: usize, ambient: impl Fn(usize) -> f64) {
        let c0 = position_c_nb(p);
        let w_n = self.omega_ie_n + V3::new(0.0, 0.0, self.rate);
        let f_n = V3::new(0.0, 0.0, self.g);
        let mut acc = ChamberBin {
            position: p,
            ..Default::default()
        };
        let mut count = 0usize;
        for k in 0..n {
            let o = self.stage.step_ambient(ambient(k));
            let c_bn = if self.rate != 0.0 {
                (rot_up(self.rate * k as f64 * self.dt) * c0).transpose()
            } else {
                c0.transpose()
            };
            let w_b = c_bn * w_n;
            let f_b = c_bn * f_n;
            let (g_raw, a_raw) = self.raw(&w_b, &f_b, &o.perturbation);
            acc.temp_c += o.temp_c;
            acc.temp_meas_c += o.temp_meas_c;
            acc.dtdt_c_s += o.dtdt_c_s;
            acc.gyro_true_rad_s += w_b;
            acc.accel_true_m_s2 += f_b;
            acc.gyro_raw_rad_s += g_raw;
            acc.accel_raw_m_s2 += a_raw;
            count += 1;
            if count == self.per_bin {
                let m = 1.0 / count as f64;
                self.bins.push(ChamberBin {
                    position: p,
                    temp_c: acc.temp_c * m,
                    temp_meas_c: acc.temp_meas_c * m,
                    dtdt_c_s: acc.dtdt_c_s * m,
                    gyro_true_rad_s: acc.gyro_true_rad_s * m,
                    accel_true_m_s2: acc.accel_true_m_s2 * m,
                    gyro_raw_rad_s: acc.gyro_raw_rad_s * m,
                    accel_raw_m_s2: acc.accel_raw_m_s2 * m,
                });
                acc = ChamberBin {
                    position: p,
                    ..Default::default()
                };
                count = 0;
            }
        }
    }
}

/// Run the chamber on the IMU `thermal` with the white-noise sensor; random
/// streams keyed by (seed, run).
pub fn run_chamber(
    thermal: &ThermalParams,
    cfg: &ChamberParams,
    seed: u64,
    run: u64,
) -> Result<ChamberData> {
    run_chamber_with(thermal, cfg, ChamberSensor::White, seed, run)
}

/// Run the chamber with the raw samples from `sensor`.
pub fn run_chamber_with(
    thermal: &ThermalParams,
    cfg: &ChamberParams,
    sensor: ChamberSensor<'_>,
    seed: u64,
    run: u64,
) -> Result<ChamberData> {
    let cfg: &ChamberConfig = cfg;
    let dt = 1.0 / cfg.sample_rate_hz;
    let earth = Earth::krasovsky();
    let lat = cfg.lat_deg.to_radians();
    let first_air = match cfg.profile {
        ChamberProfile::Soak => cfg.soak_temps_c[0],
        ChamberProfile::Ramp => cfg.ramp_start_c,
    };
    let mut model = ThermalModel::with_ambient(thermal, dt, first_air)?;
    // The IMU has been powered for long: self-heating settled.
    model.settle(first_air);
    let t0 = model.temp_c();
    let sensor_t = TempSensor::with_stream(
        thermal,
        dt,
        t0,
        rng::stream(seed, run, "thermal.chamber.sensor"),
    )?;
    let stage = ThermalStage {
        model,
        sensor: sensor_t,
        errors: ThermalErrors::new(thermal, t0),
    };
    let (source, b0a, s0a, b0g, s0g) = match sensor {
        ChamberSensor::White => (
            Source::White(Box::new([
                rng::stream(seed, run, "thermal.chamber.gyro"),
                rng::stream(seed, run, "thermal.chamber.accel"),
            ])),
            cfg.accel_bias0_m_s2,
            cfg.accel_scale0_ppm.map(|v| v * 1e-6),
            cfg.gyro_bias0_rad_s,
            cfg.gyro_scale0_ppm.map(|v| v * 1e-6),
        ),
        ChamberSensor::Imu(imu_p) => {
            for (key, v) in [
                ("accel_bias0_m_s2", cfg.accel_bias0_m_s2),
                ("gyro_bias0_rad_s", cfg.gyro_bias0_rad_s),
                ("accel_scale0_ppm", cfg.accel_scale0_ppm),
                ("gyro_scale0_ppm", cfg.gyro_scale0_ppm),
            ] {
                if v != [0.0; 3] {
                    return Err(Error::config(
                        join("chamber", key),
                        "the IMU model gives the constant errors: set them in the IMU \
                         configuration, not the chamber",
                    ));
                }
            }
            let p = imu_p.without_installation();
            let imu = Imu::power_on(&p, cfg.sample_rate_hz, seed, run, CHAMBER_IMU_SESSION)?;
            let v = |x: V3| [x.x, x.y, x.z];
            let (b0a, s0a) = (v(imu.accel.bias), v(imu.accel.scale));
            let (b0g, s0g) = (v(imu.gyro.bias), v(imu.gyro.scale));
            (Source::Imu(Box::new(imu)), b0a, s0a, b0g, s0g)
        }
    };
    let per_bin = ((cfg.average_s * cfg.sample_rate_hz).round() as usize).max(1);
    let mut ch = Chamber {
        cfg,
        dt,
        stage,
        source,
        omega_ie_n: earth.omega_ie_n(lat),
        g: earth.gravity(lat, cfg.alt_m),
        rate: cfg.rate_table_deg_s.to_radians(),
        per_bin,
        bins: Vec::new(),
    };
    match cfg.profile {
        ChamberProfile::Soak => {
            let n = (cfg.record_s * cfg.sample_rate_hz).round() as usize;
            for &air in &cfg.soak_temps_c {
                ch.dwell(cfg.soak_dwell_s, air);
                for p in 0..cfg.positions {
                    ch.record(p, n, |_| air);
                }
            }
        }
        ChamberProfile::Ramp => {
            let span = cfg.ramp_end_c - cfg.ramp_start_c;
            let rate_c_s = span.signum() * cfg.ramp_rate_c_per_min / 60.0;
            let n = (span.abs() / rate_c_s.abs() * cfg.sample_rate_hz).round() as usize;
            let start = cfg.ramp_start_c;
            for p in 0..cfg.positions {
                ch.dwell(cfg.soak_dwell_s, start);
                ch.record(p, n, |k| start + rate_c_s * (k + 1) as f64 * dt);
            }
        }
    }
    if ch.bins.is_empty() {
        return Err(Error::config(
            "chamber.record_s",
            "records no complete averaging bin",
        ));
    }
    Ok(ChamberData {
        bins: ch.bins,
        average_s: cfg.average_s,
        accel_bias0_m_s2: b0a,
        accel_scale0: s0a,
        gyro_bias0_rad_s: b0g,
        gyro_scale0: s0g,
    })
}
