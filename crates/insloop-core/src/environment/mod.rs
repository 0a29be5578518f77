//! The disturbed environment: ISA atmosphere, steady wind with a profile,
//! MIL-F-8785C discrete gusts and Dryden turbulence.
//!
//! Data flow per step: (t, height above ground, airspeed, c_nb) → [`Environment::step`]
//! → [`EnvSample`] (air density and temperature, wind in ENU, gust angular rates in
//! body axes). The sample is held constant over the following dynamics step.

pub mod atmosphere;
pub mod dryden;
pub mod wind;

pub use atmosphere::{AirSample, AtmosphereConfig, Isa, PressureAnchor};
pub use dryden::{Dryden, DrydenParams, Severity, TurbulenceConfig, TurbulenceSample};
pub use wind::{DiscreteGust, GustConfig, SteadyWind, WindConfig};

use crate::attitude::{M3, V3};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Environment configuration (scenario keys `atmosphere`, `wind`, `turbulence`,
/// `ground_alt_m`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentConfig {
    pub atmosphere: AtmosphereConfig,
    pub wind: WindConfig,
    pub turbulence: TurbulenceConfig,
    /// Terrain height above the ellipsoid (flat ground), m. Heights above ground
    /// drive the wind profile and the turbulence; reaching it ends a run.
    pub ground_alt_m: f64,
}

impl EnvironmentConfig {
    pub fn validate(&self) -> Result<()> {
        self.atmosphere.validate("atmosphere")?;
        self.wind.validate("wind")?;
        self.turbulence.validate("turbulence")?;
        if !self.ground_alt_m.is_finite() || self.ground_alt_m.abs() > 9000.0 {
            return Err(Error::config("ground_alt_m", "must be within ±9000 m"));
        }
        Ok(())
    }
}

/// What the environment supplies to one dynamics step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    pub density_kg_m3: f64,
    pub temperature_k: f64,
    /// Total wind (steady + gust + turbulence), ENU, m/s.
    pub wind_n: V3,
    /// Angular turbulence (p_g, q_g, r_g), body axes, rad/s.
    pub gust_rate_b: V3,
}

impl EnvSample {
    /// Still ISA sea-level air.
    pub fn calm(density_kg_m3: f64) -> Self {
        Self {
            density_kg_m3,
            temperature_k: atmosphere::T0_K,
            wind_n: V3::zeros(),
            gust_rate_b: V3::zeros(),
        }
    }
}

/// The environment stage.
#[derive(Clone, Debug)]
pub struct Environment {
    pub isa: Isa,
    pub steady: SteadyWind,
    pub gusts: Vec<DiscreteGust>,
    pub dryden: Option<Dryden>,
    pub ground_alt_m: f64,
    air_distance_m: f64,
    dt_s: f64,
    pressure: PressureAnchor,
}

impl Environment {
    /// Build from a validated config. `wingspan_m` feeds the angular turbulence,
    /// (`alt_m`, `airspeed_m_s`) its initial tuning; streams from (seed, run).
    pub fn new(
        cfg: &EnvironmentConfig,
        wingspan_m: f64,
        dt_s: f64,
        alt_m: f64,
        airspeed_m_s: f64,
        seed: u64,
        run: u64,
    ) -> Result<Self> {
        cfg.validate()?;
        let dryden = cfg.turbulence.enabled().then(|| {
            Dryden::new(
                &cfg.turbulence,
                wingspan_m,
                dt_s,
                alt_m - cfg.ground_alt_m,
                airspeed_m_s,
                seed,
                run,
            )
        });
        Ok(Self {
            isa: Isa::new(&cfg.atmosphere),
            steady: SteadyWind::new(&cfg.wind),
            gusts: cfg
                .wind
                .gusts
                .iter()
                .map(|g| DiscreteGust::new(*g))
                .collect(),
            dryden,
            ground_alt_m: cfg.ground_alt_m,
            air_distance_m: 0.0,
            dt_s,
            pressure: PressureAnchor::default(),
        })
    }

    /// Environment at time `t_s` for an aircraft at `alt_m` (above the ellipsoid)
    /// flying at `airspeed_m_s` with attitude `c_nb`; advances the random
    /// processes by one step.
    #[inline]
    pub fn step(&mut self, t_s: f64, alt_m: f64, airspeed_m_s: f64, c_nb: &M3) -> EnvSample {
        let agl = alt_m - self.ground_alt_m;
        let (temperature_k, density_kg_m3) =
            self.isa.temperature_density_near(alt_m, &mut self.pressure);
        self.air_distance_m += airspeed_m_s * self.dt_s;
        let mut gust_b = V3::zeros();
        for g in &mut self.gusts {
            gust_b += g.step(t_s, self.air_distance_m);
        }
        let mut rate_b = V3::zeros();
        if let Some(d) = &mut self.dryden {
            let s = d.step(agl, airspeed_m_s);
            gust_b += s.vel_b;
            rate_b = s.rate_b;
        }
        let wind_n = self.steady.wind_n(agl) + c_nb * gust_b;
        EnvSample {
            density_kg_m3,
            temperature_k,
            wind_n,
            gust_rate_b: rate_b,
        }
    }
}
