//! Helpers shared by the SINS validation tests.
#![allow(dead_code)]

pub mod mission;
pub mod thermal;
pub mod trajectories;

use insloop_core::earth::Earth;
use insloop_core::ins::{Algorithm, Ins, VerticalChannel};
use insloop_core::nav::{nav_error, NavError};
use insloop_core::trajectory::{IdealImuData, Trajectory, TrajectorySpec};

pub fn generate(toml: &str, rate_hz: f64) -> IdealImuData {
    let spec = TrajectorySpec::from_toml(toml).expect("spec");
    let tr = Trajectory::new(Earth::krasovsky(), &spec).expect("trajectory");
    tr.generate(rate_hz, 4).expect("generate")
}

/// Run the SINS over ideal data, initialised at the truth; return the error at
/// every sample and the largest horizontal error.
pub fn run(
    data: &IdealImuData,
    alg: Algorithm,
    vertical: VerticalChannel,
    use_increments: bool,
) -> (Vec<NavError>, f64) {
    run_with(data, alg, vertical, use_increments, |_| {})
}

/// [`run`] with the SINS's switches set by `configure` before the first step
/// (the exact reference paths of the fidelity tests).
pub fn run_with(
    data: &IdealImuData,
    alg: Algorithm,
    vertical: VerticalChannel,
    use_increments: bool,
    configure: impl Fn(&mut Ins),
) -> (Vec<NavError>, f64) {
    let earth = Earth::krasovsky();
    let mut ins = Ins::new(earth, data.truth[0], alg, vertical);
    configure(&mut ins);
    let mut errs = Vec::with_capacity(data.len());
    errs.push(NavError::default());
    let mut worst: f64 = 0.0;
    for k in 1..data.len() {
        if use_increments {
            ins.step_increments(&data.dtheta_b[k], &data.dv_b[k], data.dt);
        } else {
            ins.step_rates(
                &data.omega_ib_b[k - 1],
                &data.f_b[k - 1],
                &data.omega_ib_b[k],
                &data.f_b[k],
                data.dt,
            );
        }
        let e = nav_error(&earth, ins.state(), &data.truth[k]);
        // f64::max ignores NaN: a diverged run must not pass as "small error".
        assert!(
            e.east_m.is_finite() && e.north_m.is_finite() && e.up_m.is_finite(),
            "non-finite error at sample {k}"
        );
        worst = worst.max(e.east_m.hypot(e.north_m));
        errs.push(e);
    }
    (errs, worst)
}
