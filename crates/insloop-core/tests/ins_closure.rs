//! Closure: ideal IMU from a known trajectory → SINS must reproduce the truth
//! (DESIGN.md §5; pyins tests/test_strapdown.py does the same check).
//! Required limits: 1 h stationary / cruise < 1 m horizontal for both
//! algorithms; 30-min manoeuvring flight < 5 m with `increments`.

mod common;
use common::{generate, run, run_with};
use insloop_core::ins::{Algorithm, VerticalChannel};

const STATIONARY_1H: &str = r#"
[start]
lat_deg = 55.0
lon_deg = 37.0
alt_m = 150.0
heading_deg = 30.0
[[segment]]
kind = "hold"
duration_s = 3600.0
"#;

const CRUISE_1H: &str = r#"
[start]
lat_deg = 55.0
lon_deg = 37.0
alt_m = 1000.0
speed_m_s = 50.0
heading_deg = 45.0
[[segment]]
kind = "hold"
duration_s = 3600.0
"#;

#[test]
fn val_closure_stationary_1h_both_algorithms() {
    let data = generate(STATIONARY_1H, 100.0);
    for (alg, inc) in [(Algorithm::Seed, false), (Algorithm::Increments, true)] {
        let (errs, worst) = run(&data, alg, VerticalChannel::Inertial, inc);
        let last = errs.last().unwrap();
        eprintln!(
            "stationary {alg:?}: max horizontal {worst:.3e} m, final up {:.3e} m",
            last.up_m
        );
        assert!(worst < 1.0, "{alg:?}: {worst} m");
    }
}

#[test]
fn val_closure_cruise_1h_both_algorithms() {
    let data = generate(CRUISE_1H, 100.0);
    for (alg, inc) in [(Algorithm::Seed, false), (Algorithm::Increments, true)] {
        let (errs, worst) = run(&data, alg, VerticalChannel::Inertial, inc);
        let last = errs.last().unwrap();
        eprintln!(
            "cruise {alg:?}: max horizontal {worst:.3e} m, final up {:.3e} m",
            last.up_m
        );
        assert!(worst < 1.0, "{alg:?}: {worst} m");
    }
}

#[test]
fn val_closure_manoeuvring_30min() {
    let spec = common::trajectories::s_turns_climbing(12, 0.0);
    let data = generate(&spec, 100.0);
    let (_, worst_inc) = run(
        &data,
        Algorithm::Increments,
        VerticalChannel::Inertial,
        true,
    );
    eprintln!("S-turns increments: max horizontal {worst_inc:.3e} m");
    assert!(worst_inc < 5.0, "increments: {worst_inc} m");

    // Seed (Heun, order 2): halving Δt must shrink the error by ≥ 2² = 4.
    let (_, worst_seed_100) = run(&data, Algorithm::Seed, VerticalChannel::Inertial, false);
    let data200 = generate(&spec, 200.0);
    let (_, worst_seed_200) = run(&data200, Algorithm::Seed, VerticalChannel::Inertial, false);
    let ratio = worst_seed_100 / worst_seed_200;
    eprintln!("S-turns seed: 100 Hz {worst_seed_100:.3e} m, 200 Hz {worst_seed_200:.3e} m, ratio {ratio:.2}");
    assert!(ratio >= 4.0 * 0.95, "order-2 ratio {ratio}");
}

/// The trajectories the fidelity comparisons fly: 1 h of cruise, 30 min of
/// climbing S-turns, 1 h standing still.
fn fidelity_trajectories() -> [(&'static str, String); 3] {
    [
        ("cruise 1 h", CRUISE_1H.to_string()),
        (
            "S-turns 30 min",
            common::trajectories::s_turns_climbing(12, 0.0),
        ),
        ("stationary 1 h", STATIONARY_1H.to_string()),
    ]
}

/// sin φ, cos φ carried between steps (`ins::lat_sin_cos`, anchored in `near::SinCosAnchor`) against libm at every
/// step: the closure errors of both algorithms change by less than 1 % of
/// the error itself, at every sample (the carried values differ from libm's
/// by rounding only, so the difference is far smaller still).
#[test]
fn val_closure_carried_trig_within_1pc_of_exact() {
    for (name, spec) in fidelity_trajectories() {
        let data = generate(&spec, 100.0);
        for (alg, inc) in [(Algorithm::Seed, false), (Algorithm::Increments, true)] {
            let v = VerticalChannel::Inertial;
            let (exact, worst_exact) = run_with(&data, alg, v, inc, |ins| ins.exact_trig = true);
            let (carried, worst_carried) = run_with(&data, alg, v, inc, |ins| {
                assert!(!ins.exact_trig, "carried is the default")
            });
            let diff = exact
                .iter()
                .zip(&carried)
                .map(|(a, b)| (a.east_m - b.east_m).hypot(a.north_m - b.north_m))
                .fold(0.0f64, f64::max);
            eprintln!(
                "{name} {alg:?}: max horizontal {worst_exact:.6e} m exact, {worst_carried:.6e} m carried, \
                 largest difference {diff:.3e} m"
            );
            assert!(diff <= 0.01 * worst_exact, "{name} {alg:?}: {diff} m");
            assert!((worst_carried - worst_exact).abs() <= 0.01 * worst_exact);
        }
    }
}

/// C_nb re-orthonormalised every `ins::ORTHONORMALISE_EVERY` increments steps
/// (the default) against every step, over the same three trajectories: the
/// error histories differ by less than 1 % of the largest error at every
/// sample. Where that error is itself rounding (the 1 h cruise closes to
/// ~2 µm against its 1 m requirement, stationary to 0), the bound is 0.1 µm
/// instead: rounding level too. The 1 h turbulent flight of
/// tests/flight_stages.rs (closure 13.0 m, Schuler 401 m) is the comparison
/// at realistic errors.
#[test]
fn val_closure_sparse_orthonormalisation_within_1pc_of_every_step() {
    use insloop_core::ins::ORTHONORMALISE_EVERY;
    const {
        assert!(
            ORTHONORMALISE_EVERY > 1,
            "the test compares two different paths"
        )
    };
    let mut results = Vec::new();
    for (name, spec) in fidelity_trajectories() {
        let data = generate(&spec, 100.0);
        let v = VerticalChannel::Inertial;
        let alg = Algorithm::Increments;
        let (every, worst_every) =
            run_with(&data, alg, v, true, |ins| ins.orthonormalise_every = 1);
        let (sparse, _) = run_with(&data, alg, v, true, |ins| {
            assert_eq!(ins.orthonormalise_every, ORTHONORMALISE_EVERY)
        });
        let diff = every
            .iter()
            .zip(&sparse)
            .map(|(a, b)| (a.east_m - b.east_m).hypot(a.north_m - b.north_m))
            .fold(0.0f64, f64::max);
        eprintln!(
            "{name}: max horizontal {worst_every:.6e} m every step; every \
             {ORTHONORMALISE_EVERY} differs by {diff:.3e} m"
        );
        results.push((name, diff, worst_every));
    }
    for (name, diff, worst_every) in results {
        let bound = if worst_every < 1e-4 {
            1e-7
        } else {
            0.01 * worst_every
        };
        assert!(diff <= bound, "{name}: {diff} m (error {worst_every} m)");
    }
}
