//! Steady wind with an optional altitude profile, and discrete 1 − cos gusts.
//!
//! References
//! - Wind profile: power law V(h) = V_ref (h/h_ref)^p above ground (Hellmann;
//!   MIL-HDBK-1797 §4.9 uses the logarithmic form near the ground — the power law
//!   with p = 1/7 is its common engineering stand-in).
//! - Discrete gust: MIL-F-8785C §3.7.3 "1 − cosine" shape,
//!   v = 0 (x < 0); v = (v_m/2)(1 − cos(π x/d_m)) (0 ≤ x ≤ d_m); v = v_m (x > d_m),
//!   with x the distance flown through the air since the gust's start and the gust
//!   components along the body axes. `pulse = true` continues the cosine back
//!   to zero over a second d_m (the "full 1 − cos" pulse of many load cases).

use crate::attitude::V3;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Steady wind (scenario key `wind`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WindConfig {
    /// Horizontal wind speed at `ref_alt_m` above ground, m/s.
    pub speed_m_s: f64,
    /// Direction the wind blows FROM, clockwise from North (meteorological), deg.
    pub from_deg: f64,
    /// Vertical wind (up positive), m/s.
    pub vertical_m_s: f64,
    /// Power-law profile exponent p (0 = the same wind at every height).
    pub profile_exponent: f64,
    /// Reference height above ground of `speed_m_s` for the profile, m.
    pub ref_alt_m: f64,
    /// Discrete gusts.
    pub gusts: Vec<GustConfig>,
}

impl Default for WindConfig {
    fn default() -> Self {
        Self {
            speed_m_s: 0.0,
            from_deg: 0.0,
            vertical_m_s: 0.0,
            profile_exponent: 0.0,
            ref_alt_m: 10.0,
            gusts: Vec::new(),
        }
    }
}

/// One MIL-F-8785C discrete gust (scenario key `wind.gusts[i]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GustConfig {
    /// Time at which the gust front reaches the aircraft, s.
    pub start_s: f64,
    /// Gust length d_m (distance to full amplitude), m.
    pub length_m: f64,
    /// Amplitudes v_m along body x (forward), y (right), z (down), m/s.
    pub u_m_s: f64,
    pub v_m_s: f64,
    pub w_m_s: f64,
    /// Return to zero after 2 d_m instead of staying at v_m.
    pub pulse: bool,
}

impl Default for GustConfig {
    fn default() -> Self {
        Self {
            start_s: 0.0,
            length_m: 120.0,
            u_m_s: 0.0,
            v_m_s: 0.0,
            w_m_s: 0.0,
            pulse: false,
        }
    }
}

impl WindConfig {
    pub fn validate(&self, key: &str) -> Result<()> {
        let fin = |v: f64, k: &str| -> Result<()> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::config(format!("{key}.{k}"), "must be finite"))
            }
        };
        fin(self.from_deg, "from_deg")?;
        fin(self.vertical_m_s, "vertical_m_s")?;
        if !(self.speed_m_s >= 0.0 && self.speed_m_s < 100.0) {
            return Err(Error::config(
                format!("{key}.speed_m_s"),
                "must be ≥ 0 and < 100",
            ));
        }
        if !(0.0..=1.0).contains(&self.profile_exponent) {
            return Err(Error::config(
                format!("{key}.profile_exponent"),
                "must be within [0, 1]",
            ));
        }
        if !(self.ref_alt_m > 0.0 && self.ref_alt_m.is_finite()) {
            return Err(Error::config(format!("{key}.ref_alt_m"), "must be > 0"));
        }
        for (i, g) in self.gusts.iter().enumerate() {
            let k = format!("{key}.gusts[{i}]");
            if !(g.start_s >= 0.0 && g.start_s.is_finite()) {
                return Err(Error::config(format!("{k}.start_s"), "must be ≥ 0"));
            }
            if !(g.length_m > 0.0 && g.length_m.is_finite()) {
                return Err(Error::config(format!("{k}.length_m"), "must be > 0"));
            }
            for (v, n) in [(g.u_m_s, "u_m_s"), (g.v_m_s, "v_m_s"), (g.w_m_s, "w_m_s")] {
                if !(v.is_finite() && v.abs() < 50.0) {
                    return Err(Error::config(format!("{k}.{n}"), "must be within ±50"));
                }
            }
        }
        Ok(())
    }
}

/// Steady wind field: ENU wind vector as a function of height above ground.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyWind {
    /// Unit horizontal direction the wind blows TO, ENU, times the speed.
    v_ref_n: V3,
    vertical_m_s: f64,
    exponent: f64,
    ref_alt_m: f64,
}

impl SteadyWind {
    pub fn new(cfg: &WindConfig) -> Self {
        // Blowing from ψ_w means moving towards ψ_w + 180°: east = −V sinψ_w,
        // north = −V cosψ_w.
        let (s, c) = cfg.from_deg.to_radians().sin_cos();
        Self {
            v_ref_n: V3::new(-cfg.speed_m_s * s, -cfg.speed_m_s * c, 0.0),
            vertical_m_s: cfg.vertical_m_s,
            exponent: cfg.profile_exponent,
            ref_alt_m: cfg.ref_alt_m,
        }
    }

    /// Wind (ENU, m/s) at `agl_m` above ground.
    #[inline]
    pub fn wind_n(&self, agl_m: f64) -> V3 {
        let k = if self.exponent == 0.0 {
            1.0
        } else {
            // Below 1 m the profile is held (the law has no meaning at the surface).
            (agl_m.max(1.0) / self.ref_alt_m).powf(self.exponent)
        };
        V3::new(self.v_ref_n.x * k, self.v_ref_n.y * k, self.vertical_m_s)
    }
}

/// A discrete gust evaluated against the air distance flown since its start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteGust {
    pub cfg: GustConfig,
    /// Air distance flown at the start time (latched when the gust starts).
    x0_m: Option<f64>,
}

impl DiscreteGust {
    pub fn new(cfg: GustConfig) -> Self {
        Self { cfg, x0_m: None }
    }

    /// Shape factor 0..1 at distance x into the gust (MIL-F-8785C §3.7.3).
    #[inline]
    pub fn shape(x: f64, d_m: f64, pulse: bool) -> f64 {
        if x <= 0.0 {
            0.0
        } else if x <= d_m || (pulse && x <= 2.0 * d_m) {
            0.5 * (1.0 - (std::f64::consts::PI * x / d_m).cos())
        } else if pulse {
            0.0
        } else {
            1.0
        }
    }

    /// Body-axis gust velocity at time `t_s`, given the air distance flown so far.
    #[inline]
    pub fn step(&mut self, t_s: f64, air_distance_m: f64) -> V3 {
        if t_s < self.cfg.start_s {
            return V3::zeros();
        }
        let x0 = *self.x0_m.get_or_insert(air_distance_m);
        let k = Self::shape(air_distance_m - x0, self.cfg.length_m, self.cfg.pulse);
        V3::new(self.cfg.u_m_s, self.cfg.v_m_s, self.cfg.w_m_s) * k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_west_blows_east() {
        let w = SteadyWind::new(&WindConfig {
            speed_m_s: 5.0,
            from_deg: 270.0,
            ..Default::default()
        });
        let v = w.wind_n(100.0);
        assert!((v.x - 5.0).abs() < 1e-12 && v.y.abs() < 1e-12);
    }

    #[test]
    fn gust_shape_is_one_minus_cos() {
        assert_eq!(DiscreteGust::shape(-1.0, 100.0, false), 0.0);
        assert!((DiscreteGust::shape(50.0, 100.0, false) - 0.5).abs() < 1e-15);
        assert_eq!(DiscreteGust::shape(300.0, 100.0, false), 1.0);
        assert!((DiscreteGust::shape(100.0, 100.0, true) - 1.0).abs() < 1e-15);
        assert!(DiscreteGust::shape(199.9, 100.0, true) < 1e-5);
        assert_eq!(DiscreteGust::shape(250.0, 100.0, true), 0.0);
    }

    #[test]
    fn bad_wind_names_key() {
        let c = WindConfig {
            speed_m_s: -1.0,
            ..Default::default()
        };
        let e = c.validate("wind").unwrap_err();
        assert!(e.to_string().starts_with("wind.speed_m_s"));
    }
}
