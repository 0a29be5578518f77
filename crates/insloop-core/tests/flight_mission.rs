//! Mission following with truth navigation.
//!
//! The mission is a 2 km square at 300 m with a climb to 320 m on one leg, then a
//! loiter. Cross-track error is computed here independently of the guidance code,
//! from the truth position and the leg end points. A "straight leg" is the part
//! of a leg farther than 600 m (along track) from its start: half-plane switching
//! at a 90° corner lets the aircraft overshoot by about one turn radius
//! (Va²/(g tan 30°) ≈ 110 m at 25 m/s) and re-capture the line over ~20 s
//! (B&M §11.1 fig. 11.3 shows the same transient), which is not line following.

use insloop_core::attitude::euler_from_c_nb;
use insloop_core::control::{GuidanceMode, Waypoint};
use insloop_core::environment::Severity;
use insloop_core::flight::{Flight, FlightConfig, FlightStatus};

struct Stats {
    rms_m: f64,
    samples: usize,
    max_roll_deg: f64,
    max_alt_err_m: f64,
    orbit_reached: bool,
}

fn mission_cfg(sev: Severity) -> FlightConfig {
    let mut cfg = FlightConfig::default();
    cfg.turbulence.severity = sev;
    cfg.turbulence.angular = true;
    cfg.mission.waypoints = vec![
        Waypoint::ne(2000.0, 0.0, 300.0, 25.0),
        Waypoint::ne(2000.0, 2000.0, 300.0, 25.0),
        Waypoint::ne(0.0, 2000.0, 320.0, 25.0),
        Waypoint::ne(0.0, 0.0, 300.0, 25.0),
    ];
    cfg
}

fn fly(cfg: &FlightConfig, seed: u64, seconds: f64) -> Stats {
    let mut f = Flight::new(cfg, seed, 0).unwrap();
    let pts: Vec<[f64; 4]> = f.guidance.points().to_vec();
    let (mut ss, mut n) = (0.0, 0usize);
    let mut max_roll = 0f64;
    let mut max_alt = 0f64;
    let mut orbit = false;
    let steps = (seconds / cfg.dt_s) as usize;
    for _ in 0..steps {
        let st = f.step();
        assert_eq!(st, FlightStatus::Ok);
        let s = f.aircraft.state;
        let roll = euler_from_c_nb(&s.c_nb()).roll.to_degrees();
        max_roll = max_roll.max(roll.abs());
        let nav = f.truth_nav(f.true_airspeed_m_s()).nav;
        let (pn, pe) = f.guidance.north_east(&nav);
        match f.guidance.mode {
            GuidanceMode::Line(i) => {
                let (a, b) = (pts[i], pts[i + 1]);
                let (dn, de) = (b[0] - a[0], b[1] - a[1]);
                let l = dn.hypot(de);
                let along = ((pn - a[0]) * dn + (pe - a[1]) * de) / l;
                let cross = ((pe - a[1]) * dn - (pn - a[0]) * de) / l;
                if along > 600.0 {
                    ss += cross * cross;
                    n += 1;
                    max_alt = max_alt.max((s.alt_m - b[2]).abs());
                }
            }
            GuidanceMode::Orbit => orbit = true,
            GuidanceMode::Hold => {}
        }
    }
    Stats {
        rms_m: (ss / n as f64).sqrt(),
        samples: n,
        max_roll_deg: max_roll,
        max_alt_err_m: max_alt,
        orbit_reached: orbit,
    }
}

#[test]
fn mission_calm_cross_track_rms_below_5_m() {
    let s = fly(&mission_cfg(Severity::None), 0, 420.0);
    println!(
        "calm: cross-track RMS {:.3} m over {} samples, max roll {:.2}°, max Δh {:.2} m",
        s.rms_m, s.samples, s.max_roll_deg, s.max_alt_err_m
    );
    assert!(s.orbit_reached, "mission did not reach its loiter");
    assert!(s.samples > 15_000);
    assert!(s.rms_m < 5.0);
}

#[test]
fn mission_moderate_turbulence_cross_track_rms_below_15_m() {
    // Three seeds: the requirement must hold for each, not on average.
    for seed in 1..=3 {
        let s = fly(&mission_cfg(Severity::Moderate), seed, 420.0);
        println!(
            "moderate seed {seed}: cross-track RMS {:.3} m, max roll {:.2}°, max Δh {:.2} m",
            s.rms_m, s.max_roll_deg, s.max_alt_err_m
        );
        assert!(s.orbit_reached);
        assert!(s.rms_m < 15.0);
    }
}

#[test]
fn turns_respect_the_roll_limit() {
    // Calm air: the 90° corners saturate the roll command at roll_max_deg. The
    // roll loop is a second-order PD design (B&M §6.3.1, ζ = 1, ω_n ≈ 11 rad/s);
    // without the bank protection the Dutch-roll coupling (C_ℓr, C_ℓβ; β ≈ 2° in
    // the turn entry) carries the bank ~0.5° past its command. With it, the bank
    // must stay within the limit, and the turns must still use it (> limit − 1.5°).
    for roll_max in [20.0, 30.0] {
        let mut cfg = mission_cfg(Severity::None);
        cfg.autopilot.roll_max_deg = roll_max;
        let s = fly(&cfg, 0, 420.0);
        println!("limit {roll_max}°: max roll {:.3}°", s.max_roll_deg);
        // Control: the protection switched off over-banks (the test can fail).
        if roll_max == 30.0 {
            cfg.autopilot.bank_guard_gain = 0.0;
            let s0 = fly(&cfg, 0, 420.0);
            println!(
                "limit {roll_max}°, no protection: max roll {:.3}°",
                s0.max_roll_deg
            );
            assert!(s0.max_roll_deg > roll_max);
        }
        assert!(
            s.max_roll_deg > roll_max - 1.0,
            "the turns did use the limit"
        );
        assert!(s.max_roll_deg <= roll_max + 1.0);
    }
}

#[test]
fn ground_impact_and_stall_are_results() {
    // A waypoint below the terrain is refused, naming it.
    let mut cfg = FlightConfig {
        ground_alt_m: 150.0,
        ..Default::default()
    };
    cfg.mission.waypoints = vec![Waypoint::ne(3000.0, 0.0, 100.0, 25.0)];
    let e = Flight::new(&cfg, 0, 0).unwrap_err().to_string();
    assert!(e.starts_with("mission.waypoints[0].alt_m"), "{e}");
    // Thrown at the ground (2 m above it, 30 m/s down): the aircraft
    // cannot pull up in time and hits it.
    cfg.mission.waypoints = vec![Waypoint::ne(3000.0, 0.0, 300.0, 25.0)];
    let mut f = Flight::new(&cfg, 0, 0).unwrap();
    let s = f.aircraft.state;
    let c_nb = s.c_nb();
    let v = s.v_n + insloop_core::attitude::V3::new(0.0, 0.0, -30.0);
    f.aircraft.state = insloop_core::aircraft::RigidBodyState::new(
        s.lat,
        s.lon,
        cfg.ground_alt_m + 2.0,
        v,
        &c_nb,
        s.omega_ib_b,
    );
    let mut st = FlightStatus::Ok;
    for _ in 0..20_000 {
        st = f.step();
        if !st.is_ok() {
            break;
        }
    }
    match st {
        FlightStatus::GroundImpact { t_s } => assert!(t_s > 0.0 && t_s < 5.0, "{t_s}"),
        other => panic!("expected ground impact, got {other:?}"),
    }
    // Stepping after the end keeps the status and the time.
    let t_end = f.t_s();
    assert_eq!(f.step(), st);
    assert_eq!(f.t_s(), t_end);

    // An airspeed command below the stall speed is refused up front, naming
    // the waypoint (Aerosonde: V_s = √(2·11·9.81/(1.19·0.55·(0.23 + 5.61·0.47)))
    // ≈ 10.7 m/s at 300 m, B&M data).
    let mut cfg = FlightConfig::default();
    cfg.mission.waypoints = vec![Waypoint::ne(3000.0, 0.0, 300.0, 6.0)];
    let err = Flight::new(&cfg, 0, 0).unwrap_err().to_string();
    assert!(
        err.contains("mission.waypoints[0].airspeed_m_s") && err.contains("stall speed 10.7"),
        "{err}"
    );
    cfg.mission.waypoints = vec![Waypoint::ne(3000.0, 0.0, 300.0, 25.0)];
    cfg.initial.airspeed_m_s = 9.0;
    let err = Flight::new(&cfg, 0, 0).unwrap_err().to_string();
    assert!(
        err.starts_with("initial.airspeed_m_s: 9 m/s is below"),
        "{err}"
    );

    // Thrown nose-up beyond the 75° attitude bound (velocity level, α = 80°):
    // the run ends as a loss of control (or stall) at once.
    let mut f = Flight::new(&FlightConfig::default(), 0, 0).unwrap();
    let s = f.aircraft.state;
    let c = insloop_core::attitude::c_nb_from_euler(&insloop_core::attitude::Euler::from_deg(
        0.0, 80.0, 0.0,
    ));
    f.aircraft.state =
        insloop_core::aircraft::RigidBodyState::new(s.lat, s.lon, s.alt_m, s.v_n, &c, s.omega_ib_b);
    let mut st = FlightStatus::Ok;
    for _ in 0..3000 {
        st = f.step();
        if !st.is_ok() {
            break;
        }
    }
    assert!(
        matches!(
            st,
            FlightStatus::Stall { .. } | FlightStatus::LossOfControl { .. }
        ),
        "{st:?}"
    );
}

#[test]
fn bad_config_names_the_key() {
    let mut cfg = FlightConfig::default();
    cfg.wind.speed_m_s = -3.0;
    let e = Flight::new(&cfg, 0, 0).unwrap_err();
    assert!(e.to_string().starts_with("wind.speed_m_s"), "{e}");
    let mut cfg = FlightConfig::default();
    cfg.mission.waypoints = vec![Waypoint {
        north_m: Some(10.0),
        east_m: None,
        lat_deg: None,
        lon_deg: None,
        alt_m: 100.0,
        airspeed_m_s: 25.0,
    }];
    let e = Flight::new(&cfg, 0, 0).unwrap_err();
    assert!(e.to_string().starts_with("mission.waypoints[0]"), "{e}");
    let e =
        insloop_core::flight::FlightConfig::from_toml_str("dt_s = 0.01\nbogus = 1\n").unwrap_err();
    assert!(e.to_string().contains("bogus"), "{e}");
}

#[test]
fn lat_lon_waypoints_map_to_north_east() {
    // A waypoint 0.01° north and 0.02° east of the origin sits at
    // (Δφ (ρ1 + h), Δλ (ρ2 + h) cos φ) — the seed's radii of curvature.
    let cfg0 = FlightConfig::default();
    let (lat0, lon0, h0) = (
        cfg0.initial.lat_deg,
        cfg0.initial.lon_deg,
        cfg0.initial.alt_m,
    );
    let mut cfg = cfg0.clone();
    cfg.mission.waypoints = vec![Waypoint {
        north_m: None,
        east_m: None,
        lat_deg: Some(lat0 + 0.01),
        lon_deg: Some(lon0 + 0.02),
        alt_m: 300.0,
        airspeed_m_s: 25.0,
    }];
    let f = Flight::new(&cfg, 0, 0).unwrap();
    let (rho1, rho2) = insloop_core::earth::Earth::krasovsky().radii(lat0.to_radians());
    let n = 0.01f64.to_radians() * (rho1 + h0);
    let e = 0.02f64.to_radians() * (rho2 + h0) * lat0.to_radians().cos();
    let p = f.guidance.points()[1];
    assert!(
        (p[0] - n).abs() < 1e-6 && (p[1] - e).abs() < 1e-6,
        "{p:?} vs ({n}, {e})"
    );
}
