//! The third-order barometric loop (`ins.vertical = "baro"`, no filter):
//! a constant vertical accelerometer bias that makes the free inertial
//! channel run away is absorbed (the loop's integrator estimates it).

use insloop_core::sim::{run, RunStatus, Scenario};

mod common;
use common::mission::mission_head;

fn scenario(vertical: &str) -> String {
    let head = mission_head(
        "baro-loop",
        600.0,
        &[(3000.0, 0.0, 400.0), (3000.0, 3000.0, 300.0)],
    );
    format!(
        r#"{head}[imu]
preset = "ideal"
accel.bias_mg = [0.0, 0.0, 2.0]
[ins]
vertical = "{vertical}"
[sensors.baro]
preset = "ideal"
[navigation]
source = "truth"
baro_loop_tau_s = 20.0
"#
    )
}

#[test]
fn val_baro_loop_absorbs_a_vertical_accel_bias() {
    // Free channel: 2 mg gives ½·0.0196·t² ≈ 3.5 km in 600 s (more with the
    // 2g/R feedback); the loop: a third-order loop with an integrator has
    // no steady-state error for a constant bias; its transient peak is
    // ≈ b τ² · O(1) = 0.0196 · 400 ≈ 8 m; after 10 τ it must be < 0.5 m.
    let free = run(
        &Scenario::from_toml(&scenario("inertial"), "t.toml").unwrap(),
        0,
    )
    .unwrap();
    let e_free = free.channel("err_up_m").unwrap();
    assert!(
        e_free[e_free.len() - 1].abs() > 1000.0,
        "free channel {}",
        e_free[e_free.len() - 1]
    );

    let out = run(
        &Scenario::from_toml(&scenario("baro"), "t.toml").unwrap(),
        0,
    )
    .unwrap();
    assert_eq!(out.status, Some(RunStatus::Ok));
    let t = &out.t_s;
    let e = out.channel("err_up_m").unwrap();
    let peak = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let late = e
        .iter()
        .zip(t)
        .filter(|(_, &t)| t > 200.0)
        .fold(0.0f64, |m, (x, _)| m.max(x.abs()));
    eprintln!("baro loop: peak |err_up| {peak:.2} m, after 200 s {late:.3} m");
    assert!(peak < 20.0, "peak {peak}");
    assert!(late < 0.5, "after 10 tau {late}");
}
