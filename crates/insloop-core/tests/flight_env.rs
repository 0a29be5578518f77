//! Environment inside the flight loop: steady wind, discrete gusts, and the
//! navigation seam (the autopilot flies what the navigation says).

use insloop_core::control::Waypoint;
use insloop_core::environment::GustConfig;
use insloop_core::flight::{Flight, FlightConfig};

#[test]
fn crosswind_leg_is_tracked_with_a_crab() {
    // 8 m/s from the West across a northbound leg: the ground track must stay on
    // the line (course loop on the ground course), the nose pointing into the
    // wind by the drift angle asin(8/25) ≈ 18.7° (wind triangle).
    let mut cfg = FlightConfig::default();
    cfg.wind.speed_m_s = 8.0;
    cfg.wind.from_deg = 270.0;
    cfg.mission.waypoints = vec![Waypoint::ne(6000.0, 0.0, 300.0, 25.0)];
    let mut f = Flight::new(&cfg, 0, 0).unwrap();
    let (mut ss, mut n) = (0.0, 0);
    for k in 0..16_000 {
        assert!(f.step().is_ok());
        if k > 6000 {
            let c = f.guidance.cross_track_m;
            ss += c * c;
            n += 1;
        }
    }
    let rms = (ss / n as f64).sqrt();
    let t = f.truth();
    let heading = insloop_core::attitude::euler_from_c_nb(&t.c_nb).heading;
    let crab = insloop_core::attitude::angle_diff(heading, 0.0).to_degrees();
    let expect = -(8.0f64 / 25.0).asin().to_degrees();
    println!("crosswind: cross-track RMS {rms:.3} m, crab {crab:.2}° (wind triangle {expect:.2}°)");
    assert!(rms < 1.0);
    // β is small and trimmed out; the crab matches the wind triangle to 1°.
    assert!((crab - expect).abs() < 1.0);
    assert!((t.airspeed_m_s - 25.0).abs() < 0.2);
}

#[test]
fn discrete_gust_enters_the_wind_with_its_shape() {
    // MIL-F-8785C §3.7.3: v = (v_m/2)(1 − cos(πx/d_m)); at x = d_m/2 the gust is
    // half its amplitude. A vertical (body z) gust of 4 m/s, d_m = 100 m.
    let mut cfg = FlightConfig::default();
    cfg.wind.gusts = vec![GustConfig {
        start_s: 10.0,
        length_m: 100.0,
        w_m_s: 4.0,
        ..Default::default()
    }];
    let mut f = Flight::new(&cfg, 0, 0).unwrap();
    let mut x = 0.0;
    let mut checked = false;
    while f.t_s() < 30.0 {
        let t_before = f.t_s();
        assert!(f.step().is_ok());
        if t_before >= 10.0 {
            x += f.truth().airspeed_m_s * cfg.dt_s; // air distance since the start
        }
        if !checked && x >= 50.0 {
            // The body-z gust, rotated to ENU, must be ≈ half the amplitude.
            let w_n = f.truth().wind_n;
            let w_b = f.truth().c_nb.transpose() * w_n;
            assert!((w_b.z - 2.0).abs() < 0.1, "{w_b}");
            checked = true;
        }
    }
    assert!(checked);
    // After the ramp the full gust stays (standard shape) and the autopilot
    // holds the height against it.
    let w_b = f.truth().c_nb.transpose() * f.truth().wind_n;
    assert!((w_b.norm() - 4.0).abs() < 1e-9);
    assert!((f.aircraft.state.alt_m - 300.0).abs() < 5.0);
}

#[test]
fn autopilot_flies_the_navigation_solution_not_the_truth() {
    // The closed-loop seam: a navigation solution reading 10 m too high makes the
    // aircraft settle 10 m below the commanded 300 m ("control by SINS data").
    let mut f = Flight::new(&FlightConfig::default(), 0, 0).unwrap();
    for _ in 0..12_000 {
        let mut nav = f.truth_nav(f.true_airspeed_m_s());
        nav.nav.alt_m += 10.0;
        assert!(f.step_with_nav(&nav).is_ok());
    }
    let h = f.aircraft.state.alt_m;
    assert!((h - 290.0).abs() < 0.5, "{h}");
}

#[test]
fn same_seed_same_flight_other_seed_other_turbulence() {
    let mut cfg = FlightConfig::default();
    cfg.turbulence.severity = insloop_core::environment::Severity::Moderate;
    let run = |c: &FlightConfig, seed: u64, run: u64| {
        let mut f = Flight::new(c, seed, run).unwrap();
        for _ in 0..2000 {
            f.step();
        }
        f.aircraft.state
    };
    let a = run(&cfg, 42, 0);
    assert_eq!(a, run(&cfg, 42, 0));
    assert_ne!(a, run(&cfg, 42, 1));
    assert_ne!(a, run(&cfg, 43, 0));
}
