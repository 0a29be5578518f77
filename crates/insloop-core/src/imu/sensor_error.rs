//! The sensor equation of one triad, written once for everything that forms
//! or inverts raw outputs: the IMU pipeline ([`super::Triad`]), the thermal
//! chamber's white-noise sensor and the thermal compensator.
//!
//! ```text
//! raw = (1 + s)∘u + b                       forward (u: what the axes sense)
//! corrected = (raw − b̂)∘g,  g = 1/(1 + ŝ)   inverse (exact for ŝ = s, b̂ = b)
//! ```
//!
//! ∘ is the per-axis product. In the IMU pipeline the channel gain is
//! 1 + k + s (k: the unit's own scale-factor error, s: the temperature-induced
//! part) and the bias b0 + b (the unit's own and the temperature-induced):
//! [`SensorError::raw_pipeline`]. PX4's `TemperatureCompensation::apply_corrections`
//! and ArduPilot's `AP_InertialSensor_TCal::correct_sensor` apply the same
//! offset-then-scale inverse.
//!
//! The two forward methods are one equation with two evaluation orders —
//! ((u + s∘u) + b) and ((u + b0) + b) + ((k + s)∘u + n) — each the order its
//! caller has always used, so results stay bit-identical.

use crate::attitude::V3;

/// Deterministic error of one triad at one instant: scale-factor error `s`
/// (dimensionless, 1e-6 = 1 ppm) and bias `b` (rad/s or m/s²), per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorError {
    pub scale: V3,
    pub bias: V3,
}

impl SensorError {
    /// raw = u + s∘u + b.
    #[inline(always)]
    pub fn raw(&self, u: &V3) -> V3 {
        u + u.component_mul(&self.scale) + self.bias
    }

    /// The IMU pipeline's form with `self` the unit's own error (k, b0), the
    /// per-step error `extra` (s, b, e.g. temperature-induced) and the noise
    /// `n` of this sample: raw = (1 + k + s)∘u + b0 + b + n.
    #[inline(always)]
    pub fn raw_pipeline(&self, extra: &SensorError, u: &V3, n: &V3) -> V3 {
        let mut y = u + self.bias + extra.bias;
        for i in 0..3 {
            y[i] += (self.scale[i] + extra.scale[i]) * u[i] + n[i];
        }
        y
    }
}

/// The inverse of an estimated [`SensorError`], with 1/(1 + ŝ) formed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorInverse {
    bias: V3,
    gain: V3,
}

impl Default for SensorInverse {
    /// The identity (nothing to subtract, unit gain).
    fn default() -> Self {
        Self {
            bias: V3::zeros(),
            gain: V3::repeat(1.0),
        }
    }
}

impl SensorInverse {
    /// The inverse of the estimate `est` (b̂, ŝ).
    #[inline]
    pub fn new(est: &SensorError) -> Self {
        Self {
            bias: est.bias,
            gain: est.scale.map(|s| 1.0 / (1.0 + s)),
        }
    }

    /// corrected = (raw − b̂)∘g, for rates.
    #[inline(always)]
    pub fn correct(&self, raw: &V3) -> V3 {
        (raw - self.bias).component_mul(&self.gain)
    }

    /// Δcorrected = (Δraw − b̂·Δt)∘g, for increments over `dt_s`.
    #[inline(always)]
    pub fn correct_increment(&self, raw: &V3, dt_s: f64) -> V3 {
        (raw - self.bias * dt_s).component_mul(&self.gain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_undoes_the_forward_model() {
        let e = SensorError {
            scale: V3::new(3e-4, -2e-3, 5e-5),
            bias: V3::new(0.02, -0.01, 0.3),
        };
        let u = V3::new(0.5, -9.8, 1.25);
        let back = SensorInverse::new(&e).correct(&e.raw(&u));
        assert!((back - u).norm() < 1e-15 * u.norm() * 10.0, "{back} vs {u}");
        // Both forward forms are the same equation.
        let unit = SensorError {
            scale: V3::new(1e-4, 0.0, -1e-4),
            bias: V3::new(0.1, 0.0, 0.0),
        };
        let a = unit.raw_pipeline(&e, &u, &V3::zeros());
        let b = SensorError {
            scale: unit.scale + e.scale,
            bias: unit.bias + e.bias,
        }
        .raw(&u);
        assert!((a - b).norm() < 1e-14, "{a} vs {b}");
    }
}
