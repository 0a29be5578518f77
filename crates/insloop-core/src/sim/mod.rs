//! The closed loop: truth dynamics → ideal IMU → sensor errors (+ temperature)
//! → navigator (compensation → SINS → aiding) → autopilot → actuators → truth
//! dynamics; the channel registry and the recorder's row.

pub mod channels;
pub mod dispersion;
pub mod engine;
pub mod output;
pub mod scenario;
pub mod schema;
pub mod stats;

pub use channels::{Channel, Group, Row, CHANNELS};
pub use engine::{run, Sim};
pub use output::{RunOutput, RunStatus};
pub use scenario::{NavSource, Scenario};
