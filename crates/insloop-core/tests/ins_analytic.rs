//! Analytic error responses of a stationary SINS (DESIGN.md §5):
//! Schuler oscillation from an accelerometer bias, growth from a gyro drift, and
//! divergence of the free vertical channel. Formulas: Titterton & Weston,
//! *Strapdown Inertial Navigation Technology* 2nd ed., §12.3 (single-channel
//! error model: δN = b·R/g·(1 − cos ω_s t), δN = R·ε·(t − sin(ω_s t)/ω_s),
//! ω_s = √(g/R)) and §12.3.4 (vertical channel: δh = b/κ²·(cosh κt − 1),
//! κ² = −∂g/∂h ≈ 2g/R).

use insloop_core::attitude::{c_nb_from_euler, Euler, V3};
use insloop_core::earth::Earth;
use insloop_core::ins::{Algorithm, Ins, VerticalChannel};
use insloop_core::nav::{nav_error, NavError, NavState};
use insloop_core::trajectory::{ideal_imu, KinematicPoint};

const RATE_HZ: f64 = 100.0;

/// Stationary truth at lat 55° with heading `heading_deg`; ideal IMU constant.
fn stationary(heading_deg: f64) -> (NavState, V3, V3) {
    let earth = Earth::krasovsky();
    let c_nb = c_nb_from_euler(&Euler::from_deg(heading_deg, 0.0, 0.0));
    let p = KinematicPoint {
        lat: 55f64.to_radians(),
        lon: 37f64.to_radians(),
        alt_m: 0.0,
        v_n: V3::zeros(),
        a_n: V3::zeros(),
        c_nb,
        omega_nb_b: V3::zeros(),
    };
    let (w, f) = ideal_imu(&earth, &p);
    (
        NavState {
            lat: p.lat,
            lon: p.lon,
            alt_m: 0.0,
            v_n: V3::zeros(),
            c_nb,
        },
        w,
        f,
    )
}

/// Run both algorithms with constant corrupted inputs; error sampled each second.
fn run(
    alg: Algorithm,
    vertical: VerticalChannel,
    heading_deg: f64,
    dw: V3,
    df: V3,
    seconds: usize,
) -> Vec<NavError> {
    run_with(alg, vertical, heading_deg, dw, df, seconds, |_| {})
}

/// [`run`] with the SINS's switches set by `configure` before the first step.
fn run_with(
    alg: Algorithm,
    vertical: VerticalChannel,
    heading_deg: f64,
    dw: V3,
    df: V3,
    seconds: usize,
    configure: impl Fn(&mut Ins),
) -> Vec<NavError> {
    let earth = Earth::krasovsky();
    let (truth, w, f) = stationary(heading_deg);
    let (w, f) = (w + dw, f + df);
    let dt = 1.0 / RATE_HZ;
    let mut ins = Ins::new(earth, truth, alg, vertical);
    configure(&mut ins);
    let mut out = vec![NavError::default()];
    for _ in 0..seconds {
        for _ in 0..RATE_HZ as usize {
            match alg {
                Algorithm::Seed => ins.step_rates(&w, &f, &w, &f, dt),
                Algorithm::Increments => ins.step_increments(&(w * dt), &(f * dt), dt),
            }
        }
        out.push(nav_error(&earth, ins.state(), &truth));
    }
    out
}

fn schuler(earth: &Earth) -> (f64, f64, f64) {
    let lat = 55f64.to_radians();
    let (rho1, _) = earth.radii(lat);
    let g = earth.gravity(lat, 0.0);
    (rho1, g, (g / rho1).sqrt())
}

#[test]
fn val_schuler_north_accel_bias() {
    let earth = Earth::krasovsky();
    let (r, g, ws) = schuler(&earth);
    let b = 1e-3;
    for alg in [Algorithm::Seed, Algorithm::Increments] {
        // Heading 0: body x points North, so the x accelerometer is the north one.
        let e = run(
            alg,
            VerticalChannel::Fixed,
            0.0,
            V3::zeros(),
            V3::new(b, 0.0, 0.0),
            6000,
        );
        for t in [600usize, 1200] {
            let expect = b * r / g * (1.0 - (ws * t as f64).cos());
            let got = e[t].north_m;
            eprintln!("{alg:?} Schuler t={t}: {got:.4} m vs {expect:.4} m");
            assert!(
                (got - expect).abs() < 0.01 * expect.abs(),
                "{alg:?} t={t}: {got} vs {expect}"
            );
        }
        // Period from the first two upward zero crossings of the north
        // velocity error (which goes as sin ω_s t).
        let v: Vec<f64> = e.iter().map(|x| x.v_n.y).collect();
        let mut crossings = Vec::new();
        for k in 1..v.len() {
            if v[k - 1] < 0.0 && v[k] >= 0.0 {
                crossings.push((k - 1) as f64 + v[k - 1] / (v[k - 1] - v[k]));
            }
        }
        // The first upward crossing is at T (v starts at 0 going up, down through T/2).
        let period = crossings[0];
        let expect = 2.0 * std::f64::consts::PI / ws;
        eprintln!("{alg:?} Schuler period {period:.1} s vs {expect:.1} s");
        assert!((period / expect - 1.0).abs() < 0.005);
    }
}

#[test]
fn val_east_gyro_drift_north_error() {
    let earth = Earth::krasovsky();
    let (r, _, ws) = schuler(&earth);
    let eps = 0.01f64.to_radians() / 3600.0;
    for alg in [Algorithm::Seed, Algorithm::Increments] {
        // Heading 90°: body x points East, so the x gyro is the east one. A
        // positive east drift tilts the computed Up towards South: δN < 0.
        let e = run(
            alg,
            VerticalChannel::Fixed,
            90.0,
            V3::new(eps, 0.0, 0.0),
            V3::zeros(),
            1200,
        );
        let t = 1200.0;
        let expect = -r * eps * (t - (ws * t).sin() / ws);
        let got = e[1200].north_m;
        eprintln!("{alg:?} gyro drift: {got:.4} m vs {expect:.4} m");
        assert!(
            (got - expect).abs() < 0.02 * expect.abs(),
            "{alg:?}: {got} vs {expect}"
        );
    }
}

#[test]
fn val_vertical_channel_divergence() {
    let earth = Earth::krasovsky();
    let lat = 55f64.to_radians();
    let (rho1, rho2) = earth.radii(lat);
    let g = earth.gravity(lat, 0.0);
    let tau_expect = ((rho1 * rho2).sqrt() / (2.0 * g)).sqrt();
    let b = 1e-4;
    for alg in [Algorithm::Seed, Algorithm::Increments] {
        // Level: body z is Down, so +b on z reads as a downward specific force
        // error, i.e. δh accelerates downward: δh = −b/κ²(cosh κt − 1).
        let e = run(
            alg,
            VerticalChannel::Inertial,
            0.0,
            V3::zeros(),
            V3::new(0.0, 0.0, b),
            3000,
        );
        // Solve δh(t) = −b τ² (cosh(t/τ) − 1) for τ at t = 3000 s by bisection.
        let t = 3000.0;
        let h = e[3000].up_m;
        assert!(h < 0.0);
        let (mut lo, mut hi) = (100.0f64, 2000.0f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            let model = -b * mid * mid * ((t / mid).cosh() - 1.0);
            // |model| decreases with τ
            if model.abs() > h.abs() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let tau = 0.5 * (lo + hi);
        eprintln!("{alg:?} vertical: δh(3000 s) = {h:.1} m, τ = {tau:.1} s vs √(R/2g) = {tau_expect:.1} s");
        assert!((tau / tau_expect - 1.0).abs() < 0.05);
    }
}

/// The Schuler cases of the `*_within_1pc_*` tests — a north accelerometer
/// bias and an east gyro drift, with their analytic north errors — run by
/// `paths` as (reference, shortcut) for (heading, Δω, Δf, seconds): from
/// t = 300 s (before, both are near zero and their difference is rounding)
/// the shortcut stays within 1 % of the reference's error against the formula.
fn assert_schuler_paths_within_1pc(
    label: &str,
    paths: impl Fn(f64, V3, V3, usize) -> (Vec<NavError>, Vec<NavError>),
) {
    let earth = Earth::krasovsky();
    let (r, g, ws) = schuler(&earth);
    let (b, eps) = (1e-3, 0.01f64.to_radians() / 3600.0);
    for (what, heading, dw, df, seconds) in [
        ("accel bias", 0.0, V3::zeros(), V3::new(b, 0.0, 0.0), 1200),
        (
            "gyro drift",
            90.0,
            V3::new(eps, 0.0, 0.0),
            V3::zeros(),
            1200,
        ),
    ] {
        let (reference, shortcut) = paths(heading, dw, df, seconds);
        let model = |t: f64| {
            if what == "accel bias" {
                b * r / g * (1.0 - (ws * t).cos())
            } else {
                -r * eps * (t - (ws * t).sin() / ws)
            }
        };
        let (mut worst_model, mut worst_diff) = (0.0f64, 0.0f64);
        for t in 300..=seconds {
            worst_model = worst_model.max((reference[t].north_m - model(t as f64)).abs());
            worst_diff = worst_diff.max((reference[t].north_m - shortcut[t].north_m).abs());
        }
        eprintln!(
            "{label} {what}: largest |reference − formula| {worst_model:.3e} m, \
             |shortcut − reference| {worst_diff:.3e} m"
        );
        assert!(worst_diff <= 0.01 * worst_model, "{label} {what}");
    }
}

/// sin φ, cos φ carried between steps (`ins::lat_sin_cos`, anchored in
/// `near::SinCosAnchor`) against libm at every step: the Schuler response to
/// a north accelerometer bias and the ramp from an east gyro drift (the two
/// tests above) move by less than 1 % of their error against the analytic
/// formulas, at every second of the run.
#[test]
fn val_schuler_carried_trig_within_1pc_of_exact() {
    for alg in [Algorithm::Seed, Algorithm::Increments] {
        assert_schuler_paths_within_1pc(&format!("{alg:?} carried trig"), |h, dw, df, s| {
            let v = VerticalChannel::Fixed;
            (
                run_with(alg, v, h, dw, df, s, |ins| ins.exact_trig = true),
                run_with(alg, v, h, dw, df, s, |ins| {
                    assert!(!ins.exact_trig, "carried is the default")
                }),
            )
        });
    }
}

/// C_nb re-orthonormalised every `ins::ORTHONORMALISE_EVERY` increments steps
/// (the default) against every step: the Schuler response to a north
/// accelerometer bias and the ramp from an east gyro drift move by less than
/// 1 % of their error against the analytic formulas, at every second.
#[test]
fn val_schuler_sparse_orthonormalisation_within_1pc_of_every_step() {
    use insloop_core::ins::ORTHONORMALISE_EVERY;
    const {
        assert!(
            ORTHONORMALISE_EVERY > 1,
            "the test compares two different paths"
        )
    };
    let label = format!("orthonormalised every {ORTHONORMALISE_EVERY}");
    assert_schuler_paths_within_1pc(&label, |h, dw, df, s| {
        let (alg, v) = (Algorithm::Increments, VerticalChannel::Fixed);
        (
            run_with(alg, v, h, dw, df, s, |ins| ins.orthonormalise_every = 1),
            run_with(alg, v, h, dw, df, s, |_| {}),
        )
    });
}
