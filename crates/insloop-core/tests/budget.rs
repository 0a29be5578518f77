//! The error budget's two propagation paths agree: a random constant of
//! variance σ² (covariance through `errmodel::Budget`) and a known constant
//! of value σ (mean error through Φ) are the same linear response, so their
//! second moments must be equal; sources that are off contribute nothing.

use insloop_core::budget::error_budget;
use insloop_core::sim::Scenario;

mod common;
use common::mission::mission_head;

/// A 300-s leg and turn at 300 m, 25 m/s, calm air, truth-fed guidance.
fn scenario(imu: &str) -> Scenario {
    let head = mission_head(
        "budget-test",
        300.0,
        &[(3000.0, 0.0, 320.0), (3000.0, 3000.0, 320.0)],
    );
    let text = format!(
        r#"{head}[imu]
preset = "ideal"
{imu}
[navigation]
source = "truth"
"#
    );
    Scenario::from_toml(&text, "budget-test").unwrap()
}

fn final_moment(sc: &Scenario, source: &str) -> Vec<f64> {
    let b = error_budget(sc, 0.1).unwrap();
    let (_, m) = b.moments.iter().find(|(l, _)| l == source).unwrap();
    m.last().unwrap().iter().copied().collect()
}

#[test]
fn random_and_known_constants_have_the_same_second_moment() {
    for (random, known, rs, ks) in [
        (
            "accel = { turn_on_bias_sigma_mg = [1.0, 0.0, 0.0] }",
            "accel = { bias_mg = [1.0, 0.0, 0.0] }",
            "turn_on_bias",
            "constant_bias",
        ),
        (
            "gyro = { scale_factor_sigma_ppm = [0.0, 0.0, 20000.0] }",
            "gyro = { scale_factor_ppm = [0.0, 0.0, 20000.0] }",
            "scale_factor",
            "scale_factor",
        ),
        (
            "gyro = { misalignment_sigma_mrad = [0.0, 0.0, 0.0, 0.0, 0.0, 5.0] }",
            "gyro = { misalignment_mrad = [0.0, 0.0, 0.0, 0.0, 0.0, 5.0] }",
            "misalignment",
            "misalignment",
        ),
    ] {
        let a = final_moment(&scenario(random), rs);
        let b = final_moment(&scenario(known), ks);
        let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak > 1.0, "{ks}: no error to compare ({peak})");
        let worst = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        // The two paths differ only in floating-point rounding (Van Loan vs
        // Φ·x): 1e-9 of the peak.
        assert!(worst < 1e-9 * peak, "{rs} vs {ks}: {worst} of {peak}");
    }
}

#[test]
fn sources_that_are_off_contribute_nothing_and_the_total_adds_up() {
    let sc = scenario("accel = { turn_on_bias_sigma_mg = 1.0 }\ngyro = { arw_deg_rt_h = 0.5 }");
    let b = error_budget(&sc, 0.1).unwrap();
    let lines = b.lines();
    let get = |s: &str| {
        lines
            .iter()
            .find(|l| {
                l.source == s && l.metric == "horizontal_position_m" && l.statistic == "final"
            })
            .unwrap()
            .value
    };
    let (t, w) = (get("turn_on_bias"), get("white_noise"));
    assert!(t > 1.0 && w > 1.0);
    for s in [
        "constant_bias",
        "scale_factor",
        "misalignment",
        "ar1_noise",
        "random_walk",
        "initial_errors",
    ] {
        // initial_errors: the SINS starts on the truth; nav_error_state's
        // geodetic round trip leaves ~1e-11 m.
        assert!(get(s) < 1e-9, "{s}: {}", get(s));
    }
    // Independent sources: second moments add.
    assert!((get("total").powi(2) / (t * t + w * w) - 1.0).abs() < 1e-12);
}
