//! Aerodynamic forces and moments in body axes (FRD).
//!
//! Reference: Beard & McLain, "Small Unmanned Aircraft", ch. 4:
//! - lift with the stall blend, eqs. 4.9–4.10:
//!   C_L(α) = (1 − σ) (C_L0 + C_Lα α) + σ · 2 sign(α) sin²α cos α,
//!   σ(α) = (1 + e^{−M(α−α0)} + e^{M(α+α0)}) / ((1 + e^{−M(α−α0)})(1 + e^{M(α+α0)}));
//! - drag polar, eq. 4.11: C_D(α) = C_Dp + (C_L0 + C_Lα α)²/(π e AR);
//! - stability → body axes, eq. 4.19: F_x = −D cos α + L sin α, F_z = −D sin α − L cos α;
//! - side force and moments, eqs. 4.14–4.16 with the non-dimensional rates
//!   b p/(2Va), c q/(2Va), b r/(2Va).
//!
//! The rates used are those relative to the air mass: ω_nb^b (the air rotates with
//! the Earth) minus the angular turbulence (p_g, q_g, r_g).

use super::airframe::Airframe;
use crate::attitude::V3;

/// Surface deflections (rad) and throttle (0..1). Signs as B&M: positive δe
/// trailing edge down (nose-down moment for C_mδe < 0).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Controls {
    pub elevator: f64,
    pub aileron: f64,
    pub rudder: f64,
    pub throttle: f64,
}

/// Air-relative flight condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirData {
    pub va: f64,
    pub alpha: f64,
    pub beta: f64,
    /// sin α, cos α from the velocity components (exact, no trigonometry).
    pub sin_alpha: f64,
    pub cos_alpha: f64,
}

impl AirData {
    /// From the air-relative velocity in body axes (B&M eq. 2.8).
    #[inline]
    pub fn from_body(v_air_b: &V3) -> Self {
        let va = v_air_b.norm();
        let alpha = v_air_b.z.atan2(v_air_b.x);
        let uw = v_air_b.x.hypot(v_air_b.z);
        let (sin_alpha, cos_alpha) = if uw > 0.0 {
            (v_air_b.z / uw, v_air_b.x / uw)
        } else {
            (0.0, 1.0)
        };
        let beta = if va > 1e-9 {
            (v_air_b.y / va).clamp(-1.0, 1.0).asin()
        } else {
            0.0
        };
        Self {
            va,
            alpha,
            beta,
            sin_alpha,
            cos_alpha,
        }
    }
}

/// Stall blending function σ(α), B&M eq. 4.10.
#[inline]
pub fn stall_sigma(alpha: f64, m: f64, alpha0: f64) -> f64 {
    stall_sigma_k(alpha, m, (m * alpha0).exp())
}

/// σ(α) with k0 = e^{Mα0} precomputed: e^{−M(α−α0)} = k0/E, e^{M(α+α0)} = k0·E,
/// E = e^{Mα} — one exponential per call.
#[inline]
fn stall_sigma_k(alpha: f64, m: f64, k0: f64) -> f64 {
    stall_sigma_e((m * alpha).exp(), k0)
}

/// σ from e = e^{Mα} and k0 = e^{Mα0}: eq. 4.10's numerator and
/// denominator multiplied by e (e1 = k0/e, e2 = k0 e),
/// σ = (e + k0 + k0 e²)/(e + k0 + k0 e² + k0² e) — one division, no
/// cancellation (all terms positive), so within a few ulp of eq. 4.10.
#[inline]
fn stall_sigma_e(e: f64, k0: f64) -> f64 {
    let n = e + k0 + k0 * (e * e);
    let d = n + k0 * k0 * e;
    if !d.is_finite() {
        return 1.0; // deep stall (e² or k0 beyond the range): fully flat-plate
    }
    n / d
}

/// Lift coefficient with the stall blend (B&M eq. 4.9).
#[inline]
pub fn lift_coefficient(af: &Airframe, alpha: f64) -> f64 {
    let (sa, ca) = alpha.sin_cos();
    let lo = &af.longitudinal;
    lift_coefficient_sc(
        af,
        alpha,
        sa,
        ca,
        (lo.stall_blend_m * lo.stall_alpha0_rad).exp(),
    )
}

/// Same, with sin α, cos α and e^{Mα0} supplied by the caller.
#[inline]
fn lift_coefficient_sc(af: &Airframe, alpha: f64, sa: f64, ca: f64, k0: f64) -> f64 {
    let e = (af.longitudinal.stall_blend_m * alpha).exp();
    lift_coefficient_e(af, alpha, sa, ca, e, k0)
}

/// C_L with e = e^{Mα} given (see [`Aerodynamics::forces_moments_held`]).
#[inline]
fn lift_coefficient_e(af: &Airframe, alpha: f64, sa: f64, ca: f64, e: f64, k0: f64) -> f64 {
    let lo = &af.longitudinal;
    let s = stall_sigma_e(e, k0);
    // (1 − σ) C_lin + σ C_fp as C_lin + σ (C_fp − C_lin), the flat plate's
    // 2 sign(α) sin²α cos α with sign(α) as copysign (signum's bits for
    // every α but NaN, whose sin is NaN too): two products fewer.
    let c_lin = lo.c_l_0 + lo.c_l_alpha * alpha;
    let c_fp = 2f64.copysign(alpha) * (sa * sa) * ca;
    c_lin + s * (c_fp - c_lin)
}

/// Drag polar (B&M eq. 4.11).
#[inline]
pub fn drag_coefficient(af: &Airframe, alpha: f64) -> f64 {
    let lo = &af.longitudinal;
    let g = &af.geometry;
    let ar = g.wingspan_m * g.wingspan_m / g.wing_area_m2;
    let cl = lo.c_l_0 + lo.c_l_alpha * alpha;
    lo.c_d_p + cl * cl / (std::f64::consts::PI * g.oswald * ar)
}

/// The aerodynamic model of one airframe, with its derived constants.
#[derive(Clone, Debug, PartialEq)]
pub struct Aerodynamics {
    /// Read-only after construction: the derived constants (spans, chords,
    /// rate and moment derivatives folded together) are formed from it once
    /// in [`Aerodynamics::new`]; build a new model for another airframe.
    pub airframe: Airframe,
    derived: Derived,
}

/// The model's constants derived from the airframe once.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    /// e^{M α0} of the stall blend.
    k0: f64,
    /// 1/(π e AR) of the drag polar.
    k_ind: f64,
    /// The rate derivatives times the half span or chord of their
    /// non-dimensional rate (b p/(2Va) = (b/2)·p/Va …), and the moment
    /// derivatives times the span or chord of their moment (L = q̄S b C_ℓ …):
    /// each term is then one product with p/Va, β, … (B&M eqs. 4.12–4.16).
    l_q: f64,
    d_q: f64,
    y_p: f64,
    y_r: f64,
    ell_beta: f64,
    ell_p: f64,
    ell_r: f64,
    m_alpha: f64,
    m_q: f64,
    n_beta: f64,
    n_p: f64,
    n_r: f64,
}

impl Derived {
    fn new(af: &Airframe) -> Self {
        let lo = &af.longitudinal;
        let la = &af.lateral;
        let (b, c) = (af.geometry.wingspan_m, af.geometry.chord_m);
        let (hb, hc) = (0.5 * b, 0.5 * c);
        Self {
            k0: (lo.stall_blend_m * lo.stall_alpha0_rad).exp(),
            k_ind: induced_drag_factor(af),
            l_q: lo.c_l_q * hc,
            d_q: lo.c_d_q * hc,
            y_p: la.c_y_p * hb,
            y_r: la.c_y_r * hb,
            ell_beta: la.c_ell_beta * b,
            ell_p: la.c_ell_p * hb * b,
            ell_r: la.c_ell_r * hb * b,
            m_alpha: lo.c_m_alpha * c,
            m_q: lo.c_m_q * hc * c,
            n_beta: la.c_n_beta * b,
            n_p: la.c_n_p * hb * b,
            n_r: la.c_n_r * hb * b,
        }
    }
}

impl Aerodynamics {
    pub fn new(airframe: Airframe) -> Self {
        let derived = Derived::new(&airframe);
        Self { airframe, derived }
    }

    /// Aerodynamic force (N) and moment (N·m) in body axes.
    #[inline]
    pub fn forces_moments(&self, rho: f64, air: &AirData, rates_b: &V3, u: &Controls) -> (V3, V3) {
        let e = (self.airframe.longitudinal.stall_blend_m * air.alpha).exp();
        self.forces_moments_held(&self.held(rho, u), air, e, rates_b)
    }

    /// The terms fixed while the density `rho` and the controls `u` are held.
    #[inline]
    pub fn held(&self, rho: f64, u: &Controls) -> AeroHeld {
        AeroHeld::new(&self.airframe, rho, u)
    }

    /// [`Aerodynamics::forces_moments`] with the held terms and the stall
    /// blend's e^{Mα} (M = `stall_blend_m`) given, for a caller that has them.
    #[inline(always)]
    pub fn forces_moments_held(
        &self,
        held: &AeroHeld,
        air: &AirData,
        e_m_alpha: f64,
        rates_b: &V3,
    ) -> (V3, V3) {
        forces_moments_k(&self.airframe, &self.derived, e_m_alpha, held, air, rates_b)
    }

    /// The stall blend's steepness M, 1/rad.
    #[inline]
    pub fn blend_m(&self) -> f64 {
        self.airframe.longitudinal.stall_blend_m
    }
}

/// Aerodynamic force (N) and moment (N·m) in body axes.
#[inline]
pub fn forces_moments(
    af: &Airframe,
    rho: f64,
    air: &AirData,
    rates_b: &V3,
    u: &Controls,
) -> (V3, V3) {
    let e = (af.longitudinal.stall_blend_m * air.alpha).exp();
    let held = AeroHeld::new(af, rho, u);
    forces_moments_k(af, &Derived::new(af), e, &held, air, rates_b)
}

/// The terms of the model that stay fixed while the density and the controls
/// are held (over one step of the flight): ½ρS, and of each coefficient
/// (B&M eqs. 4.12–4.16) its constant and control parts, summed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroHeld {
    /// ½ρS: q̄S = half_rho_s·Va².
    half_rho_s: f64,
    /// C_Lδe δe.
    c_l: f64,
    /// C_Dp + C_Dδe δe.
    c_d: f64,
    /// C_Y0 + C_Yδa δa + C_Yδr δr.
    c_y: f64,
    /// b (C_ℓ0 + C_ℓδa δa + C_ℓδr δr).
    c_ell: f64,
    /// c (C_m0 + C_mδe δe).
    c_m: f64,
    /// b (C_n0 + C_nδa δa + C_nδr δr).
    c_n: f64,
}

impl AeroHeld {
    #[inline]
    pub fn new(af: &Airframe, rho: f64, u: &Controls) -> Self {
        let lo = &af.longitudinal;
        let la = &af.lateral;
        let (b, c) = (af.geometry.wingspan_m, af.geometry.chord_m);
        Self {
            half_rho_s: 0.5 * rho * af.geometry.wing_area_m2,
            c_l: lo.c_l_delta_e * u.elevator,
            c_d: lo.c_d_p + lo.c_d_delta_e * u.elevator,
            c_y: la.c_y_0 + la.c_y_delta_a * u.aileron + la.c_y_delta_r * u.rudder,
            c_ell: (la.c_ell_0 + la.c_ell_delta_a * u.aileron + la.c_ell_delta_r * u.rudder) * b,
            c_m: (lo.c_m_0 + lo.c_m_delta_e * u.elevator) * c,
            c_n: (la.c_n_0 + la.c_n_delta_a * u.aileron + la.c_n_delta_r * u.rudder) * b,
        }
    }
}

/// 1/(π e AR), AR = b²/S (B&M eq. 4.11).
fn induced_drag_factor(af: &Airframe) -> f64 {
    let g = &af.geometry;
    let ar = g.wingspan_m * g.wingspan_m / g.wing_area_m2;
    1.0 / (std::f64::consts::PI * g.oswald * ar)
}

// Inlined into the RK4 stage: a call would pass its arguments through
// memory four times a step.
#[inline(always)]
fn forces_moments_k(
    af: &Airframe,
    d: &Derived,
    e_m_alpha: f64,
    held: &AeroHeld,
    air: &AirData,
    rates_b: &V3,
) -> (V3, V3) {
    let va = air.va.max(0.1); // the non-dimensional rates need Va > 0
    let qbar_s = held.half_rho_s * air.va * air.va;
    let lo = &af.longitudinal;
    let la = &af.lateral;
    // One division for the three rates over Va (the half span and chord
    // of b p/(2Va) … are in the derivatives, `Derived`).
    let inv_va = 1.0 / va;
    let (p, q, r) = (rates_b.x * inv_va, rates_b.y * inv_va, rates_b.z * inv_va);
    let alpha = air.alpha;
    let beta = air.beta;
    let (sa, ca) = (air.sin_alpha, air.cos_alpha);
    // The control and constant parts of each coefficient come from `held`
    // (those of the moments times b or c, like the derivatives in `d`).
    let lift =
        qbar_s * (lift_coefficient_e(af, alpha, sa, ca, e_m_alpha, d.k0) + d.l_q * q + held.c_l);
    // The drag polar (`drag_coefficient`) with 1/(π e AR) precomputed.
    let cl_lin = lo.c_l_0 + lo.c_l_alpha * alpha;
    let drag = qbar_s * (held.c_d + cl_lin * cl_lin * d.k_ind + d.d_q * q);
    let fx = -drag * ca + lift * sa;
    let fz = -drag * sa - lift * ca;
    let fy = qbar_s * (held.c_y + la.c_y_beta * beta + d.y_p * p + d.y_r * r);
    let l = qbar_s * (held.c_ell + d.ell_beta * beta + d.ell_p * p + d.ell_r * r);
    let m = qbar_s * (held.c_m + d.m_alpha * alpha + d.m_q * q);
    let n = qbar_s * (held.c_n + d.n_beta * beta + d.n_p * p + d.n_r * r);
    (V3::new(fx, fy, fz), V3::new(l, m, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_limits() {
        // σ → 0 well inside the linear range, → 1 far beyond α0 (B&M fig. 4.7).
        assert!(stall_sigma(0.05, 50.0, 0.47) < 1e-9);
        assert!((stall_sigma(1.0, 50.0, 0.47) - 1.0).abs() < 1e-9);
        assert!((stall_sigma(-1.0, 50.0, 0.47) - 1.0).abs() < 1e-9);
        assert!((stall_sigma(0.47, 50.0, 0.47) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn one_exp_blend_equals_eq_4_10() {
        for i in -100..=100 {
            let a = f64::from(i) * 0.01;
            let (m, a0) = (50.0, 0.47);
            let e1 = (-m * (a - a0)).exp();
            let e2 = (m * (a + a0)).exp();
            let direct = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2));
            assert!((stall_sigma(a, m, a0) - direct).abs() <= 1e-12 * direct.max(1e-300) + 1e-300);
        }
    }

    #[test]
    fn one_division_blend_is_eq_4_10_to_a_few_ulp() {
        // σ from e^{Mα} (one division) against B&M eq. 4.10 written out, on
        // either side of the stall and through it (M = 50, α0 = 0.4712, the
        // Aerosonde's): relative difference against the rounding budget.
        let (m, a0) = (50.0f64, 0.4712f64);
        let k0 = (m * a0).exp();
        let mut worst = 0f64;
        for i in -20_000..=20_000 {
            let a = f64::from(i) * 1e-4;
            let e1 = (-m * (a - a0)).exp();
            let e2 = (m * (a + a0)).exp();
            let direct = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2));
            let s = stall_sigma_e((m * a).exp(), k0);
            // The reference's exponentials have arguments x of up to ~75,
            // whose rounding alone moves e^x by |x| ε/2 relative: the bound
            // is that budget plus a few ε for the arithmetic of each form.
            let budget = (4.0 + (m * (a - a0)).abs() + (m * (a + a0)).abs()) * f64::EPSILON;
            worst = worst.max(((s - direct) / direct).abs() / budget);
        }
        assert!(worst <= 1.0, "{worst} of the rounding budget");
        assert_eq!(stall_sigma_e(0.0, k0), 1.0);
        assert_eq!(stall_sigma_e(f64::INFINITY, k0), 1.0);
        assert_eq!(stall_sigma_e(1e200, k0), 1.0);
    }

    #[test]
    fn held_control_terms_give_the_textbook_forces_and_moments() {
        // B&M eqs. 4.9–4.19 summed in the book's order, every term per call.
        let af = Airframe::aerosonde();
        let (g, lo, la) = (&af.geometry, &af.longitudinal, &af.lateral);
        let aero = Aerodynamics::new(af.clone());
        let mut worst = 0f64;
        for k in 0..200 {
            let x = f64::from(k);
            let v = V3::new(
                24.0 + (0.3 * x).sin(),
                2.0 * (0.7 * x).cos(),
                1.5 * (0.2 * x).sin(),
            );
            let air = AirData::from_body(&v);
            let rates = V3::new(
                0.3 * (0.5 * x).sin(),
                0.2 * (0.9 * x).cos(),
                0.1 * (1.3 * x).sin(),
            );
            let u = Controls {
                elevator: -0.1 + 0.001 * x,
                aileron: 0.05 * (0.4 * x).sin(),
                rudder: 0.03 * (0.6 * x).cos(),
                throttle: 0.6,
            };
            let rho = 1.0 + 0.001 * x;
            let (f, m) = aero.forces_moments(rho, &air, &rates, &u);
            let (va, a, b) = (air.va, air.alpha, air.beta);
            let q_s = 0.5 * rho * va * va * g.wing_area_m2;
            let (pn, qn, rn) = (
                g.wingspan_m * rates.x / (2.0 * va),
                g.chord_m * rates.y / (2.0 * va),
                g.wingspan_m * rates.z / (2.0 * va),
            );
            let cl = lift_coefficient(&af, a) + lo.c_l_q * qn + lo.c_l_delta_e * u.elevator;
            let cd = drag_coefficient(&af, a) + lo.c_d_q * qn + lo.c_d_delta_e * u.elevator;
            let (lift, drag) = (q_s * cl, q_s * cd);
            // B&M eqs. 4.14–4.16: C_0 + C_β β + C_p p̄ + C_r r̄ + C_δa δa + C_δr δr.
            let lateral = |[c0, cb, cp, cr, cda, cdr]: [f64; 6]| {
                c0 + cb * b + cp * pn + cr * rn + cda * u.aileron + cdr * u.rudder
            };
            let want_f = V3::new(
                -drag * a.cos() + lift * a.sin(),
                q_s * lateral([
                    la.c_y_0,
                    la.c_y_beta,
                    la.c_y_p,
                    la.c_y_r,
                    la.c_y_delta_a,
                    la.c_y_delta_r,
                ]),
                -drag * a.sin() - lift * a.cos(),
            );
            let want_m = V3::new(
                q_s * g.wingspan_m
                    * lateral([
                        la.c_ell_0,
                        la.c_ell_beta,
                        la.c_ell_p,
                        la.c_ell_r,
                        la.c_ell_delta_a,
                        la.c_ell_delta_r,
                    ]),
                q_s * g.chord_m
                    * (lo.c_m_0 + lo.c_m_alpha * a + lo.c_m_q * qn + lo.c_m_delta_e * u.elevator),
                q_s * g.wingspan_m
                    * lateral([
                        la.c_n_0,
                        la.c_n_beta,
                        la.c_n_p,
                        la.c_n_r,
                        la.c_n_delta_a,
                        la.c_n_delta_r,
                    ]),
            );
            // Relative to the force/moment scale (a component can pass zero).
            worst = worst
                .max((f - want_f).norm() / want_f.norm())
                .max((m - want_m).norm() / want_m.norm());
        }
        assert!(worst < 1e-12, "{worst:e}");
    }

    /// C_L (the one-division σ and C_lin + σ(C_fp − C_lin)) against B&M
    /// eqs. 4.9 and 4.10 written out as printed, α through the stall
    /// (α0 = 0.47 rad) on both sides, where σ goes from 0 to 1.
    #[test]
    fn lift_coefficient_is_eqs_4_9_and_4_10_through_the_stall() {
        let af = Airframe::aerosonde();
        let lo = &af.longitudinal;
        let (m, a0) = (lo.stall_blend_m, lo.stall_alpha0_rad);
        let (mut worst, mut blended) = (0f64, 0);
        for k in -700..=700 {
            let a = f64::from(k) * 1e-3;
            let (e1, e2) = ((-m * (a - a0)).exp(), (m * (a + a0)).exp());
            let sigma = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2));
            let want = (1.0 - sigma) * (lo.c_l_0 + lo.c_l_alpha * a)
                + sigma * 2.0 * a.signum() * a.sin().powi(2) * a.cos();
            if sigma > 1e-3 && sigma < 1.0 - 1e-3 {
                blended += 1;
            }
            worst = worst.max((lift_coefficient(&af, a) - want).abs());
        }
        // Rounding only; the blend region itself is exercised.
        assert!(blended > 50, "{blended}");
        assert!(worst < 1e-12, "{worst:e}");
    }

    #[test]
    fn flat_plate_beyond_stall() {
        let af = Airframe::aerosonde();
        let a: f64 = 1.0;
        let cl = lift_coefficient(&af, a);
        assert!((cl - 2.0 * a.sin().powi(2) * a.cos()).abs() < 1e-8);
    }
}
