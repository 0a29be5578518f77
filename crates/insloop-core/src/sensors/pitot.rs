//! Air-data (pitot-static) airspeed sensor: true airspeed plus a constant bias
//! and white Gaussian noise, from the stream `airdata.airspeed`; one reading
//! every step, no latency.

use super::SensorTruth;
use crate::error::{Error, Result};
use crate::rng::{self, StreamRng};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Scenario key `air_data`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct AirDataConfig {
    pub bias_m_s: f64,
    /// Standard deviation of the per-sample noise, m/s.
    pub noise_m_s: f64,
}

impl AirDataConfig {
    pub fn validate(&self, key: &str) -> Result<()> {
        if !(self.bias_m_s.is_finite() && self.bias_m_s.abs() < 20.0) {
            return Err(Error::config(
                format!("{key}.bias_m_s"),
                "must be within ±20",
            ));
        }
        if !(self.noise_m_s >= 0.0 && self.noise_m_s < 20.0) {
            return Err(Error::config(
                format!("{key}.noise_m_s"),
                "must be ≥ 0 and < 20",
            ));
        }
        Ok(())
    }
}

#[derive(Clone, Debug)]
pub struct Pitot {
    cfg: AirDataConfig,
    rng: StreamRng,
    last_m_s: f64,
}

impl Pitot {
    /// `initial_m_s`: the reading at t = 0 (the trimmed airspeed: the sensor
    /// has not sampled yet).
    pub fn new(cfg: &AirDataConfig, initial_m_s: f64, seed: u64, run: u64) -> Self {
        Self {
            cfg: *cfg,
            rng: rng::stream(seed, run, "airdata.airspeed"),
            last_m_s: initial_m_s,
        }
    }

    /// The latest reading, m/s.
    #[inline]
    pub fn last_m_s(&self) -> f64 {
        self.last_m_s
    }

    /// One reading of the true airspeed at the end of the step.
    #[inline]
    pub fn step(&mut self, truth: &SensorTruth) -> f64 {
        self.last_m_s = self.read(truth.airspeed_m_s);
        self.last_m_s
    }

    #[inline]
    fn read(&mut self, true_airspeed_m_s: f64) -> f64 {
        let n = if self.cfg.noise_m_s > 0.0 {
            let x: f64 = StandardNormal.sample(&mut self.rng);
            self.cfg.noise_m_s * x
        } else {
            0.0
        };
        true_airspeed_m_s + self.cfg.bias_m_s + n
    }
}
