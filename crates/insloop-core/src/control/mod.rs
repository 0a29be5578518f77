//! Control: the autopilot (successive loop closure) and path guidance.
//!
//! The autopilot reads a [`NavInput`] — a navigation solution plus gyro rates and
//! an air-data airspeed — never the truth directly, so the closed loop can feed it
//! from the truth or from the SINS ("control by SINS data").

pub mod autopilot;
pub mod guidance;

pub use autopilot::{Autopilot, AutopilotCommand, AutopilotConfig, Gains};
pub use guidance::{Guidance, GuidanceConfig, GuidanceMode, MissionConfig, Waypoint};

use crate::attitude::V3;
use crate::nav::NavState;

/// What the autopilot reads each step, and where each signal comes from:
/// - `nav`: attitude, velocity and position — the truth or the SINS solution;
/// - `omega_b`: body rates (FRD, rad/s) — the (ideal or erroneous) gyro output
///   ω_ib^b, or the truth ω_ib^b; the Earth-rate part (< 1e-4 rad/s) is not removed,
///   as a real autopilot's rate damping does not remove it either;
/// - `airspeed_m_s`: the air-data (pitot) model — true airspeed plus bias and noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavInput {
    pub nav: NavState,
    pub omega_b: V3,
    pub airspeed_m_s: f64,
}
