//! The truth IMU: an ideal IMU in the flying aircraft must read what the
//! physics says. Reference: `insloop_core::trajectory::ideal_imu` (independent
//! code: ω_ib^b = ω_nb^b + C_bn(ω_ie^n + ω_en^n), f_b = C_bn(dv_n/dt +
//! (2ω_ie^n + ω_en^n) × v_n − g_n); Groves 2nd ed. eqs. 5.44/5.54) fed with
//! kinematics taken from the truth trajectory by central finite differences —
//! not from the dynamics' own derivative.

use insloop_core::aircraft::TruthSample;
use insloop_core::attitude::{M3, V3};
use insloop_core::control::Waypoint;
use insloop_core::earth::Earth;
use insloop_core::flight::{Flight, FlightConfig};
use insloop_core::trajectory::{ideal_imu, KinematicPoint};

fn vee(m: &M3) -> V3 {
    // skew-symmetric part → vector
    V3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

/// Truth samples of a run: every step.
fn record(cfg: &FlightConfig, steps: usize) -> Vec<TruthSample> {
    let mut f = Flight::new(cfg, 0, 0).unwrap();
    let mut out = vec![f.truth()];
    for _ in 0..steps {
        assert!(f.step().is_ok());
        out.push(f.truth());
    }
    out
}

/// Max |Δω| and |Δf| between the sampled truth IMU and ideal_imu at samples
/// `range` of a record.
fn compare(rec: &[TruthSample], dt: f64, range: std::ops::Range<usize>) -> (f64, f64) {
    let earth = Earth::krasovsky();
    let (mut dw, mut df) = (0f64, 0f64);
    for k in range {
        let (a, s, b) = (&rec[k - 1], &rec[k], &rec[k + 1]);
        let a_n = (b.v_n - a.v_n) / (2.0 * dt);
        let omega_nb_b = vee(&(s.c_nb.transpose() * (b.c_nb - a.c_nb) / (2.0 * dt)));
        let p = KinematicPoint {
            lat: s.lat,
            lon: s.lon,
            alt_m: s.alt_m,
            v_n: s.v_n,
            a_n,
            c_nb: s.c_nb,
            omega_nb_b,
        };
        let (w, f) = ideal_imu(&earth, &p);
        dw = dw.max((w - s.omega_ib_b).amax());
        df = df.max((f - s.f_b).amax());
    }
    (dw, df)
}

#[test]
fn ideal_imu_in_trimmed_level_flight() {
    let cfg = FlightConfig::default();
    let rec = record(&cfg, 1000);
    // From 2 s on: the autopilot's first reaction to the Earth-rate part of the
    // gyro rates (a few µrad of surface) has died out.
    let (dw, df) = compare(&rec, cfg.dt_s, 200..999);
    println!("level: max |Δω| = {dw:.2e} rad/s, max |Δf| = {df:.2e} m/s²");
    // Against the Earth-rate (7e-5 rad/s) and Coriolis (3e-3 m/s²) terms being
    // checked, the finite-difference agreement is 4 orders of magnitude tighter.
    assert!(dw < 1e-8, "{dw}");
    assert!(df < 3e-7, "{df}");
    // The gyro sees Earth rate plus transport rate (ω_nb ≈ 0 in level flight):
    // ω_ib^b ≈ C_bn(ω_ie^n + ω_en^n), the transport part being v/R ≈ 3.9e-6 rad/s;
    // the residual body motion (the autopilot's slow reaction to the Earth-rate
    // part of its gyro feedback, ~3e-7 rad/s) stays well below that.
    let earth = Earth::krasovsky();
    let s = &rec[500];
    let w_in = earth.omega_ie_n(s.lat) + earth.transport_rate(s.lat, s.alt_m, &s.v_n);
    let resid = (s.omega_ib_b - s.c_nb.transpose() * w_in).norm();
    println!("level: |ω_ib^b − C_bn(ω_ie + ω_en)| = {resid:.2e} rad/s");
    assert!(resid < 1e-6, "{resid}");
    assert!((w_in - earth.omega_ie_n(s.lat)).norm() > 3e-6);
    // The accelerometer reads the reaction to gravity plus the Coriolis term
    // (≈ 2Ω sinφ v ≈ 3e-3 m/s² here): |f| − g is of that order, not zero.
    let g = earth.gravity(s.lat, s.alt_m);
    let d = s.f_b.norm() - g;
    assert!(d.abs() < 5e-3 && d.abs() > 1e-5, "{d}");
}

#[test]
fn ideal_imu_in_a_steady_orbit() {
    let mut cfg = FlightConfig::default();
    cfg.mission.waypoints = vec![Waypoint::ne(300.0, 0.0, 300.0, 25.0)];
    cfg.mission.orbit_radius_m = 250.0;
    let rec = record(&cfg, 12_000);
    // Last 20 s: settled on the circle, bank ≈ 14°, yaw rate ≈ 0.1 rad/s.
    let (dw, df) = compare(&rec, cfg.dt_s, 10_000..11_999);
    println!("orbit: max |Δω| = {dw:.2e} rad/s, max |Δf| = {df:.2e} m/s²");
    assert!(rec[11_000].omega_ib_b.z.abs() > 0.05, "not turning");
    // Central differences: O(Δt² ω² |a|)/6 ≈ 1e-5; plus the step-to-step change
    // of the control surfaces (f_b is sampled with the step's inputs).
    assert!(dw < 1e-6, "{dw}");
    assert!(df < 1e-3, "{df}");
}

#[test]
fn increments_integrate_the_rates() {
    let mut cfg = FlightConfig::default();
    cfg.mission.waypoints = vec![Waypoint::ne(300.0, 0.0, 300.0, 25.0)];
    cfg.mission.orbit_radius_m = 250.0;
    let rec = record(&cfg, 12_000);
    let dt = cfg.dt_s;
    let (mut eth, mut ev) = (0f64, 0f64);
    // The settled orbit: smooth rates (during the turn-in the surfaces move
    // every step and the rates have kinks at the step boundaries).
    for k in 10_000..rec.len() {
        // Trapezoid rule over the step: error Δt³/12 · (second derivative).
        let th = (rec[k - 1].omega_ib_b + rec[k].omega_ib_b) * (0.5 * dt);
        let dv = (rec[k - 1].f_b + rec[k].f_b) * (0.5 * dt);
        eth = eth.max((th - rec[k].dtheta_b).amax());
        ev = ev.max((dv - rec[k].dv_b).amax());
    }
    println!("increments: max |Δθ − trap| = {eth:.2e} rad, max |Δv − trap| = {ev:.2e} m/s");
    // |Δθ| ≈ 1e-3 rad and |Δv| ≈ 0.1 m/s per step: relative agreement < 1e-5
    // (a wrong RK4 weighting of the increment states shows at ≳ 1e-6 rad).
    assert!(eth < 1e-8, "{eth}");
    assert!(ev < 1e-6, "{ev}");
}

#[test]
fn lever_arm_adds_the_rotational_terms() {
    let mut cfg = FlightConfig::default();
    cfg.mission.waypoints = vec![Waypoint::ne(300.0, 0.0, 300.0, 25.0)];
    let mut cfg_l = cfg.clone();
    let r = V3::new(0.4, -0.2, 0.1);
    cfg_l.imu_lever_arm_m = [r.x, r.y, r.z];
    let a = record(&cfg, 2000);
    let b = record(&cfg_l, 2000);
    let dt = cfg.dt_s;
    let mut err = 0f64;
    let mut size = 0f64;
    for k in 1..2000 {
        // Dynamics do not depend on where the IMU sits.
        assert_eq!(a[k].omega_ib_b, b[k].omega_ib_b);
        let w = a[k].omega_ib_b;
        // ω̇ at the end of step k with that step's inputs, from a quadratic
        // through ω_{k−1}, ω_k with the step mean Δθ/Δt (no input change inside
        // the step, so ω is smooth there): ω̇ = (4D − 6M)/Δt, D = ω_k − ω_{k−1},
        // M = Δθ/Δt − ω_{k−1}; error O(Δt² ω⃛).
        let d = a[k].omega_ib_b - a[k - 1].omega_ib_b;
        let m = a[k].dtheta_b / dt - a[k - 1].omega_ib_b;
        let w_dot = (4.0 * d - 6.0 * m) / dt;
        let expect = w_dot.cross(&r) + w.cross(&w.cross(&r));
        let got = b[k].f_b - a[k].f_b;
        err = err.max((got - expect).amax());
        size = size.max(expect.amax());
    }
    println!("lever arm: max term {size:.2e}, max error {err:.2e} m/s²");
    assert!(size > 1e-3, "the test exercised the lever arm");
    assert!(err < 0.05 * size, "{err} vs {size}");
}
