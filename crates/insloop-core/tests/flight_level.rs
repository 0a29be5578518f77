//! Ten minutes of level flight from trim in calm air, truth navigation
//! (required: altitude within ±1 m, airspeed within ±0.5 m/s).

use insloop_core::flight::{Flight, FlightConfig};

#[test]
fn ten_minutes_level_calm_truth_nav() {
    let cfg = FlightConfig::default(); // Aerosonde, 25 m/s, 300 m, 100 Hz, no wind
    let mut f = Flight::new(&cfg, 0, 0).unwrap();
    let (h0, v0) = (cfg.initial.alt_m, cfg.initial.airspeed_m_s);
    let (mut dh, mut dv) = (0f64, 0f64);
    for _ in 0..60_000 {
        assert!(f.step().is_ok());
        let s = &f.aircraft.state;
        dh = dh.max((s.alt_m - h0).abs());
        dv = dv.max((s.v_n.norm() - v0).abs()); // still air: ground speed = airspeed
    }
    println!("max |Δh| = {dh:.3e} m, max |ΔVa| = {dv:.3e} m/s");
    assert!(dh <= 1.0, "altitude excursion {dh} m");
    assert!(dv <= 0.5, "airspeed excursion {dv} m/s");
    // The run lasted the full 10 min.
    assert!((f.t_s() - 600.0).abs() < 1e-6);
}

#[test]
fn rk4_substeps_converge_in_a_turning_flight() {
    // RK4 at 100 Hz against 4 substeps through a 90° corner and its re-capture
    // (surfaces moving every step): the trajectories agree to < 0.1 mm, far
    // below the metre-level requirements — the step is well inside RK4's
    // stability and accuracy region (fastest mode: roll subsidence ≈ 20 /s).
    let mut cfg = FlightConfig::default();
    cfg.mission.waypoints = vec![
        insloop_core::control::Waypoint::ne(500.0, 0.0, 300.0, 25.0),
        insloop_core::control::Waypoint::ne(500.0, 2000.0, 300.0, 25.0),
    ];
    let mut a = Flight::new(&cfg, 0, 0).unwrap();
    let mut b = Flight::new(
        &FlightConfig {
            substeps: 4,
            ..cfg.clone()
        },
        0,
        0,
    )
    .unwrap();
    for _ in 0..6000 {
        assert!(a.step().is_ok());
        assert!(b.step().is_ok());
    }
    let earth = insloop_core::earth::Earth::krasovsky();
    let (sa, sb) = (a.aircraft.state, b.aircraft.state);
    let d = earth.enu_offset_m(sa.lat, sa.lon, sa.alt_m, sb.lat, sb.lon, sb.alt_m);
    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    println!("1 vs 4 substeps after 60 s of turning flight: {dist:.2e} m");
    assert!(dist < 1e-4, "{dist}");
}
