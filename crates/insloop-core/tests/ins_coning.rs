//! Coning: a body whose axis sweeps a cone (half-angle β, frequency Ω) on a
//! stationary base. C(t) = Rz(Ωt)·Rx(β)·Rz(−Ωt) relative to the start attitude
//! gives ω_nb^b = Ω·(−sinβ sinΩt, sinβ cosΩt, cosβ − 1) (differentiate C:
//! Cᵀ dC/dt = Ω[(Cᵀe₃ − e₃)×]). Over whole cycles the attitude returns to
//! its start C(0) = Rx(β); an algorithm that ignores the non-commutativity of the increments
//! drifts by ≈ ½β²Ω·(1 − sinc ΩΔt) rad/s about the cone axis (Savage,
//! *Strapdown Analytics* §7.1.1.1): 3e-4 rad over 60 s for β = 1°, Ω = 2π·2 Hz
//! at 100 Hz. The two-sample correction leaves O((ΩΔt)⁴) of that.

use insloop_core::attitude::{c_nb_from_euler, dcm_from_rotvec, Euler, M3, V3};
use insloop_core::earth::Earth;
use insloop_core::ins::{Algorithm, Ins, VerticalChannel};
use insloop_core::nav::{nav_error, NavState};

fn rz(a: f64) -> M3 {
    dcm_from_rotvec(&V3::new(0.0, 0.0, a))
}

#[test]
fn val_coning_drift_is_corrected() {
    let earth = Earth::krasovsky();
    let lat = 55f64.to_radians();
    let c0 = c_nb_from_euler(&Euler::from_deg(30.0, 0.0, 0.0));
    let (beta, omega) = (1f64.to_radians(), 2.0 * std::f64::consts::PI * 2.0);
    let rx = dcm_from_rotvec(&V3::new(beta, 0.0, 0.0));
    let c_rel = |t: f64| rz(omega * t) * rx * rz(-omega * t);
    let w_ie_n = earth.omega_ie_n(lat);
    let g_n = V3::new(0.0, 0.0, earth.gravity(lat, 0.0));
    // Ideal IMU at t: ω_ib^b = ω_nb^b + C_bn ω_ie^n; f_b = C_bn (0, 0, g).
    let imu = |t: f64| {
        let c_bn = (c0 * c_rel(t)).transpose();
        let (s, c) = (omega * t).sin_cos();
        let w_nb = omega * V3::new(-beta.sin() * s, beta.sin() * c, beta.cos() - 1.0);
        (w_nb + c_bn * w_ie_n, c_bn * g_n)
    };
    // Exact increments by 8-point Gauss–Legendre quadrature on each interval
    // (the integrands are smooth: quadrature error ~1e-20).
    let x = [
        -0.960_289_856_497_536_2,
        -0.796_666_477_413_626_7,
        -0.525_532_409_916_329,
        -0.183_434_642_495_649_8,
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_2,
    ];
    let w = [
        0.101_228_536_290_376_3,
        0.222_381_034_453_374_5,
        0.313_706_645_877_887_3,
        0.362_683_783_378_362,
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let dt = 0.01;
    // C_rel(0) = Rx(β): the cone starts tilted.
    let truth = NavState {
        lat,
        lon: 0.6,
        alt_m: 0.0,
        v_n: V3::zeros(),
        c_nb: c0 * c_rel(0.0),
    };
    let mut ins = Ins::new(earth, truth, Algorithm::Increments, VerticalChannel::Fixed);
    let n = 6000; // 60 s, 120 whole cone cycles
    for k in 0..n {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let (mid, half) = (0.5 * (t0 + t1), 0.5 * dt);
        let (mut dth, mut dv) = (V3::zeros(), V3::zeros());
        for j in 0..8 {
            let (a, b) = imu(mid + half * x[j]);
            dth += half * w[j] * a;
            dv += half * w[j] * b;
        }
        ins.step_increments(&dth, &dv, dt);
    }
    // After whole cycles the truth is back where it started.
    let e = nav_error(&earth, ins.state(), &truth);
    let att = e.heading.abs().max(e.pitch.abs()).max(e.roll.abs());
    eprintln!(
        "coning: attitude error after 60 s {att:.3e} rad, horizontal {:.3e} m",
        e.east_m.hypot(e.north_m)
    );
    // Uncorrected drift 3e-4 rad (module doc); the two-sample residual must
    // be below 1 % of it.
    let uncorrected = 0.5 * beta * beta * omega * (1.0 - (omega * dt).sin() / (omega * dt)) * 60.0;
    assert!((uncorrected - 3.0e-4).abs() < 0.2e-4, "{uncorrected}");
    assert!(
        att < 0.01 * uncorrected,
        "attitude error {att} rad vs uncorrected {uncorrected}"
    );
}
