//! Measurement matrices H of the error state: z = (value predicted from the
//! INS) − (measured value) = H δx + noise, δx as in the parent module.
//!
//! Derivations (first order in δx; Groves 2nd ed. §14.3.1 for the GNSS lever
//! arm, converted to φ = −δψ and ENU):
//! - GNSS position of an antenna at lever arm l (body FRD, IMU → antenna):
//!   r̂_a = r̂ + Ĉ l, Ĉ = (I − [φ×])C → δr_a = δr + (C l) × φ.
//! - GNSS velocity: v_a = v + C(ω_ib^b × l) − ω_in^n × (C l), so
//!   δv_a = δv + [(C(ω_ib^b × l))×] φ − [ω_in^n×][(C l)×] φ − C [l×] δω_ib^b,
//!   δω_ib^b = b_g + diag(ω_ib^b) s_g + Σ m_g,k (δω_in is second order here).
//! - Barometric height: ĥ − h_baro → δr_U.
//! - Heading ψ = atan2(x_E, x_N) of the body x axis x = C e_1 (magnetometer
//!   heading after declination): δx = x × φ, so
//!   δψ = [−x_E x_U φ_E − x_N x_U φ_N + (x_E² + x_N²) φ_U]/(x_E² + x_N²);
//!   level flight: δψ = φ_U.
//! - Magnetic heading from the field vector (tilt-compensated with the
//!   filter's own attitude): the body reading levelled with the estimate,
//!   m^n = Ĉ b^b = (I − [φ×]) B^n = B^n + [B^n×] φ, and its azimuth
//!   α = atan2(m_E, m_N) compared with the WMM declination D =
//!   atan2(B_E, B_N): z = α − D, dz = (m_N dm_E − m_E dm_N)/H² = gᵀ dm with
//!   g = (B_N, −B_E, 0)/H², H² = B_E² + B_N², so H_φ = gᵀ [B^n×]
//!   (level flight and a horizontal field: H_φ = (0, 0, 1), the heading).

use super::{ErrorModel, ATT, BG, POS, VEL};
use crate::attitude::{skew, V3};
use crate::earth::Earth;
use crate::nav::NavState;
use nalgebra::DMatrix;

impl ErrorModel {
    /// H (3 × n) of a GNSS position fix (ENU metres) at lever arm `lever_b`.
    pub fn h_gnss_position(&self, nav: &NavState, lever_b: &V3) -> DMatrix<f64> {
        let mut h = DMatrix::zeros(3, self.dim());
        h.fixed_view_mut::<3, 3>(0, POS)
            .copy_from(&nalgebra::Matrix3::identity());
        h.fixed_view_mut::<3, 3>(0, ATT)
            .copy_from(&skew(&(nav.c_nb * lever_b)));
        h
    }

    /// H (3 × n) of a GNSS velocity (ENU m/s) at lever arm `lever_b`, body
    /// rate `omega_ib_b`.
    pub fn h_gnss_velocity(
        &self,
        earth: &Earth,
        nav: &NavState,
        omega_ib_b: &V3,
        lever_b: &V3,
    ) -> DMatrix<f64> {
        let c = nav.c_nb;
        let w_in = earth.omega_ie_n(nav.lat) + earth.transport_rate(nav.lat, nav.alt_m, &nav.v_n);
        let cl = c * lever_b;
        let mut h = DMatrix::zeros(3, self.dim());
        h.fixed_view_mut::<3, 3>(0, VEL)
            .copy_from(&nalgebra::Matrix3::identity());
        h.fixed_view_mut::<3, 3>(0, ATT)
            .copy_from(&(skew(&(c * omega_ib_b.cross(lever_b))) - skew(&w_in) * skew(&cl)));
        let d_gyro = -c * skew(lever_b);
        h.fixed_view_mut::<3, 3>(0, BG).copy_from(&d_gyro);
        if let Some(sg) = self.sg() {
            h.fixed_view_mut::<3, 3>(0, sg)
                .copy_from(&(d_gyro * nalgebra::Matrix3::from_diagonal(omega_ib_b)));
        }
        for k in 0..self.gyro.markov.len() {
            h.fixed_view_mut::<3, 3>(0, self.gyro_markov(k))
                .copy_from(&d_gyro);
        }
        h
    }

    /// H (1 × n) of a barometric height (m).
    pub fn h_baro_height(&self) -> DMatrix<f64> {
        let mut h = DMatrix::zeros(1, self.dim());
        h[(0, POS + 2)] = 1.0;
        h
    }

    /// H (1 × n) of the magnetic azimuth of the levelled field reading
    /// (rad) for the Earth field `b_n_nt` (ENU, nT), and the gradient g
    /// (ENU, 1/nT) that maps a levelled field error into that azimuth.
    pub fn h_mag_heading(&self, b_n_nt: &V3) -> (DMatrix<f64>, V3) {
        let h2 = b_n_nt.x * b_n_nt.x + b_n_nt.y * b_n_nt.y;
        let g = V3::new(b_n_nt.y / h2, -b_n_nt.x / h2, 0.0);
        let row = g.transpose() * skew(b_n_nt);
        let mut h = DMatrix::zeros(1, self.dim());
        for a in 0..3 {
            h[(0, ATT + a)] = row[a];
        }
        (h, g)
    }

    /// H (1 × n) of a heading measurement (rad, clockwise from north).
    pub fn h_heading(&self, nav: &NavState) -> DMatrix<f64> {
        let x = nav.c_nb.column(0);
        let (xe, xn, xu) = (x[0], x[1], x[2]);
        let hz2 = xe * xe + xn * xn;
        let mut h = DMatrix::zeros(1, self.dim());
        h[(0, ATT)] = -xe * xu / hz2;
        h[(0, ATT + 1)] = -xn * xu / hz2;
        h[(0, ATT + 2)] = 1.0;
        h
    }
}
