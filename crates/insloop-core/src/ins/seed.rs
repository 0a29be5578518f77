//! The seed's mechanisation (DESIGN.md §2) integrated by Heun's method.
//!
//! Inputs are rates sampled at the ends of the interval [t₀, t₁]. Heun's
//! method (explicit trapezoidal rule, Hairer–Nørsett–Wanner I §II.1) evaluates
//! the seed's right-hand side at the start with the t₀ samples and at the
//! Euler-predicted end with the t₁ samples: local error O(Δt³), global order 2.
//! The DCM is re-orthonormalised after each step by the caller.

use super::{lat_sin_cos, lat_sin_cos_peek, nav_rates, NavState};
use crate::attitude::V3;
use crate::earth::Earth;
use crate::near::SinCosAnchor;

/// `trig`: the anchor of sin φ, cos φ, and whether to call libm at every
/// evaluation instead ([`lat_sin_cos`]).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn step(
    earth: &Earth,
    s: &mut NavState,
    trig: (&mut SinCosAnchor, bool),
    w0: &V3,
    f0: &V3,
    w1: &V3,
    f1: &V3,
    dt: f64,
) {
    let (trig, exact) = trig;
    let k1 = nav_rates(earth, s, lat_sin_cos(trig, s.lat, exact), w0, f0);
    let pred = NavState {
        lat: s.lat + dt * k1.lat_dot,
        lon: s.lon + dt * k1.lon_dot,
        alt_m: s.alt_m + dt * k1.alt_dot,
        v_n: s.v_n + dt * k1.v_dot,
        c_nb: s.c_nb + dt * k1.c_dot,
    };
    // The predicted point is a step away from the start: near the anchor.
    let (sp, cp) = lat_sin_cos_peek(trig, pred.lat, exact);
    let k2 = nav_rates(earth, &pred, (sp, cp), w1, f1);
    let h = 0.5 * dt;
    s.lat += h * (k1.lat_dot + k2.lat_dot);
    s.lon += h * (k1.lon_dot + k2.lon_dot);
    s.alt_m += h * (k1.alt_dot + k2.alt_dot);
    s.v_n += h * (k1.v_dot + k2.v_dot);
    s.c_nb += h * (k1.c_dot + k2.c_dot);
}
