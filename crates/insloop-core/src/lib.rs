//! insloop-core: the engine of insloop, pure Rust.
//!
//! Data flows one way each step (DESIGN.md §4): truth dynamics → ideal IMU →
//! sensor errors (+ temperature) → navigator (compensation → SINS → aiding
//! with the sensors' measurements) → autopilot → actuators.
//! Each stage is a plain struct with a `step` method.

// Numerical code indexes parallel arrays (state vectors, samples) by one index;
// iterator chains would hide the equations.
#![allow(clippy::needless_range_loop)]

pub mod aircraft;
pub mod attitude;
pub mod budget;
pub mod control;
pub mod earth;
pub mod environment;
pub mod errmodel;
pub mod error;
pub mod flight;
pub mod imu;
pub mod ins;
pub mod interrupt;
pub mod montecarlo;
pub mod nav;
pub mod navigator;
pub mod near;
pub mod replay;
pub mod rng;
pub mod scenario;
pub mod sensors;
pub mod sim;
pub mod thermal;
pub mod trajectory;

pub use error::{Error, Result};
