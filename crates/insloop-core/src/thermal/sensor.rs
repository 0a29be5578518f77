//! On-board temperature sensor: first-order lag, white noise, quantisation,
//! optional sample-and-hold period. Compensation only ever sees its reading.
//!
//! ```text
//! z⁺ = T + (z − T)·e^{−Δt/τ_s}         lag (exact for T held over the step)
//! T_meas = q · round((z + σ·χ)/q),  χ ~ N(0, 1) from stream "thermal.sensor"
//! ```
//!
//! The lag stands for the thermal path from the sensing elements to the
//! temperature-sensor die; q is the LSB (e.g. 1/256 °C for the BMI088 /
//! ICM-42688 temperature registers).

use super::{non_negative, ThermalParams};
use crate::error::{Error, Result};
use crate::rng::{self, StreamRng};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Parameters of the on-board temperature sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TempSensorConfig {
    /// White-noise standard deviation of one reading, °C.
    pub noise_c: f64,
    /// Quantisation step (LSB), °C; 0 = none.
    pub resolution_c: f64,
    /// First-order lag time constant, s; 0 = none.
    pub lag_s: f64,
    /// Sampling period, s; the reading is held in between (0 = every step).
    pub period_s: f64,
}

impl Default for TempSensorConfig {
    fn default() -> Self {
        Self {
            noise_c: 0.05,
            resolution_c: 1.0 / 256.0,
            lag_s: 2.0,
            // A 10 Hz temperature register (MEMS IMUs update theirs at 1–100 Hz;
            // BMI088 datasheet §5.3.7: every 1.28 s).
            period_s: 0.1,
        }
    }
}

impl TempSensorConfig {
    pub(super) fn validate(&self, prefix: &str) -> Result<()> {
        non_negative(prefix, "noise_c", self.noise_c)?;
        non_negative(prefix, "resolution_c", self.resolution_c)?;
        non_negative(prefix, "lag_s", self.lag_s)?;
        non_negative(prefix, "period_s", self.period_s)?;
        Ok(())
    }
}

/// The temperature sensor state.
#[derive(Clone, Debug)]
pub struct TempSensor {
    a: f64,
    noise_c: f64,
    resolution_c: f64,
    inv_resolution: f64,
    /// Steps between samples (≥ 1) and the countdown to the next one.
    every: u32,
    countdown: u32,
    lagged_c: f64,
    reading_c: f64,
    rng: StreamRng,
}

impl TempSensor {
    /// Stream name of the sensor noise.
    pub const STREAM: &'static str = "thermal.sensor";

    /// A sensor at temperature `t0_c` (its lag state settled there).
    pub fn new(p: &ThermalParams, dt_s: f64, t0_c: f64, seed: u64, run: u64) -> Result<Self> {
        Self::with_stream(p, dt_s, t0_c, rng::stream(seed, run, Self::STREAM))
    }

    /// As [`TempSensor::new`] with an explicit random stream (the chamber uses its own).
    pub fn with_stream(p: &ThermalParams, dt_s: f64, t0_c: f64, rng: StreamRng) -> Result<Self> {
        let cfg = &p.sensor;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::config("dt_s", format!("must be > 0, got {dt_s}")));
        }
        let a = if cfg.lag_s > 0.0 {
            (-dt_s / cfg.lag_s).exp()
        } else {
            0.0
        };
        let every = ((cfg.period_s / dt_s).round() as u32).max(1);
        let mut s = Self {
            a,
            noise_c: cfg.noise_c,
            resolution_c: cfg.resolution_c,
            inv_resolution: if cfg.resolution_c > 0.0 {
                1.0 / cfg.resolution_c
            } else {
                0.0
            },
            every,
            countdown: 0,
            lagged_c: t0_c,
            reading_c: t0_c,
            rng,
        };
        s.reading_c = s.sample();
        s.countdown = every;
        Ok(s)
    }

    #[inline]
    fn sample(&mut self) -> f64 {
        let mut v = self.lagged_c;
        if self.noise_c > 0.0 {
            let chi: f64 = self.rng.sample(StandardNormal);
            v += self.noise_c * chi;
        }
        if self.resolution_c > 0.0 {
            v = round_half_even(v * self.inv_resolution) * self.resolution_c;
        }
        v
    }

    /// Advance one step with the true temperature `temp_c`; returns the reading.
    #[inline]
    pub fn step(&mut self, temp_c: f64) -> f64 {
        self.lagged_c = temp_c + (self.lagged_c - temp_c) * self.a;
        self.countdown -= 1;
        if self.countdown == 0 {
            self.countdown = self.every;
            self.reading_c = self.sample();
        }
        self.reading_c
    }

    /// The current reading, °C.
    #[inline]
    pub fn reading_c(&self) -> f64 {
        self.reading_c
    }
}

/// Round to the nearest integer (ties to even) for |x| < 2⁵¹ without a libm
/// call (baseline x86-64 has no `roundsd`): adding and subtracting 1.5·2⁵²
/// leaves no fraction bits (IEEE 754 round-to-nearest).
#[inline(always)]
fn round_half_even(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    if x.abs() < 2.251_799_813_685_248e15 {
        (x + MAGIC) - MAGIC
    } else {
        x.round()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_half_even_matches_std() {
        for x in [
            -3.5,
            -2.5,
            -0.4,
            0.49,
            0.5,
            1.5,
            2.5,
            1234.5678,
            -98765.4321,
        ] {
            let r = super::round_half_even(x);
            assert_eq!(r, x.round_ties_even(), "{x}");
        }
    }
}
