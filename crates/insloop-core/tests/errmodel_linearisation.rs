//! The linear error model against the nonlinear SINS: the real mechanisation
//! (`ins::Ins`, increments algorithm, free vertical channel) is started with a
//! small initial error and run with constant sensor biases over 20 minutes of
//! S-turns at 50 m/s; its error (SINS − truth, minus the closure error of an
//! unperturbed run) must match Φ-propagation of δx0 to 1 % while the errors
//! stay small (first-order theory: the neglected terms are of order |φ| ≈ 1e-3
//! and δr/R ≈ 1e-5 relative; measured 0.1 %, so 1 % has a 10× margin, and
//! dropping one Earth-rate Coriolis term from F already gives 4.7 %).

mod common;
use common::generate;
use insloop_core::earth::Earth;
use insloop_core::errmodel::{
    apply_nav_error, nav_error_state, transition, ErrorModel, ATT, BA, BG, POS, VEL,
};
use insloop_core::ins::{Algorithm, Ins, VerticalChannel};
use insloop_core::trajectory::IdealImuData;
use nalgebra::{DVector, SVector, Vector3};

const RATE_HZ: f64 = 100.0;
const DEG_H: f64 = std::f64::consts::PI / 180.0 / 3600.0;
const UG: f64 = 9.806_65e-6;

/// SINS errors (δr, δv, φ) every second, from initial error `dx0` and biases.
fn sins_errors(
    data: &IdealImuData,
    dx0: &SVector<f64, 9>,
    b_g: &Vector3<f64>,
    b_a: &Vector3<f64>,
) -> Vec<SVector<f64, 9>> {
    let earth = Earth::krasovsky();
    let init = apply_nav_error(&earth, &data.truth[0], dx0);
    let mut ins = Ins::new(
        earth,
        init,
        Algorithm::Increments,
        VerticalChannel::Inertial,
    );
    let per_s = RATE_HZ as usize;
    let mut out = vec![nav_error_state(&earth, ins.state(), &data.truth[0])];
    for k in 1..data.len() {
        let dth = data.dtheta_b[k] + b_g * data.dt;
        let dv = data.dv_b[k] + b_a * data.dt;
        ins.step_increments(&dth, &dv, data.dt);
        if k % per_s == 0 {
            out.push(nav_error_state(&earth, ins.state(), &data.truth[k]));
        }
    }
    out
}

fn block_norm(x: &SVector<f64, 9>, i: usize) -> f64 {
    x.fixed_rows::<3>(i).norm()
}

#[test]
fn phi_propagation_matches_the_nonlinear_sins() {
    let earth = Earth::krasovsky();
    let data = generate(&common::trajectories::s_turns_climbing(8, 30.0), RATE_HZ);
    let dx0 = SVector::<f64, 9>::from_column_slice(&[
        30.0, -20.0, 5.0, // m
        0.05, -0.03, 0.01, // m/s
        3e-4, -2e-4, 1e-3, // rad
    ]);
    let b_g = Vector3::new(0.02, -0.03, 0.05) * DEG_H;
    let b_a = Vector3::new(50.0, -80.0, 30.0) * UG;
    let zero9 = SVector::<f64, 9>::zeros();
    let closure = sins_errors(&data, &zero9, &Vector3::zeros(), &Vector3::zeros());
    let perturbed = sins_errors(&data, &dx0, &b_g, &b_a);

    let model = ErrorModel::default();
    let mut x = DVector::<f64>::zeros(model.dim());
    x.rows_mut(POS, 9).copy_from(&dx0);
    x.fixed_rows_mut::<3>(BG).copy_from(&b_g);
    x.fixed_rows_mut::<3>(BA).copy_from(&b_a);
    let per_s = RATE_HZ as usize;
    let mut worst = [0.0f64; 3];
    for s in 0..perturbed.len() - 1 {
        // F held over each second at the interval's midpoint.
        let m = s * per_s + per_s / 2;
        let f = model.system_matrix(&earth, &data.truth[m], &data.f_b[m], &data.omega_ib_b[m]);
        x = transition(&f, 1.0) * x;
        let lin = SVector::<f64, 9>::from_fn(|i, _| x[POS + i]);
        let nl = perturbed[s + 1] - closure[s + 1];
        if (s + 1) % 60 == 0 {
            for (j, i) in [POS, VEL, ATT].into_iter().enumerate() {
                let rel = block_norm(&(lin - nl), i) / block_norm(&nl, i);
                worst[j] = worst[j].max(rel);
            }
        }
    }
    let last = perturbed.len() - 1;
    let nl = perturbed[last] - closure[last];
    println!(
        "after {last} s: |δr| {:.1} m, |δv| {:.3} m/s, |φ| {:.2e} rad; worst relative \
         difference linear vs nonlinear: position {:.4}, velocity {:.4}, attitude {:.4}",
        block_norm(&nl, POS),
        block_norm(&nl, VEL),
        block_norm(&nl, ATT),
        worst[0],
        worst[1],
        worst[2]
    );
    // Errors grew well beyond the initial ones (the test is not trivially met).
    assert!(block_norm(&nl, POS) > 5.0 * block_norm(&dx0, POS), "{nl}");
    for (j, name) in ["position", "velocity", "attitude"].iter().enumerate() {
        assert!(
            worst[j] < 0.01,
            "{name}: relative difference {:.4}",
            worst[j]
        );
    }
}

#[test]
fn budget_along_the_trajectory_reproduces_the_sins_error_of_each_source() {
    // Covariance of a rank-one initial term P0 = δx0 δx0ᵀ propagates to
    // (Φ δx0)(Φ δx0)ᵀ: its σ per component is |δx_lin|, which the test above
    // ties to the nonlinear SINS. Here the budget's own stepping (F averaged
    // over 1-s sample pairs from `samples_of`) is held to the SINS directly,
    // with one term for the initial attitude error and one for the
    // accelerometer bias; the SINS is run once per term.
    let earth = Earth::krasovsky();
    let data = generate(&common::trajectories::s_turns_climbing(8, 30.0), RATE_HZ);
    let model = ErrorModel::default();
    let n = model.dim();
    let phi0 = Vector3::new(3e-4, -2e-4, 1e-3);
    let b_a = Vector3::new(50.0, -80.0, 30.0) * UG;
    let mut x_att = DVector::<f64>::zeros(n);
    x_att.fixed_rows_mut::<3>(ATT).copy_from(&phi0);
    let mut x_acc = DVector::<f64>::zeros(n);
    x_acc.fixed_rows_mut::<3>(BA).copy_from(&b_a);
    let mut budget = insloop_core::errmodel::Budget::new(
        model,
        vec![
            ("attitude".into(), &x_att * x_att.transpose()),
            ("accel_bias".into(), &x_acc * x_acc.transpose()),
        ],
    );
    let samples = insloop_core::errmodel::samples_of(&data, RATE_HZ as usize);
    budget.propagate(&earth, &samples, 1.0);

    let closure = sins_errors(
        &data,
        &SVector::zeros(),
        &Vector3::zeros(),
        &Vector3::zeros(),
    );
    let mut dx_att = SVector::<f64, 9>::zeros();
    dx_att.fixed_rows_mut::<3>(6).copy_from(&phi0);
    let e_att = sins_errors(&data, &dx_att, &Vector3::zeros(), &Vector3::zeros());
    let e_acc = sins_errors(&data, &SVector::zeros(), &Vector3::zeros(), &b_a);
    let last = e_att.len() - 1;
    for ((label, p), e) in budget.contributions().into_iter().zip([&e_att, &e_acc]) {
        let nl = e[last] - closure[last];
        for i in [POS, POS + 1, VEL, VEL + 1, ATT + 2] {
            let sigma = p[(i, i)].sqrt();
            let rel = (sigma - nl[i].abs()) / nl[i].abs();
            println!(
                "{label} state {i}: σ {sigma:.4e}, |SINS error| {:.4e}, rel {rel:.4}",
                nl[i].abs()
            );
            assert!(rel.abs() < 0.01, "{label} state {i}: {sigma} vs {}", nl[i]);
        }
    }
}
