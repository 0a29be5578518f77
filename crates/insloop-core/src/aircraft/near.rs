//! Transcendental functions near a reference point whose value is known.
//!
//! The four RK4 stages of one step evaluate sin/cos of the latitude, the angle
//! of attack α = atan2(w, u), the sideslip β = asin(v/V) and the stall blend's
//! e^{Mα} at arguments that differ from those of the first stage by a
//! fraction of a step's motion (latitude: ~1e-8 rad; α, β: ~1e-4 rad). The
//! first stage calls libm; the others add the difference by the angle-addition
//! identities, with the small-angle functions as truncated Taylor series whose
//! first omitted term is below 1e-17 of the kept ones (so each result is
//! within a few ulp of libm's). Outside the series' range every function falls
//! back to libm, so no input is ever approximated more coarsely.

/// Largest |d| (rad) for the sin/cos series: the omitted terms d⁹/9! and
/// d¹⁰/10! are < 1e-30 of d there.
const SIN_COS_MAX: f64 = 1e-3;
/// Largest |t| for the atan and asin series: the omitted term t¹¹/11 is
/// < 2e-18 of t there.
const ATAN_ASIN_MAX: f64 = 0.02;
/// Largest |y| for the exp series: the omitted term y¹¹/11! is < 3e-19
/// there (the stall blend's M = 50/rad makes y = M Δα ~ 0.05 in gusts).
const EXP_MAX: f64 = 0.1;

/// (sin x, cos x) from (sin x0, cos x0):
/// sin(x0 + d) = s0 + (c0 sin d − s0 (1 − cos d)),
/// cos(x0 + d) = c0 − (s0 sin d + c0 (1 − cos d)).
#[inline]
pub fn sin_cos_near(x: f64, x0: f64, s0: f64, c0: f64) -> (f64, f64) {
    let d = x - x0;
    if !(d.abs() <= SIN_COS_MAX) {
        return x.sin_cos();
    }
    let d2 = d * d;
    // sin d = d (1 − d²/6 (1 − d²/20 (1 − d²/42))),
    // 1 − cos d = d²/2 (1 − d²/12 (1 − d²/30 (1 − d²/56))).
    // (Constant reciprocals: multiplications, not divisions, in the step.)
    let sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
    let vd = d2
        * 0.5
        * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
    (s0 + (c0 * sd - s0 * vd), c0 - (s0 * sd + c0 * vd))
}

/// atan t for |t| ≤ ATAN_ASIN_MAX (Maclaurin series to t⁹).
#[inline]
fn atan_small(t: f64) -> f64 {
    let t2 = t * t;
    t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0 - t2 * (1.0 / 9.0)))))
}

/// asin s for |s| ≤ ATAN_ASIN_MAX (Maclaurin series to s⁹).
#[inline]
fn asin_small(s: f64) -> f64 {
    let s2 = s * s;
    s * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0 + s2 * 35.0 / 1152.0))))
}

/// atan2(z, x) from a0 = atan2(z0, x0): the angle between (x0, z0) and
/// (x, z) has tangent t = (z x0 − x z0)/(x x0 + z z0), so
/// atan2(z, x) = a0 + atan t while the two directions are within 90°.
#[inline]
pub fn atan2_near(z: f64, x: f64, z0: f64, x0: f64, a0: f64) -> f64 {
    let den = x * x0 + z * z0;
    let num = z * x0 - x * z0;
    if den > 0.0 && num.abs() <= ATAN_ASIN_MAX * den {
        let a = a0 + atan_small(num / den);
        // Across the ±π cut libm's range is kept.
        if a.abs() <= std::f64::consts::PI {
            return a;
        }
    }
    z.atan2(x)
}

/// atan2 of a slowly turning direction, called once per step (the
/// autopilot's roll and course, the guidance's path angle): libm when the
/// direction has turned by more than ~atan(0.02) from that of the last libm
/// call (the anchor), the series from the anchor otherwise. Every value is
/// the anchor's libm angle plus one series term, so no error builds up from
/// step to step.
#[derive(Clone, Copy, Debug, Default)]
pub struct Atan2Anchor {
    z0: f64,
    x0: f64,
    a0: f64,
}

impl Atan2Anchor {
    /// atan2(z, x).
    #[inline]
    pub fn atan2(&mut self, z: f64, x: f64) -> f64 {
        // The default anchor (0, 0) has no direction: libm on the first call.
        let den = x * self.x0 + z * self.z0;
        let num = z * self.x0 - x * self.z0;
        if den > 0.0 && num.abs() <= ATAN_ASIN_MAX * den {
            let a = self.a0 + atan_small(num / den);
            if a.abs() <= std::f64::consts::PI {
                return a;
            }
        }
        let a = z.atan2(x);
        *self = Self {
            z0: z,
            x0: x,
            a0: a,
        };
        a
    }

    /// atan y (= atan2(y, 1)).
    #[inline]
    pub fn atan(&mut self, y: f64) -> f64 {
        self.atan2(y, 1.0)
    }
}

/// asin(y/r) from b0 = asin(y0/r0), with h = √(r² − y²) ≥ 0 and h0 likewise
/// (the cosines times r): sin(b − b0) = (y h0 − h y0)/(r r0).
#[inline]
pub fn asin_ratio_near(y: f64, h: f64, r: f64, y0: f64, h0: f64, r0: f64, b0: f64) -> f64 {
    let s = (y * h0 - h * y0) / (r * r0);
    if s.abs() <= ATAN_ASIN_MAX {
        b0 + asin_small(s)
    } else {
        (y / r).clamp(-1.0, 1.0).asin()
    }
}

/// e^{x} from e0 = e^{x0}: e^{x0} · e^{x − x0}.
#[inline]
pub fn exp_near(x: f64, x0: f64, e0: f64) -> f64 {
    let y = x - x0;
    if !(y.abs() <= EXP_MAX) || !e0.is_finite() || e0 == 0.0 {
        return x.exp();
    }
    // e^y − 1 = y (1 + y/2 (1 + y/3 (… (1 + y/10)))).
    const INV: [f64; 9] = [
        1.0 / 2.0,
        1.0 / 3.0,
        1.0 / 4.0,
        1.0 / 5.0,
        1.0 / 6.0,
        1.0 / 7.0,
        1.0 / 8.0,
        1.0 / 9.0,
        1.0 / 10.0,
    ];
    let mut em1 = 1.0;
    for inv in INV.iter().rev() {
        em1 = 1.0 + y * inv * em1;
    }
    let em1 = y * em1;
    e0 + e0 * em1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / (f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE))).abs()
    }

    #[test]
    fn sin_cos_near_is_libm_to_a_few_ulp() {
        let mut worst = 0f64;
        for i in 0..2000 {
            let x0 = -1.5 + 3.0 * i as f64 / 2000.0;
            let (s0, c0) = x0.sin_cos();
            for d in [1e-9, -3e-8, 2e-6, -7e-5, 9e-4, -1e-3] {
                let x = x0 + d;
                let (s, c) = sin_cos_near(x, x0, s0, c0);
                // Absolute error against the larger of the two (sin and cos
                // share one rounding budget of the reference).
                worst = worst.max((s - x.sin()).abs().max((c - x.cos()).abs()) / f64::EPSILON);
            }
        }
        assert!(worst <= 2.0, "{worst} eps");
        // Far from the reference: libm itself.
        assert_eq!(
            sin_cos_near(1.0, 0.5, 0.5f64.sin(), 0.5f64.cos()),
            1f64.sin_cos()
        );
    }

    #[test]
    fn atan2_asin_exp_near_are_libm_to_a_few_ulp() {
        let (mut wa, mut wb, mut we) = (0f64, 0f64, 0f64);
        for i in 0..500 {
            let a0 = -0.6 + 1.2 * i as f64 / 500.0;
            let (x0, z0) = (25.0 * a0.cos(), 25.0 * a0.sin());
            let b0 = (0.3 * a0).asin();
            for d in [1e-7, -4e-5, 3e-3, -0.015] {
                // α: a nearby direction of a slightly different length.
                let (x, z) = (25.1 * (a0 + d).cos(), 25.1 * (a0 + d).sin());
                let a = atan2_near(z, x, z0, x0, z0.atan2(x0));
                wa = wa.max((a - z.atan2(x)).abs() / f64::EPSILON);
                // β = asin(y/r) with h = √(r² − y²).
                let (r0, y0) = (30.0, 30.0 * (0.3 * a0));
                let h0 = (r0 * r0 - y0 * y0).sqrt();
                let (r, y) = (30.2, 30.2 * (0.3 * a0 + d));
                let h = (r * r - y * y).sqrt();
                let b = asin_ratio_near(y, h, r, y0, h0, r0, b0);
                wb = wb.max((b - (y / r).asin()).abs() / f64::EPSILON);
                // e^{Mα} of the stall blend (M = 50).
                let (xe0, xe) = (50.0 * a0, 50.0 * a0 + d * 5.0);
                we = we.max(ulps(exp_near(xe, xe0, xe0.exp()), xe.exp()));
            }
        }
        assert!(wa <= 2.0 && wb <= 2.0 && we <= 4.0, "{wa} {wb} {we}");
        // Outside the series' range: libm.
        assert_eq!(atan2_near(1.0, 1.0, 0.0, 1.0, 0.0), 1f64.atan2(1.0));
        assert_eq!(exp_near(1.0, 0.5, 0.5f64.exp()), 1f64.exp());
    }

    #[test]
    fn anchored_atan2_follows_a_turning_direction_without_drift() {
        // A direction turning by 1e-4 rad per call through a full circle and
        // across the ±π cut: every value within a few ulp of libm's (the
        // error does not grow with the number of calls).
        let mut a = Atan2Anchor::default();
        let mut worst = 0f64;
        for k in 0..70_000 {
            let ang = -3.0 + 1e-4 * k as f64;
            let (z, x) = (2.0 * ang.sin(), 2.0 * ang.cos());
            let v = a.atan2(z, x);
            worst = worst.max((v - z.atan2(x)).abs() / f64::EPSILON);
        }
        assert!(worst <= 4.0, "{worst} eps");
        let mut t = Atan2Anchor::default();
        for k in 0..1000 {
            let y = -0.5 + 1e-3 * k as f64;
            assert!((t.atan(y) - y.atan()).abs() <= 2.0 * f64::EPSILON, "{y}");
        }
    }
}
