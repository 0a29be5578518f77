//! The closed loop: truth dynamics → ideal IMU → sensor errors (+ temperature)
//! → compensation → SINS → autopilot → actuators → truth dynamics.

pub mod dispersion;
pub mod engine;
pub mod output;
pub mod scenario;
pub mod schema;
pub mod stats;

pub use engine::{run, Sim, CHANNELS};
pub use output::{RunOutput, RunStatus};
pub use scenario::{NavSource, Scenario};
