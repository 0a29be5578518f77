//! Aiding sensors: each turns the truth into an optional measurement at its own
//! rate and latency, from its own seeded random streams (DESIGN.md §3).
//!
//! Every sensor has the same shape: a serde config with named presets, and a
//! struct built by `new(cfg, dt_s, seed, run)` whose `step(k, &truth)` is called
//! every IMU step and returns `Some(measurement)` only on the step a measurement
//! is delivered. The sampling and delivery grid is [`timing::EpochClock`]; each
//! measurement carries its time of validity `t_valid_s` (earlier than the
//! delivery time by the latency).
//!
//! (Provisional module file: the lead's version adds `pitot`.)

pub mod baro;
pub mod gnss;
pub mod magnetometer;
pub mod timing;
pub mod wmm;

/// What the aiding sensors see of the truth at the end of step k (t = k·Δt).
#[derive(Clone, Copy, Debug)]
pub struct SensorTruth {
    pub t_s: f64,
    /// Truth at the centre of mass (crate::ins::NavState for now; the lead moves NavState to crate::nav).
    pub nav: crate::ins::NavState,
    /// Inertial body rate, rad/s (lever-arm velocity).
    pub omega_ib_b: crate::attitude::V3,
    /// True static pressure and air temperature at the true height (the loop fills them from the scenario's ISA with its temperature offset).
    pub pressure_pa: f64,
    pub air_temp_k: f64,
    /// True IMU/board temperature, °C (the thermal model's), for temperature coefficients.
    pub board_temp_c: f64,
}
