//! IMU temperature dynamics: a lumped first-order thermal mass exchanging heat
//! with the ambient air, heated by its own electronics.
//!
//! Model (Newton's law of cooling for one lumped mass; Incropera & DeWitt,
//! *Fundamentals of Heat and Mass Transfer*, 6th ed., §5.2 lumped capacitance):
//!
//! ```text
//! dT/dt = (T_amb(h) + S(t) − T) / τ                      (1)
//! dS/dt = (S_f − S) / τ_w,   S(0) = 0                    (2)  power-on warm-up
//! T_amb(h) = T_ISA(h) + ΔT_day                          (3)
//! ```
//!
//! T_ISA is the shared U.S. Standard Atmosphere 1976 of
//! `environment::atmosphere` (geopotential altitude, lapse −6.5 K/km to the
//! tropopause, constant above).
//!
//! `S` is the self-heating rise: it settles at `self_heating_c` (S_f) with the
//! warm-up time constant `warmup_tau_s` (τ_w, the electronics' own warm-up;
//! 0 = the rise is there from power-on), and `T` follows ambient + S with the
//! case time constant `tau_s` (τ). T(0) = `start_temp_c` (default: soaked to
//! the ambient at the start altitude).
//!
//! Exact discretisation for a step Δt with the ambient held over the step
//! (zero-order hold), x = T − T_amb − S_f, y = S − S_f, a = e^{−Δt/τ},
//! a_w = e^{−Δt/τ_w}:
//!
//! ```text
//! y⁺ = a_w·y
//! x⁺ = a·x + c·y,   c = τ_w (a_w − a)/(τ_w − τ)   (c = (Δt/τ)·a when τ_w = τ)
//! ```
//!
//! which, with S settled, is T⁺ = T_target + (T − T_target)·e^{−Δt/τ}.

use super::{finite, non_negative, positive, ThermalParams};
use crate::environment::atmosphere::Isa;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Parameters of the IMU temperature dynamics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ThermalModelConfig {
    /// IMU temperature at power-on, °C; absent = the ambient at the start.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_temp_c: Option<f64>,
    /// Time constant of the IMU toward ambient + self-heating, s.
    pub tau_s: f64,
    /// Time constant of the self-heating warm-up after power-on, s (0 = none).
    pub warmup_tau_s: f64,
    /// Final self-heating rise above ambient, °C.
    pub self_heating_c: f64,
    /// Day offset added to the ISA temperature (ISA+ΔT day), °C.
    pub day_offset_c: f64,
}

impl Default for ThermalModelConfig {
    fn default() -> Self {
        Self {
            start_temp_c: None,
            tau_s: 600.0,
            warmup_tau_s: 120.0,
            self_heating_c: 10.0,
            day_offset_c: 0.0,
        }
    }
}

impl ThermalModelConfig {
    pub(super) fn validate(&self, prefix: &str) -> Result<()> {
        if let Some(t) = self.start_temp_c {
            finite(prefix, "start_temp_c", t)?;
            if !(-100.0..=200.0).contains(&t) {
                return Err(Error::config(
                    super::join(prefix, "start_temp_c"),
                    format!("{t} °C is outside −100…200 °C"),
                ));
            }
        }
        positive(prefix, "tau_s", self.tau_s)?;
        non_negative(prefix, "warmup_tau_s", self.warmup_tau_s)?;
        finite(prefix, "self_heating_c", self.self_heating_c)?;
        finite(prefix, "day_offset_c", self.day_offset_c)?;
        Ok(())
    }
}

/// 0 °C in kelvin.
const ZERO_C_K: f64 = 273.15;

/// The IMU temperature state, stepped with a fixed Δt.
#[derive(Clone, Debug)]
pub struct ThermalModel {
    inv_tau: f64,
    self_heating_c: f64,
    /// The shared USSA-1976 atmosphere with ΔT = `day_offset_c`.
    isa: Isa,
    // Discretisation constants (precomputed: no exp per step).
    a: f64,
    a_w: f64,
    c: f64,
    /// True IMU temperature T, °C.
    temp_c: f64,
    /// y = S − S_f.
    y: f64,
    ambient_c: f64,
}

impl ThermalModel {
    /// Power on at altitude `alt0_m` (ambient from the ISA + day offset).
    pub fn new(p: &ThermalParams, dt_s: f64, alt0_m: f64) -> Result<Self> {
        let isa = Self::isa_of(&p.model);
        Self::with_ambient(p, dt_s, isa.temperature_k(alt0_m) - ZERO_C_K)
    }

    /// Power on in air at `ambient_c` (used by the thermal chamber).
    pub fn with_ambient(p: &ThermalParams, dt_s: f64, ambient_c: f64) -> Result<Self> {
        let cfg = &p.model;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::config("dt_s", format!("must be > 0, got {dt_s}")));
        }
        let tau = cfg.tau_s;
        let tau_w = cfg.warmup_tau_s;
        let a = (-dt_s / tau).exp();
        let (a_w, c, y0) = if tau_w > 0.0 {
            let a_w = (-dt_s / tau_w).exp();
            let c = if ((tau_w - tau) / tau).abs() < 1e-9 {
                dt_s / tau * a
            } else {
                tau_w * (a_w - a) / (tau_w - tau)
            };
            (a_w, c, -cfg.self_heating_c)
        } else {
            (0.0, 0.0, 0.0)
        };
        Ok(Self {
            inv_tau: 1.0 / tau,
            self_heating_c: cfg.self_heating_c,
            isa: Self::isa_of(cfg),
            a,
            a_w,
            c,
            temp_c: cfg.start_temp_c.unwrap_or(ambient_c),
            y: y0,
            ambient_c,
        })
    }

    /// Settle the state at ambient + full self-heating (an IMU powered long ago).
    pub fn settle(&mut self, ambient_c: f64) {
        self.ambient_c = ambient_c;
        self.y = 0.0;
        self.temp_c = ambient_c + self.self_heating_c;
    }

    /// One step at geometric altitude `alt_m`; returns (T, dT/dt) at the step's end.
    #[inline]
    pub fn step(&mut self, alt_m: f64) -> (f64, f64) {
        self.step_ambient(self.ambient_at_c(alt_m))
    }

    /// Ambient air temperature at geometric altitude `alt_m`, °C (ISA + ΔT day).
    #[inline]
    pub fn ambient_at_c(&self, alt_m: f64) -> f64 {
        self.isa.temperature_k(alt_m) - ZERO_C_K
    }

    fn isa_of(cfg: &ThermalModelConfig) -> Isa {
        Isa {
            temperature_offset_k: cfg.day_offset_c,
        }
    }

    /// One step with the ambient temperature given; returns (T, dT/dt).
    #[inline]
    pub fn step_ambient(&mut self, ambient_c: f64) -> (f64, f64) {
        self.ambient_c = ambient_c;
        let target = ambient_c + self.self_heating_c;
        let x = self.temp_c - target;
        let x_new = self.a * x + self.c * self.y;
        self.y *= self.a_w;
        self.temp_c = target + x_new;
        (self.temp_c, self.dtdt_c_s())
    }

    /// True IMU temperature, °C.
    #[inline]
    pub fn temp_c(&self) -> f64 {
        self.temp_c
    }

    /// Current self-heating rise S, °C.
    #[inline]
    pub fn self_heating_c(&self) -> f64 {
        self.self_heating_c + self.y
    }

    /// Ambient temperature of the last step, °C.
    #[inline]
    pub fn ambient_c(&self) -> f64 {
        self.ambient_c
    }

    /// dT/dt from eq. (1) at the current state, °C/s (exact, not differenced).
    #[inline]
    pub fn dtdt_c_s(&self) -> f64 {
        (self.ambient_c + self.self_heating_c + self.y - self.temp_c) * self.inv_tau
    }
}
