//! Fidelity of the step's shortcuts: the RK4 stages take sin/cos of the
//! latitude, α, β and the stall blend's e^{Mα} from anchors (near.rs: a libm
//! value plus an angle-addition series, the anchor carried from step to
//! step) instead of calling libm, the latitude's Earth quantities (sin/cos
//! φ, radii, Earth rate, gravity's latitude factors) once a step at the
//! mid-step latitude instead of at every stage, and the autopilot's pitch,
//! roll and course and the guidance's path and orbit angles from anchors
//! too. Over a 1 h flight in moderate turbulence (a box, then the orbit about
//! its last waypoint) the SINS closure (ideal increments from the truth) and
//! the Schuler response to an initial velocity error must change by less
//! than 1 % of their own size against the reference path
//! (`RigidBody::libm_every_stage`, `RigidBody::earth_every_stage`,
//! `Autopilot::libm_angles`, `Guidance::libm_angles`).

use insloop_core::control::Waypoint;
use insloop_core::environment::Severity;
use insloop_core::flight::{Flight, FlightConfig};
use insloop_core::ins::{Algorithm, Ins, VerticalChannel};
use insloop_core::nav::{nav_error, NavState};

/// A thesis-like flight: 5 m/s wind, moderate turbulence, a climbing box.
fn config() -> FlightConfig {
    let mut c = FlightConfig::default();
    c.initial.alt_m = 400.0;
    c.wind.speed_m_s = 5.0;
    c.wind.from_deg = 270.0;
    c.turbulence.severity = Severity::Moderate;
    c.mission.waypoints = vec![
        Waypoint::ne(4000.0, 0.0, 700.0, 25.0),
        Waypoint::ne(4000.0, 3000.0, 1000.0, 25.0),
        Waypoint::ne(0.0, 3000.0, 1000.0, 25.0),
        Waypoint::ne(0.0, 0.0, 1000.0, 25.0),
        Waypoint::ne(4000.0, 0.0, 1000.0, 25.0),
        Waypoint::ne(4000.0, 3000.0, 1000.0, 25.0),
    ];
    c
}

/// Initial north-velocity error of the Schuler run, m/s.
const DV_NORTH: f64 = 0.5;

struct Flown {
    /// Largest horizontal closure error, m.
    closure_m: f64,
    /// North error of the run started with `DV_NORTH`, every 1 s, m.
    schuler_north_m: Vec<f64>,
    /// Truth latitude every 1 s (to show the two paths differ at all).
    lat: Vec<f64>,
}

fn fly(libm_every_stage: bool, earth_every_stage: bool, seconds: usize) -> Flown {
    let cfg = config();
    let mut f = Flight::new(&cfg, 7, 0).unwrap();
    f.aircraft.body.libm_every_stage = libm_every_stage;
    f.aircraft.body.earth_every_stage = earth_every_stage;
    // The control side's anchors follow the derivative's switch.
    f.autopilot.libm_angles = libm_every_stage;
    f.guidance.libm_angles = libm_every_stage;
    let earth = f.earth;
    let t0 = f.truth_nav(25.0).nav;
    let mut closure = Ins::new(earth, t0, Algorithm::Increments, VerticalChannel::Inertial);
    let mut v0 = t0;
    v0.v_n.y += DV_NORTH;
    let mut schuler = Ins::new(earth, v0, Algorithm::Increments, VerticalChannel::Inertial);
    let mut out = Flown {
        closure_m: 0.0,
        schuler_north_m: Vec::new(),
        lat: Vec::new(),
    };
    let per_s = (1.0 / cfg.dt_s).round() as usize;
    for k in 1..=seconds * per_s {
        assert!(f.step().is_ok(), "flight ended at step {k}");
        let (dth, dv) = f.aircraft.increments();
        closure.step_increments(&dth, &dv, cfg.dt_s);
        schuler.step_increments(&dth, &dv, cfg.dt_s);
        let truth: NavState = f.truth_nav(0.0).nav;
        let e = nav_error(&earth, closure.state(), &truth);
        out.closure_m = out.closure_m.max(e.east_m.hypot(e.north_m));
        if k % per_s == 0 {
            out.schuler_north_m
                .push(nav_error(&earth, schuler.state(), &truth).north_m);
            out.lat.push(truth.lat);
        }
    }
    out
}

/// `fast` against `exact`: the paths differ, their closure errors and
/// Schuler responses agree to 1 % of their size.
fn assert_within_1pc(what: &str, exact: &Flown, fast: &Flown) {
    // The two paths are different computations …
    assert!(exact.lat != fast.lat, "{what}: the switch changed nothing");
    // … whose closure errors agree to 1 % of their size.
    let d_closure = (fast.closure_m - exact.closure_m).abs();
    eprintln!(
        "{what}: closure: reference {:.6e} m, fast {:.6e} m, difference {d_closure:.3e} m",
        exact.closure_m, fast.closure_m
    );
    assert!(
        exact.closure_m > 0.0 && exact.closure_m < 50.0,
        "{}",
        exact.closure_m
    );
    assert!(d_closure < 0.01 * exact.closure_m, "{what}: {d_closure} m");
    // Schuler: δv/ω_s peak north error (ω_s = √(g/R), period 84.4 min);
    // the two paths agree to 1 % of the peak at every second.
    let peak = exact
        .schuler_north_m
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let omega_s = (9.81f64 / 6.371e6).sqrt();
    let analytic = DV_NORTH / omega_s;
    let d_schuler = exact
        .schuler_north_m
        .iter()
        .zip(&fast.schuler_north_m)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!(
        "{what}: Schuler: peak {peak:.3} m (δv/ω_s = {analytic:.3} m), largest difference {d_schuler:.3e} m"
    );
    assert!((peak / analytic - 1.0).abs() < 0.2, "{peak} vs {analytic}");
    assert!(d_schuler < 0.01 * peak, "{what}: {d_schuler} m");
}

#[test]
fn val_stage_shortcuts_keep_closure_and_schuler_within_1_percent() {
    let seconds = 3600;
    // Everything at every stage by libm vs the shipped path.
    let exact = fly(true, true, seconds);
    let fast = fly(false, false, seconds);
    assert_within_1pc("all shortcuts", &exact, &fast);
}

#[test]
fn val_earth_held_over_the_step_keeps_closure_and_schuler_within_1_percent() {
    let seconds = 3600;
    // The Earth quantities alone (anchors on in both).
    let exact = fly(false, true, seconds);
    let fast = fly(false, false, seconds);
    assert_within_1pc("Earth held", &exact, &fast);
}

/// C_nb re-orthonormalised every `ins::ORTHONORMALISE_EVERY` increments steps
/// (the default) against every step, on the flight above (series path):
/// the closure and the Schuler response differ by less than 1 % of their
/// own size.
#[test]
fn val_sparse_orthonormalisation_keeps_closure_and_schuler_within_1_percent() {
    use insloop_core::ins::ORTHONORMALISE_EVERY;
    const {
        assert!(
            ORTHONORMALISE_EVERY > 1,
            "the test compares two different paths"
        )
    };
    let cfg = config();
    let mut f = Flight::new(&cfg, 7, 0).unwrap();
    let earth = f.earth;
    let t0 = f.truth_nav(25.0).nav;
    let mut v0 = t0;
    v0.v_n.y += DV_NORTH;
    // [closure, Schuler] × [every step, sparse].
    let new = |s: NavState, every: bool| {
        let mut i = Ins::new(earth, s, Algorithm::Increments, VerticalChannel::Inertial);
        if every {
            i.orthonormalise_every = 1;
        }
        i
    };
    let mut ins = [new(t0, true), new(t0, false), new(v0, true), new(v0, false)];
    let (mut closure, mut d_closure) = ([0.0f64; 2], 0.0f64);
    let (mut peak, mut d_schuler) = (0.0f64, 0.0f64);
    let per_s = (1.0 / cfg.dt_s).round() as usize;
    for k in 1..=3600 * per_s {
        assert!(f.step().is_ok(), "flight ended at step {k}");
        let (dth, dv) = f.aircraft.increments();
        for i in &mut ins {
            i.step_increments(&dth, &dv, cfg.dt_s);
        }
        let truth: NavState = f.truth_nav(0.0).nav;
        let e: Vec<_> = ins
            .iter()
            .map(|i| nav_error(&earth, i.state(), &truth))
            .collect();
        for j in 0..2 {
            closure[j] = closure[j].max(e[j].east_m.hypot(e[j].north_m));
        }
        d_closure = d_closure.max((e[0].east_m - e[1].east_m).hypot(e[0].north_m - e[1].north_m));
        if k % per_s == 0 {
            peak = peak.max(e[2].north_m.abs());
            d_schuler = d_schuler.max((e[2].north_m - e[3].north_m).abs());
        }
    }
    eprintln!(
        "closure: every step {:.6e} m, every {ORTHONORMALISE_EVERY} {:.6e} m, largest \
         difference {d_closure:.3e} m; Schuler peak {peak:.3} m, largest difference \
         {d_schuler:.3e} m",
        closure[0], closure[1]
    );
    assert!(closure[0] > 1.0 && closure[0] < 50.0, "{}", closure[0]);
    // Two different computations (an orthonormalisation that never ran, or
    // ran every step, would make them equal) …
    assert!(
        d_closure > 0.0 || d_schuler > 0.0,
        "every step and every {ORTHONORMALISE_EVERY} gave the same history"
    );
    // … that agree to 1 % of the errors.
    assert!(d_closure < 0.01 * closure[0], "{d_closure} m");
    assert!((closure[1] - closure[0]).abs() < 0.01 * closure[0]);
    assert!(peak > 100.0, "{peak} m");
    assert!(d_schuler < 0.01 * peak, "{d_schuler} m");
}
