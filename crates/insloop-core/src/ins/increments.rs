//! Δθ/Δv mechanisation with coning, sculling and rotation corrections.
//!
//! Per interval k (Savage, *Strapdown Analytics* 2nd ed.; Groves 2nd ed. §5.5):
//! - attitude: rotation vector α = Δθ_k + (1/12) Δθ_{k−1} × Δθ_k (two-sample
//!   coning, Savage eq. 7.1.1.1-11 with the previous-interval form);
//!   C_nb(k) = exp(−[ζ×]) · C_nb(k−1) · exp([α×]), ζ = ω_in^n(t_mid)·Δt.
//! - velocity: Δv_sf^b = Δv_k + ½ α × Δv_k + (1/12)(Δθ_{k−1} × Δv_k + Δv_{k−1} × Δθ_k)
//!   (rotation + sculling, Savage eq. 7.2.2.2-22); Δv_sf^n = (I − ½[ζ×]) C_nb(k−1) Δv_sf^b;
//!   v_k = v_{k−1} + Δv_sf^n + (g_n − (2ω_ie^n + ω_en^n) × v)|_mid · Δt.
//! - position: trapezoidal velocity with radii at the mid-interval latitude.
//!
//! Mid-interval Earth/transport rates, gravity and Coriolis use the state
//! extrapolated from the two previous epochs (x_mid = 1.5 x_{k−1} − 0.5 x_{k−2}),
//! which is second-order accurate and costs one evaluation per step.

use super::{lat_sin_cos, NavState};
use crate::attitude::{dcm_from_rotvec, dcm_from_small_rotvec, M3, SMALL_ROTVEC_MAX2, V3};
use crate::earth::Earth;
use crate::near::SinCosAnchor;
use wide::f64x2;

#[derive(Clone, Copy, Debug)]
pub struct IncrementMemory {
    dtheta_prev: V3,
    dv_prev: V3,
    lat_prev: f64,
    alt_prev: f64,
    v_prev: V3,
    /// sin, cos of the last mid-interval latitude.
    trig: SinCosAnchor,
}

impl IncrementMemory {
    pub fn new(init: &NavState) -> Self {
        Self {
            dtheta_prev: V3::zeros(),
            dv_prev: V3::zeros(),
            lat_prev: init.lat,
            alt_prev: init.alt_m,
            v_prev: init.v_n,
            trig: SinCosAnchor::default(),
        }
    }
}

/// `m`: the memory of the previous interval, and whether sin φ, cos φ are
/// computed by libm at each step instead of from the anchor ([`lat_sin_cos`]).
#[inline]
pub fn step(
    earth: &Earth,
    s: &mut NavState,
    m: (&mut IncrementMemory, bool),
    dtheta: &V3,
    dv: &V3,
    dt: f64,
) {
    let (m, exact_trig) = m;
    let (lat0, alt0, v0) = (s.lat, s.alt_m, s.v_n);

    // Mid-interval state by linear extrapolation from the last two epochs.
    let lat_m = 1.5 * lat0 - 0.5 * m.lat_prev;
    let alt_m = 1.5 * alt0 - 0.5 * m.alt_prev;
    let v_m = 1.5 * v0 - 0.5 * m.v_prev;
    let (sl, cl) = lat_sin_cos(&mut m.trig, lat_m, exact_trig);
    let r = earth.rates_sin_cos(sl, cl, alt_m, &v_m);
    let (rho1, rho2, w_ie, w_en) = (r.rho1, r.rho2, r.w_ie, r.w_en);
    let zeta = (w_ie + w_en) * dt;
    let g = earth.gravity_sin(sl, alt_m);

    // Body-frame corrections.
    let alpha = dtheta + m.dtheta_prev.cross(dtheta) / 12.0;
    let dv_sf_b =
        dv + 0.5 * alpha.cross(dv) + (m.dtheta_prev.cross(dv) + m.dv_prev.cross(dtheta)) / 12.0;

    // Velocity.
    let dv_sf_n = rotate_half_zeta(&zeta, &(s.c_nb * dv_sf_b));
    let dv_cor = (V3::new(0.0, 0.0, -g) - (2.0 * w_ie + w_en).cross(&v_m)) * dt;
    let v1 = v0 + dv_sf_n + dv_cor;

    // Position: trapezoidal velocity; radii at the extrapolated mid-interval
    // latitude (its O(Δt²) error moves ρ by e²·O(Δt²): far below rounding of φ).
    let v_avg = 0.5 * (v0 + v1);
    let alt1 = alt0 + v_avg.z * dt;
    let h_mid = 0.5 * (alt0 + alt1);
    let lat1 = lat0 + v_avg.y * dt / (rho1 + h_mid);
    let lon1 = s.lon + v_avg.x * dt / ((rho2 + h_mid) * cl);

    // Attitude.
    rotate_attitude(&mut s.c_nb, &zeta, &alpha);
    s.v_n = v1;
    s.lat = lat1;
    s.lon = lon1;
    s.alt_m = alt1;

    m.dtheta_prev = *dtheta;
    m.dv_prev = *dv;
    m.lat_prev = lat0;
    m.alt_prev = alt0;
    m.v_prev = v0;
}

/// C_nb ← exp(−[ζ×]) C_nb exp([α×]). Out of line: the step around it then
/// keeps fewer values live at once (fewer register spills). The two
/// products on columns held as two-lane vectors (`Cols`, rows 0–1 in one
/// lane pair): nalgebra's
/// generic product compiled to about twice the instructions (shuffles and
/// copies). Each entry is nalgebra's sum in its order, so the same bits as
/// `a * c_nb * b` (`rotate_attitude_is_the_matrix_expression`).
#[inline(never)]
fn rotate_attitude(c_nb: &mut M3, zeta: &V3, alpha: &V3) {
    // ζ is ~1e-6 rad a step: its rotation without the third-order terms
    // (≤ 1e-3 ulp, `dcm_from_small_rotvec`).
    let m_zeta = -zeta;
    let a = if m_zeta.norm_squared() <= SMALL_ROTVEC_MAX2 {
        Cols::of(&dcm_from_small_rotvec(&m_zeta))
    } else {
        Cols::of(&dcm_from_rotvec(&m_zeta))
    };
    let b = dcm_from_rotvec(alpha);
    *c_nb = a.mul(c_nb).mul(&b).matrix();
}

/// A 3×3 matrix by columns, rows 0–1 of each column in one two-lane vector
/// and row 2 alone (nalgebra's column-major storage, loaded as it lies).
#[derive(Clone, Copy)]
struct Cols {
    top: [f64x2; 3],
    bottom: [f64; 3],
}

impl Cols {
    #[inline(always)]
    fn of(m: &M3) -> Self {
        let s = m.as_slice();
        Self {
            top: [
                f64x2::new([s[0], s[1]]),
                f64x2::new([s[3], s[4]]),
                f64x2::new([s[6], s[7]]),
            ],
            bottom: [s[2], s[5], s[8]],
        }
    }

    #[inline(always)]
    fn matrix(&self) -> M3 {
        let [t0, t1, t2] = self.top.map(f64x2::to_array);
        let b = self.bottom;
        M3::new(t0[0], t1[0], t2[0], t0[1], t1[1], t2[1], b[0], b[1], b[2])
    }

    /// self · m: column j is Σ_k (column k of self)·m_kj, every entry
    /// nalgebra's sum (x_i0 m_0j + x_i1 m_1j) + x_i2 m_2j — the lanes are
    /// the scalar products and sums, so the same bits as `self * m`.
    #[inline(always)]
    fn mul(&self, m: &M3) -> Self {
        let mut top = [f64x2::ZERO; 3];
        let mut bottom = [0.0; 3];
        for j in 0..3 {
            let (m0, m1, m2) = (m[(0, j)], m[(1, j)], m[(2, j)]);
            top[j] = (self.top[0] * f64x2::splat(m0) + self.top[1] * f64x2::splat(m1))
                + self.top[2] * f64x2::splat(m2);
            bottom[j] = (self.bottom[0] * m0 + self.bottom[1] * m1) + self.bottom[2] * m2;
        }
        Self { top, bottom }
    }
}

/// (I − ½[ζ×]) u written out: the unit diagonal and the ±½ζ entries without
/// forming the matrix; the products and sums are the matrix expression's
/// (nalgebra's column order: (m₀u₀ + m₁u₁) + m₂u₂), so the same bits
/// (`rotate_half_zeta_is_the_matrix_expression`).
#[inline]
fn rotate_half_zeta(zeta: &V3, u: &V3) -> V3 {
    let h = 0.5 * zeta;
    V3::new(
        (u.x + h.z * u.y) - h.y * u.z,
        (u.y - h.z * u.x) + h.x * u.z,
        (h.y * u.x - h.x * u.y) + u.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::skew;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn rotate_attitude_is_the_matrix_expression(
            e in proptest::array::uniform3(-3.2f64..3.2),
            d in proptest::array::uniform9(-1e-9f64..1e-9),
            z in proptest::array::uniform3(-1.0f64..1.0), zs in -12i32..-4,
            w in proptest::array::uniform3(-1.0f64..1.0), ws in -9i32..0,
        ) {
            // An attitude with some drift from orthonormality; ζ from 1e-12
            // to 1e-4 rad (both of its branches), α from 1e-9 to 0.5 rad
            // (both branches of `dcm_from_rotvec`).
            let c = crate::attitude::c_nb_from_euler(&crate::attitude::Euler::new(e[0], 0.5 * e[1], e[2]))
                + M3::from_row_slice(&d);
            let zeta = V3::from(z) * 10f64.powi(zs);
            let alpha = V3::from(w) * 10f64.powi(ws);
            let m = -zeta;
            let a = if m.norm_squared() <= SMALL_ROTVEC_MAX2 {
                dcm_from_small_rotvec(&m)
            } else {
                dcm_from_rotvec(&m)
            };
            let expr = a * c * dcm_from_rotvec(&alpha);
            let mut got = c;
            rotate_attitude(&mut got, &zeta, &alpha);
            for (g, x) in got.iter().zip(expr.iter()) {
                prop_assert_eq!(g.to_bits(), x.to_bits(), "{} vs {}", g, x);
            }
        }

        #[test]
        fn rotate_half_zeta_is_the_matrix_expression(
            z in proptest::array::uniform3(-1.0f64..1.0), scale in -12i32..-2,
            u in proptest::array::uniform3(-50.0f64..50.0)
        ) {
            // ζ from 1e-12 to 1e-3 rad (a step's navigation-frame rotation
            // is ~1e-6 rad), Δv of a step and beyond.
            let zeta = V3::from(z) * 10f64.powi(scale);
            let u = V3::from(u);
            let expr = (M3::identity() - 0.5 * skew(&zeta)) * u;
            let got = rotate_half_zeta(&zeta, &u);
            for (g, e) in got.iter().zip(expr.iter()) {
                prop_assert_eq!(g.to_bits(), e.to_bits(), "{} vs {}", g, e);
            }
        }
    }
}
