//! Measurement matrices against the nonlinear measurement functions: a small
//! error δx applied to a moving, banked truth state (`apply_nav_error`, exact
//! rotation) must change each predicted measurement by H δx to first order —
//! the remainder is of second order, |φ|·|δx| ≈ 1e-5 relative here.

use insloop_core::attitude::{c_nb_from_euler, euler_from_c_nb, Euler, M3, V3};
use insloop_core::earth::Earth;
use insloop_core::errmodel::{apply_nav_error, ErrorModel, ATT, BG};
use insloop_core::nav::NavState;
use insloop_core::trajectory::{ideal_imu, KinematicPoint};
use nalgebra::{DVector, SVector};

fn truth() -> (Earth, NavState, V3) {
    let earth = Earth::krasovsky();
    let p = KinematicPoint {
        lat: 0.9,
        lon: 0.3,
        alt_m: 800.0,
        v_n: V3::new(20.0, 15.0, 1.0),
        a_n: V3::new(0.3, -0.4, 0.0),
        c_nb: c_nb_from_euler(&Euler::from_deg(53.0, 8.0, 25.0)),
        omega_nb_b: V3::new(0.05, 0.1, 0.3),
    };
    let (w, _) = ideal_imu(&earth, &p);
    let nav = NavState {
        lat: p.lat,
        lon: p.lon,
        alt_m: p.alt_m,
        v_n: p.v_n,
        c_nb: p.c_nb,
    };
    (earth, nav, w)
}

const LEVER_B: [f64; 3] = [0.8, -0.3, -0.5];
const PHI: [f64; 3] = [1e-5, -2e-5, 3e-5];

fn state_with(model: &ErrorModel, phi: V3, b_g: V3) -> DVector<f64> {
    let mut x = DVector::zeros(model.dim());
    x.fixed_rows_mut::<3>(ATT).copy_from(&phi);
    x.fixed_rows_mut::<3>(BG).copy_from(&b_g);
    x
}

fn est_of(earth: &Earth, nav: &NavState, phi: V3) -> NavState {
    let mut dx = SVector::<f64, 9>::zeros();
    dx.fixed_rows_mut::<3>(6).copy_from(&phi);
    apply_nav_error(earth, nav, &dx)
}

fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn gnss_position_lever_arm_term() {
    let (earth, nav, _) = truth();
    let model = ErrorModel::default();
    let l = V3::from(LEVER_B);
    let phi = V3::from(PHI);
    let est = est_of(&earth, &nav, phi);
    let nonlinear = DVector::from_column_slice((est.c_nb * l - nav.c_nb * l).as_slice());
    let h = model.h_gnss_position(&nav, &l);
    let lin = &h * state_with(&model, phi, V3::zeros());
    assert!(rel(&lin, &nonlinear) < 1e-3, "{lin} vs {nonlinear}");
    // δr passes through unchanged.
    assert_eq!(h[(0, 0)], 1.0);
    assert_eq!(h[(2, 2)], 1.0);
}

#[test]
fn gnss_velocity_lever_arm_terms() {
    let (earth, nav, w_ib) = truth();
    let model = ErrorModel::new(true, Default::default(), Default::default());
    let l = V3::from(LEVER_B);
    let phi = V3::from(PHI);
    let b_g = V3::new(2e-6, -1e-6, 3e-6);
    let w_in = earth.omega_ie_n(nav.lat) + earth.transport_rate(nav.lat, nav.alt_m, &nav.v_n);
    // v_a = v + C((ω_ib − Cᵀ ω_in) × l): the antenna's Earth-relative velocity.
    let v_ant = |c: &M3, w: &V3| c * (w - c.transpose() * w_in).cross(&l);
    let est = est_of(&earth, &nav, phi);
    let nonlinear = DVector::from_column_slice(
        (v_ant(&est.c_nb, &(w_ib + b_g)) - v_ant(&nav.c_nb, &w_ib)).as_slice(),
    );
    let h = model.h_gnss_velocity(&earth, &nav, &w_ib, &l);
    let lin = &h * state_with(&model, phi, b_g);
    assert!(rel(&lin, &nonlinear) < 1e-3, "{lin} vs {nonlinear}");
    // Scale factor s_g enters as diag(ω_ib) s_g, the same way as a bias.
    let sg = model.sg().unwrap();
    let mut xs = DVector::zeros(model.dim());
    xs.fixed_rows_mut::<3>(sg)
        .copy_from(&V3::new(1e-4, 0.0, 0.0));
    let mut xb = DVector::zeros(model.dim());
    xb[BG] = 1e-4 * w_ib.x;
    assert!(((&h * xs) - (&h * xb)).norm() < 1e-15);
}

#[test]
fn heading_row_on_a_banked_pitched_body() {
    let (earth, nav, _) = truth();
    let model = ErrorModel::default();
    let phi = V3::from(PHI);
    let est = est_of(&earth, &nav, phi);
    let dpsi = euler_from_c_nb(&est.c_nb).heading - euler_from_c_nb(&nav.c_nb).heading;
    let lin = (model.h_heading(&nav) * state_with(&model, phi, V3::zeros()))[0];
    assert!((lin - dpsi).abs() < 1e-3 * dpsi.abs(), "{lin} vs {dpsi}");
    // Level: δψ = φ_U exactly (the sign convention c_est = (I − [φ×]) c_true).
    let level = NavState {
        c_nb: c_nb_from_euler(&Euler::from_deg(53.0, 0.0, 0.0)),
        ..nav
    };
    let hl = model.h_heading(&level);
    assert!(hl[(0, ATT)].abs() < 1e-15 && hl[(0, ATT + 1)].abs() < 1e-15);
    assert_eq!(hl[(0, ATT + 2)], 1.0);
    let est_l = est_of(&earth, &level, V3::new(0.0, 0.0, 1e-4));
    let d = euler_from_c_nb(&est_l.c_nb).heading - euler_from_c_nb(&level.c_nb).heading;
    assert!((d - 1e-4).abs() < 1e-9, "{d}");
}

#[test]
fn baro_height_picks_the_up_error() {
    let model = ErrorModel::default();
    let h = model.h_baro_height();
    assert_eq!(h.ncols(), 15);
    assert_eq!(h.iter().filter(|&&v| v != 0.0).count(), 1);
    assert_eq!(h[(0, 2)], 1.0);
}
