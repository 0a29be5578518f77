//! U.S. Standard Atmosphere 1976, troposphere (0–11 km geopotential), with a
//! temperature offset.
//!
//! References
//! - U.S. Standard Atmosphere, 1976 (NOAA/NASA/USAF, NOAA-S/T 76-1562): sea-level
//!   T0 = 288.15 K, P0 = 101 325 Pa, lapse rate L = −6.5 K/km up to
//!   H = 11 km geopotential, g0 = 9.806 65 m/s², R* = 8.314 32 J/(mol·K),
//!   M0 = 28.9644 kg/kmol, effective Earth radius r0 = 6 356 766 m for the
//!   geometric → geopotential conversion H = r0 z/(r0 + z) (eq. 18).
//! - Pressure in the gradient layer, eq. 33a: P = P0 [T0/(T0 + L H)]^{g0 M0/(R* L)}.
//!
//! Temperature offset ΔT ("ISA + ΔT"): the pressure stays the standard function of
//! height and the temperature is shifted, so density ρ = P/(R (T_std + ΔT)) —
//! the usual convention of flight-test and performance work.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Sea-level temperature, K (USSA 1976 table 4).
pub const T0_K: f64 = 288.15;
/// Sea-level pressure, Pa.
pub const P0_PA: f64 = 101_325.0;
/// Troposphere lapse rate dT/dH, K/m (geopotential).
pub const LAPSE_K_M: f64 = -0.0065;
/// Standard gravity, m/s².
pub const G0: f64 = 9.806_65;
/// Specific gas constant of air R*/M0 = 8314.32/28.9644, J/(kg·K).
pub const R_AIR: f64 = 8_314.32 / 28.9644;
/// Effective Earth radius of the geopotential conversion, m.
pub const R0_M: f64 = 6_356_766.0;
/// Top of the modelled layer (the tropopause), geopotential m.
pub const H_TROPOPAUSE_M: f64 = 11_000.0;
/// Ratio of specific heats of air.
pub const GAMMA_AIR: f64 = 1.4;

/// Atmosphere configuration (scenario key `atmosphere`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct AtmosphereConfig {
    /// Offset of the temperature from the standard day, K (ISA + ΔT).
    pub temperature_offset_k: f64,
}

impl Default for AtmosphereConfig {
    fn default() -> Self {
        Self {
            temperature_offset_k: 0.0,
        }
    }
}

impl AtmosphereConfig {
    pub fn validate(&self, key: &str) -> Result<()> {
        let dt = self.temperature_offset_k;
        if !dt.is_finite() || dt.abs() > 60.0 {
            return Err(Error::config(
                format!("{key}.temperature_offset_k"),
                "must be finite and within ±60 K",
            ));
        }
        Ok(())
    }
}

/// State of the air at one height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirSample {
    pub temperature_k: f64,
    pub pressure_pa: f64,
    pub density_kg_m3: f64,
    pub speed_of_sound_m_s: f64,
}

/// The ISA model with a temperature offset. A plain value: cheap to copy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isa {
    pub temperature_offset_k: f64,
}

impl Isa {
    pub fn new(cfg: &AtmosphereConfig) -> Self {
        Self {
            temperature_offset_k: cfg.temperature_offset_k,
        }
    }

    /// Air at geometric altitude `alt_m` (taken as height above mean sea level).
    /// Heights above the tropopause are clamped to it (the model covers 0–11 km;
    /// below sea level the gradient law is extrapolated, as the 1976 tables do
    /// down to −5 km).
    #[inline]
    pub fn sample(&self, alt_m: f64) -> AirSample {
        let t_std = Self::standard_temperature_k(alt_m);
        let exponent = -G0 / (R_AIR * LAPSE_K_M);
        let p = P0_PA * (t_std / T0_K).powf(exponent);
        let t = t_std + self.temperature_offset_k;
        AirSample {
            temperature_k: t,
            pressure_pa: p,
            density_kg_m3: p / (R_AIR * t),
            speed_of_sound_m_s: (GAMMA_AIR * R_AIR * t).sqrt(),
        }
    }

    /// Standard-day temperature, K, at geometric altitude `alt_m` (the same
    /// layer and clamping as [`Isa::sample`], no offset).
    #[inline]
    pub fn standard_temperature_k(alt_m: f64) -> f64 {
        let h = (R0_M * alt_m / (R0_M + alt_m)).min(H_TROPOPAUSE_M);
        T0_K + LAPSE_K_M * h
    }

    /// Temperature only, K (ISA + ΔT): what a body exchanging heat with the
    /// air sees; no pressure power law evaluated.
    #[inline]
    pub fn temperature_k(&self, alt_m: f64) -> f64 {
        Self::standard_temperature_k(alt_m) + self.temperature_offset_k
    }

    /// Density only, kg/m³ (the aerodynamics need nothing else).
    #[inline]
    pub fn density(&self, alt_m: f64) -> f64 {
        self.sample(alt_m).density_kg_m3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponent_is_standard() {
        // g0 M0 / (R* |L|) = 5.255 88 (USSA 1976 eq. 33a for the first layer).
        let e = -G0 / (R_AIR * LAPSE_K_M);
        assert!((e - 5.255_88).abs() < 1e-4, "{e}");
    }

    #[test]
    fn offset_keeps_pressure() {
        let a = Isa {
            temperature_offset_k: 0.0,
        }
        .sample(1000.0);
        let b = Isa {
            temperature_offset_k: 15.0,
        }
        .sample(1000.0);
        assert_eq!(a.pressure_pa, b.pressure_pa);
        assert!((b.temperature_k - a.temperature_k - 15.0).abs() < 1e-12);
        assert!(b.density_kg_m3 < a.density_kg_m3);
    }
}
