//! The closed loop: with an ideal IMU it adds no error of its own;
//! its records keep the contract; failures end a run with a status.

use insloop_core::sim::{run, RunStatus, Scenario};

mod common;
use common::mission::mission_head;

/// A 10-min box mission at 300 m, 25 m/s, calm air.
fn scenario(imu: &str, source: &str, extra: &str) -> String {
    let head = mission_head(
        "test",
        600.0,
        &[
            (2000.0, 0.0, 320.0),
            (2000.0, 2000.0, 320.0),
            (0.0, 2000.0, 300.0),
        ],
    );
    format!(
        r#"{head}[imu]
preset = "{imu}"
[navigation]
source = "{source}"
{extra}
"#
    )
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn val_ideal_imu_closed_loop_is_at_closure_level() {
    // The SINS closure limit for a manoeuvring flight with `increments` is
    // < 5 m over 30 min; the loop must not add error: same bound, 10 min, and
    // in practice centimetres.
    for source in ["truth", "sins"] {
        let sc = Scenario::from_toml(&scenario("ideal", source, ""), "t.toml").unwrap();
        let out = run(&sc, 0).unwrap();
        assert_eq!(out.status, Some(RunStatus::Ok), "{source}");
        let e = out.channel("err_east_m").unwrap();
        let n = out.channel("err_north_m").unwrap();
        let h: Vec<f64> = e.iter().zip(n).map(|(a, b)| a.hypot(*b)).collect();
        let worst = max_abs(&h);
        let heading = max_abs(out.channel("err_heading_deg").unwrap());
        eprintln!("{source}: max horizontal {worst:.3e} m, heading {heading:.3e} deg");
        assert!(worst < 0.5, "{source}: {worst} m");
        assert!(heading < 1e-3, "{source}: {heading} deg");
        // The mission was flown: the aircraft went 2 km north.
        let lat = out.channel("true_lat_deg").unwrap();
        let dn = (lat.iter().cloned().fold(f64::MIN, f64::max) - lat[0]).to_radians() * 6.37e6;
        assert!(dn > 1900.0, "{dn}");
        // The sensor-error table is the run's scalars, not channels: an
        // ideal IMU has no error, so MO, POST and SIGMA are zero (rounding
        // of Δθ/Δt aside).
        assert!(out.names.iter().all(|n| !n.starts_with("stat_")));
        let names: Vec<&str> = out.stats.iter().map(|s| s.0).collect();
        let want: Vec<&str> = insloop_core::sim::channels::STAT_CHANNELS
            .iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(names, want);
        for (name, v) in &out.stats {
            assert!(v.abs() < 1e-9, "{source}: {name} = {v}");
        }
    }
}

#[test]
fn bad_scenarios_name_the_key() {
    let cases = [
        (
            scenario("ideal", "sins", "[ins]\nalgorithm = \"rk4\"\n"),
            "t.toml: ins.algorithm",
        ),
        (scenario("nope", "sins", ""), "t.toml: imu.preset"),
        (
            scenario("ideal", "sideways", ""),
            "t.toml: navigation.source",
        ),
        (
            scenario("ideal", "sins", "[rates2]\nx = 1\n"),
            "unknown field `rates2`",
        ),
        (
            scenario("ideal", "sins", "[flight]\ndt_s = 0.02\n"),
            "t.toml: flight.dt_s: is set by rates.imu_hz",
        ),
        (
            scenario("ideal", "sins", "").replace("output_hz = 10.0", "output_hz = 7.0"),
            "t.toml: rates.output_hz",
        ),
        (
            scenario("ideal", "sins", "").replace("schema_version = 1", "schema_version = 9"),
            "t.toml: schema_version",
        ),
        (
            scenario(
                "ideal",
                "sins",
                "[thermal]\npreset = \"thesis\"\nt_ref_c = \"warm\"\n",
            ),
            "t.toml: thermal.t_ref_c",
        ),
    ];
    for (text, needle) in cases {
        let e = Scenario::from_toml(&text, "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{needle:?} not in {e:?}");
    }
}

#[test]
fn ground_impact_is_a_status_with_the_record_kept() {
    // A downdraft stronger than the aircraft can climb (a waypoint below
    // the ground is refused up front): it sinks into the ground.
    let text = scenario("ideal", "truth", "").replace(
        "[imu]",
        "[flight]\nground_alt_m = 200.0\n[flight.wind]\nvertical_m_s = -12.0\n[imu]",
    );
    let sc = Scenario::from_toml(&text, "t.toml").unwrap();
    let out = run(&sc, 0).unwrap();
    match out.status {
        Some(RunStatus::FlightEnded { ref kind, t_s }) => {
            assert_eq!(kind, "ground_impact");
            assert!(t_s > 1.0 && t_s < 600.0);
            assert!((out.t_s.last().unwrap() - t_s).abs() < 0.011);
        }
        ref s => panic!("{s:?}"),
    }
}

#[test]
fn control_runs_at_its_divisor_of_the_imu_rate() {
    // rates.control_divisor = 5: guidance and autopilot update at 20 Hz, so the
    // commanded course recorded at 100 Hz changes only every fifth sample.
    let text = scenario("ideal", "truth", "")
        .replace("output_hz = 10.0", "output_hz = 100.0\ncontrol_divisor = 5")
        .replace("duration_s = 600.0", "duration_s = 120.0");
    let sc = Scenario::from_toml(&text, "t.toml").unwrap();
    let out = run(&sc, 0).unwrap();
    assert_eq!(out.status, Some(RunStatus::Ok));
    let c = out.channel("cmd_course_deg").unwrap();
    let mut changes = 0;
    for k in 1..c.len() {
        if c[k] != c[k - 1] {
            changes += 1;
            // Steps 5j+1 compute a new command (step k runs with index k − 1).
            assert_eq!((k - 1) % 5, 0, "command changed at sample {k}");
        }
    }
    assert!(changes > 100, "{changes}");
    // and the aircraft still follows its mission: 2 km north within 2 minutes
    let lat = out.channel("true_lat_deg").unwrap();
    assert!((lat.last().unwrap() - lat[0]).to_radians() * 6.37e6 > 1500.0);
}

#[test]
fn dispersions_draw_per_run_with_the_stated_distribution() {
    // init position error east ~ N(0, 10 m), heading error ~ U(−1°, 1°): over
    // N = 400 one-second runs the sample σ of err_east_m(0) must lie in the
    // 99.9 % χ² interval σ·[0.887, 1.117] (χ²_{399} quantiles 0.0005/0.9995:
    // 313.8, 497.6) and the heading errors in [−1, 1] with variance 1/3 within
    // 4 standard errors (var of U² is 4/45 → se 0.0149).
    let text = scenario(
        "ideal",
        "truth",
        "[dispersion]\n\"ins.init_position_error_m\" = { sigma = [10.0, 0.0, 0.0] }\n\"ins.init_attitude_error_deg[0]\" = { low = -1.0, high = 1.0 }\n",
    )
    .replace("duration_s = 600.0", "duration_s = 1.0");
    let sc = Scenario::from_toml(&text, "t.toml").unwrap();
    let n = 400;
    let (mut e, mut h) = (Vec::new(), Vec::new());
    for k in 0..n {
        let out = run(&sc, k).unwrap();
        e.push(out.channel("err_east_m").unwrap()[0]);
        h.push(out.channel("err_heading_deg").unwrap()[0]);
        assert!(out.channel("err_north_m").unwrap()[0].abs() < 1e-6);
    }
    let mean = e.iter().sum::<f64>() / n as f64;
    let sd = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    assert!((0.887 * 10.0..1.117 * 10.0).contains(&sd), "σ = {sd}");
    assert!(h.iter().all(|x| (-1.0..=1.0).contains(x)));
    let var = h.iter().map(|x| x * x).sum::<f64>() / n as f64;
    assert!((var - 1.0 / 3.0).abs() < 4.0 * 0.0149, "var = {var}");
    // run k is the same flight every time
    let a = run(&sc, 7).unwrap();
    let b = run(&sc, 7).unwrap();
    assert_eq!(a.channel("err_east_m"), b.channel("err_east_m"));
    // bad dispersion keys are named
    for (d, needle) in [
        (
            "\"flight.wind.speeed\" = { sigma = 1.0 }",
            "dispersion.\"flight.wind.speeed\": no such key",
        ),
        (
            "\"flight.wind.speed_m_s\" = { sigma = -1.0 }",
            "sigma: must be ≥ 0",
        ),
        (
            "\"flight.wind.speed_m_s\" = { mean = 1.0 }",
            "dispersion.\"flight.wind.speed_m_s\".mean",
        ),
        (
            "\"flight.airframe\" = { sigma = 1.0 }",
            "must be a finite number",
        ),
    ] {
        let t = scenario("ideal", "truth", &format!("[dispersion]\n{d}\n"));
        let err = Scenario::from_toml(&t, "t.toml").unwrap_err().to_string();
        assert!(err.contains(needle), "{needle:?} not in {err:?}");
    }
}
