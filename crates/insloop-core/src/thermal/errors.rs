//! Temperature-dependent sensor errors → [`SensorPerturbation`] (the seam to
//! the IMU model, which adds these to its own bias and scale factor).
//!
//! Per axis i, with x = T − T_ref (°C), T the *true* IMU temperature:
//!
//! ```text
//! b_i(T) = c1·x + c2·x² + c3·x³  + k_i·dT/dt + (h_i/2)·z      bias
//! s_i(T) = d1·x + d2·x² + d3·x³                               scale-factor error
//! ```
//!
//! — the third-order polynomial in (T − T_ref) of PX4 (`TC_A0_X3…X0`,
//! src/modules/temperature_compensation) and ArduPilot (`INS_TCALn_ACC1..3`,
//! libraries/AP_InertialSensor/AP_InertialSensor_tempcal.cpp). The constant
//! term belongs to the IMU model's own bias. k·dT/dt models the thermal-gradient
//! bias during transients (Titterton & Weston 2nd ed. §8.2.1.1 for gyros, and
//! MEMS datasheets' "bias vs temperature rate"). Hysteresis: h_i is the full
//! difference heating-branch − cooling-branch; z ∈ [−1, 1] is a play operator
//! on the temperature history, z⁺ = clamp(z + 2ΔT/w, −1, 1), so the branch
//! switches after a temperature reversal of w = `hysteresis_width_c` (this
//! keeps it free of chatter when T hovers). Polynomials are evaluated by
//! Horner's rule (no powf).

use super::{finite_all, finite_rows, ThermalParams};
use crate::attitude::V3;
use crate::error::Result;
use crate::imu::SensorPerturbation;
use serde::{Deserialize, Serialize};

/// Temperature-dependent accelerometer errors, per axis (x, y, z).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct AccelThermalConfig {
    /// Bias polynomial [c1, c2, c3] per axis: m/s²/°C, m/s²/°C², m/s²/°C³.
    pub bias_poly_m_s2_per_c: [[f64; 3]; 3],
    /// Scale-factor polynomial [d1, d2, d3] per axis: ppm/°C, ppm/°C², ppm/°C³.
    pub scale_poly_ppm_per_c: [[f64; 3]; 3],
    /// Bias per unit temperature rate, m/s² per °C/s.
    pub dtdt_bias_m_s2_per_c_s: [f64; 3],
    /// Bias on heating minus bias on cooling, m/s².
    pub hysteresis_m_s2: [f64; 3],
}

/// Temperature-dependent gyro errors, per axis (x, y, z).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GyroThermalConfig {
    /// Bias polynomial [c1, c2, c3] per axis: rad/s/°C, rad/s/°C², rad/s/°C³.
    pub bias_poly_rad_s_per_c: [[f64; 3]; 3],
    /// Scale-factor polynomial [d1, d2, d3] per axis: ppm/°C, ppm/°C², ppm/°C³.
    pub scale_poly_ppm_per_c: [[f64; 3]; 3],
    /// Bias per unit temperature rate, rad/s per °C/s.
    pub dtdt_bias_rad_s_per_c_s: [f64; 3],
    /// Bias on heating minus bias on cooling, rad/s.
    pub hysteresis_rad_s: [f64; 3],
}

impl AccelThermalConfig {
    pub(super) fn validate(&self, prefix: &str) -> Result<()> {
        finite_rows(prefix, "bias_poly_m_s2_per_c", &self.bias_poly_m_s2_per_c)?;
        finite_rows(prefix, "scale_poly_ppm_per_c", &self.scale_poly_ppm_per_c)?;
        finite_all(
            prefix,
            "dtdt_bias_m_s2_per_c_s",
            &self.dtdt_bias_m_s2_per_c_s,
        )?;
        finite_all(prefix, "hysteresis_m_s2", &self.hysteresis_m_s2)?;
        Ok(())
    }
    fn axes(&self) -> Axes {
        Axes::new(
            &self.bias_poly_m_s2_per_c,
            &self.scale_poly_ppm_per_c,
            self.dtdt_bias_m_s2_per_c_s,
            self.hysteresis_m_s2,
        )
    }
}

impl GyroThermalConfig {
    pub(super) fn validate(&self, prefix: &str) -> Result<()> {
        finite_rows(prefix, "bias_poly_rad_s_per_c", &self.bias_poly_rad_s_per_c)?;
        finite_rows(prefix, "scale_poly_ppm_per_c", &self.scale_poly_ppm_per_c)?;
        finite_all(
            prefix,
            "dtdt_bias_rad_s_per_c_s",
            &self.dtdt_bias_rad_s_per_c_s,
        )?;
        finite_all(prefix, "hysteresis_rad_s", &self.hysteresis_rad_s)?;
        Ok(())
    }
    fn axes(&self) -> Axes {
        Axes::new(
            &self.bias_poly_rad_s_per_c,
            &self.scale_poly_ppm_per_c,
            self.dtdt_bias_rad_s_per_c_s,
            self.hysteresis_rad_s,
        )
    }
}

/// Coefficients of one triad laid out by power, so the three axes evaluate
/// in lock-step (the compiler vectorises the 3-wide Horner loops).
///
/// Terms that are zero on all three axes are skipped — a cubic coefficient
/// (Horner then starts at x²), the whole scale polynomial, the dT/dt and the
/// hysteresis terms. That is exact: a zero leading coefficient adds 0·x to
/// the next one, and a zero term adds 0 to the sum (the results differ at
/// most in the sign of an exact zero).
#[derive(Clone, Copy, Debug)]
struct Axes {
    b: [[f64; 3]; 3], // b[k][axis]: coefficient of x^(k+1)
    s: [[f64; 3]; 3], // dimensionless
    k_dtdt: [f64; 3],
    half_h: [f64; 3],
    cubic_bias: bool,
    scale_on: bool,
    cubic_scale: bool,
    dtdt_on: bool,
    hysteresis_on: bool,
}

impl Axes {
    fn new(bias: &[[f64; 3]; 3], scale_ppm: &[[f64; 3]; 3], k: [f64; 3], h: [f64; 3]) -> Self {
        let mut b = [[0.0; 3]; 3];
        let mut s = [[0.0; 3]; 3];
        for axis in 0..3 {
            for k in 0..3 {
                b[k][axis] = bias[axis][k];
                s[k][axis] = scale_ppm[axis][k] * 1e-6;
            }
        }
        let any = |v: &[f64; 3]| v.iter().any(|c| *c != 0.0);
        Self {
            b,
            s,
            k_dtdt: k,
            half_h: h.map(|v| 0.5 * v),
            cubic_bias: any(&b[2]),
            scale_on: s.iter().any(any),
            cubic_scale: any(&s[2]),
            dtdt_on: any(&k),
            hysteresis_on: any(&h),
        }
    }

    /// (bias, scale) at x = T − T_ref, rate dT/dt and hysteresis state z.
    #[inline(always)]
    fn eval(&self, x: f64, dtdt: f64, z: f64) -> (V3, V3) {
        // Each term a 3-wide loop of its own (the flags outside the loops, so
        // the compiler vectorises each).
        let mut bias = self.b[1];
        if self.cubic_bias {
            for i in 0..3 {
                bias[i] += self.b[2][i] * x;
            }
        }
        for i in 0..3 {
            bias[i] = (bias[i] * x + self.b[0][i]) * x;
        }
        if self.dtdt_on {
            for i in 0..3 {
                bias[i] += self.k_dtdt[i] * dtdt;
            }
        }
        if self.hysteresis_on {
            for i in 0..3 {
                bias[i] += self.half_h[i] * z;
            }
        }
        let mut scale = [0.0; 3];
        if self.scale_on {
            scale = self.s[1];
            if self.cubic_scale {
                for i in 0..3 {
                    scale[i] += self.s[2][i] * x;
                }
            }
            for i in 0..3 {
                scale[i] = (scale[i] * x + self.s[0][i]) * x;
            }
        }
        (V3::from(bias), V3::from(scale))
    }
}

/// Evaluates the temperature-dependent errors each step and keeps the
/// hysteresis state.
#[derive(Clone, Debug)]
pub struct ThermalErrors {
    t_ref_c: f64,
    inv_half_width: f64,
    accel: Axes,
    gyro: Axes,
    /// Hysteresis branch state z ∈ [−1, 1] (+1 heating, −1 cooling).
    z: f64,
    last_temp_c: f64,
}

impl ThermalErrors {
    /// Errors of the IMU described by `cfg`, whose temperature is `t0_c` now.
    /// The hysteresis state starts between branches (z = 0).
    pub fn new(cfg: &ThermalParams, t0_c: f64) -> Self {
        Self {
            t_ref_c: cfg.t_ref_c,
            inv_half_width: 2.0 / cfg.hysteresis_width_c,
            accel: cfg.accel.axes(),
            gyro: cfg.gyro.axes(),
            z: 0.0,
            last_temp_c: t0_c,
        }
    }

    /// Set the hysteresis state (e.g. +1 after a long heating).
    pub fn set_hysteresis_state(&mut self, z: f64) {
        self.z = z.clamp(-1.0, 1.0);
    }

    /// Hysteresis state z.
    pub fn hysteresis_state(&self) -> f64 {
        self.z
    }

    /// The perturbation at true temperature `temp_c` and rate `dtdt_c_s`.
    #[inline]
    pub fn step(&mut self, temp_c: f64, dtdt_c_s: f64) -> SensorPerturbation {
        self.advance(temp_c);
        self.eval(temp_c, dtdt_c_s)
    }

    /// Update the hysteresis state to true temperature `temp_c` (the state
    /// part of [`ThermalErrors::step`]).
    #[inline]
    pub fn advance(&mut self, temp_c: f64) {
        let dz = (temp_c - self.last_temp_c) * self.inv_half_width;
        self.z = (self.z + dz).clamp(-1.0, 1.0);
        self.last_temp_c = temp_c;
    }

    /// The perturbation at `temp_c` with the current hysteresis state (no update).
    #[inline]
    pub fn eval(&self, temp_c: f64, dtdt_c_s: f64) -> SensorPerturbation {
        let x = temp_c - self.t_ref_c;
        let (accel_bias_m_s2, accel_scale) = self.accel.eval(x, dtdt_c_s, self.z);
        let (gyro_bias_rad_s, gyro_scale) = self.gyro.eval(x, dtdt_c_s, self.z);
        SensorPerturbation {
            gyro_bias_rad_s,
            gyro_scale,
            accel_bias_m_s2,
            accel_scale,
        }
    }
}
