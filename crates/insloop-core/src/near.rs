//! Transcendental functions of slowly moving arguments, from an anchor.
//!
//! The derivative of the 6-DOF body (four RK4 stages a step) needs sin/cos of
//! the latitude, the angle of attack α = atan2(w, u), the sideslip
//! β = asin(v/V) and the stall blend's e^{Mα}; the autopilot needs roll and
//! course angles, the guidance an atan. Their arguments move by a fraction of
//! one step's motion between calls (latitude ~1e-8 rad, angles ~1e-4 rad).
//! Each anchor keeps the libm value at one argument (its last libm call) and
//! returns, for nearby arguments, that value plus the difference by the
//! angle-addition identities, the small-angle functions as truncated Taylor
//! series whose first omitted term is below 1e-17 of the kept ones: every
//! result differs from libm's by a few ε in absolute terms (a few ulp for
//! values of order one; sin/cos/atan near zero are compared absolutely, so
//! there the relative difference can be larger, at ~1e-18 rad), and — the
//! anchor being a libm value,
//! not the previous result — no error builds up from call to call. Beyond
//! the series' range libm is called and becomes the new anchor.

/// Largest |d| (rad) for the sin/cos series: the omitted terms d⁹/9! and
/// d¹⁰/10! are < 3e-30 of d there.
const SIN_COS_MAX: f64 = 1e-3;
/// Largest |t| for the atan and asin series: the omitted term t¹¹/11 is
/// < 2e-18 of t there.
const ATAN_ASIN_MAX: f64 = 0.02;
/// Largest |y| for the exp series: the omitted term y¹²/12! is < 9e-18
/// there (the stall blend's M = 50/rad makes y = M Δα ~ 0.1 from one step
/// to the next in moderate turbulence, whose vertical gust moves α by a few
/// mrad a step).
const EXP_MAX: f64 = 0.2;

/// (sin x, cos x) from (sin x0, cos x0):
/// sin(x0 + d) = s0 + (c0 sin d − s0 (1 − cos d)),
/// cos(x0 + d) = c0 − (s0 sin d + c0 (1 − cos d)), for |d| ≤ `SIN_COS_MAX`.
#[inline]
fn sin_cos_near(x: f64, x0: f64, s0: f64, c0: f64) -> (f64, f64) {
    let d = x - x0;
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
    s * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0 + s2 * (35.0 / 1152.0)))))
}

/// sin and cos of a slowly moving angle (the latitude, in the flight's RK4
/// stages and in the SINS): libm when it has moved more than `SIN_COS_MAX`
/// from the anchor (its last libm argument), [`sin_cos_near`] from the anchor
/// otherwise.
#[derive(Clone, Copy, Debug)]
pub struct SinCosAnchor {
    x0: f64,
    s0: f64,
    c0: f64,
}

impl Default for SinCosAnchor {
    /// No anchor: libm on the first call.
    fn default() -> Self {
        Self {
            x0: f64::NAN,
            s0: f64::NAN,
            c0: f64::NAN,
        }
    }
}

impl SinCosAnchor {
    /// (sin x, cos x) from the anchor without moving it (libm when far).
    #[inline]
    pub fn peek(&self, x: f64) -> (f64, f64) {
        if (x - self.x0).abs() <= SIN_COS_MAX {
            return sin_cos_near(x, self.x0, self.s0, self.c0);
        }
        x.sin_cos()
    }

    /// (sin x, cos x), re-anchored at `x` when it is far from the anchor.
    #[inline]
    pub fn sin_cos(&mut self, x: f64) -> (f64, f64) {
        if (x - self.x0).abs() <= SIN_COS_MAX {
            return sin_cos_near(x, self.x0, self.s0, self.c0);
        }
        let (s, c) = x.sin_cos();
        *self = Self {
            x0: x,
            s0: s,
            c0: c,
        };
        (s, c)
    }
}

/// e^x of a slowly moving argument (the stall blend's Mα): libm when it has
/// moved more than `EXP_MAX` from the anchor, [`exp_near`] otherwise.
#[derive(Clone, Copy, Debug)]
pub struct ExpAnchor {
    x0: f64,
    e0: f64,
}

impl Default for ExpAnchor {
    fn default() -> Self {
        Self {
            x0: f64::NAN,
            e0: f64::NAN,
        }
    }
}

impl ExpAnchor {
    #[inline]
    pub fn exp(&mut self, x: f64) -> f64 {
        // A NaN x0 (no anchor, or one whose e0 is 0 or ∞ and so cannot be
        // scaled) fails the range test.
        let y = x - self.x0;
        if y.abs() <= EXP_MAX {
            return exp_near(x, self.x0, self.e0);
        }
        let e = x.exp();
        let usable = e.is_finite() && e != 0.0;
        *self = Self {
            x0: if usable { x } else { f64::NAN },
            e0: e,
        };
        e
    }
}

/// asin(y/r) of a slowly turning vector (the sideslip, y = v, r = V,
/// h = √(u² + w²)): libm when the angle has moved more than ~0.02 from the
/// anchor, [`asin_ratio_near`]'s series otherwise.
#[derive(Clone, Copy, Debug, Default)]
pub struct AsinRatioAnchor {
    y0: f64,
    h0: f64,
    r0: f64,
    b0: f64,
}

impl AsinRatioAnchor {
    #[inline]
    pub fn asin_ratio(&mut self, y: f64, h: f64, r: f64) -> f64 {
        // The default anchor (r0 = 0) gives a non-finite s: libm.
        let s = (y * self.h0 - h * self.y0) / (r * self.r0);
        if s.abs() <= ATAN_ASIN_MAX {
            return self.b0 + asin_small(s);
        }
        let b = (y / r).clamp(-1.0, 1.0).asin();
        *self = Self {
            y0: y,
            h0: h,
            r0: r,
            b0: b,
        };
        b
    }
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

/// e^{x} from e0 = e^{x0}: e^{x0} · e^{x − x0}, for |x − x0| ≤ `EXP_MAX`.
#[inline]
fn exp_near(x: f64, x0: f64, e0: f64) -> f64 {
    let y = x - x0;
    // e^y = Σ y^k/k!, k ≤ 11, by Estrin's scheme (pairs, then powers
    // y², y⁴, y⁸): a short dependency chain instead of eleven nested steps.
    const C: [f64; 12] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
    ];
    let y2 = y * y;
    let y4 = y2 * y2;
    let y8 = y4 * y4;
    let p01 = C[0] + C[1] * y;
    let p23 = C[2] + C[3] * y;
    let p45 = C[4] + C[5] * y;
    let p67 = C[6] + C[7] * y;
    let p89 = C[8] + C[9] * y;
    let p10_11 = C[10] + C[11] * y;
    let p = (p01 + y2 * p23) + y4 * (p45 + y2 * p67) + y8 * (p89 + y2 * p10_11);
    e0 * p
}

/// `x.rem_euclid(m)` (m > 0) with the same bits, without the fmod call when
/// x is within one period of [0, m) — the usual case for wrapped angles.
/// In [0, m) and (−m, 0) fmod returns x itself, and rem_euclid then adds m
/// for a negative x, as here; in [m, 2m) fmod's exact result is x − m, which
/// is exact in floating point too (Sterbenz: m/2 ≤ x ≤ 2m).
#[inline]
pub fn rem_euclid_near(x: f64, m: f64) -> f64 {
    if (0.0..m).contains(&x) {
        x
    } else if x < 0.0 && x > -m {
        x + m
    } else if (m..2.0 * m).contains(&x) {
        x - m
    } else {
        x.rem_euclid(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / (f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE))).abs()
    }

    #[test]
    fn rem_euclid_near_is_rem_euclid_bit_for_bit() {
        use std::f64::consts::PI;
        for m in [2.0 * PI, 360.0] {
            let mut xs = vec![0.0, -0.0, 1e-300, -1e-300, f64::INFINITY];
            // Each period boundary and a few ulp either side of it.
            for k in -3i32..=3 {
                let e = f64::from(k) * m;
                xs.push(e);
                for u in 1..6u64 {
                    xs.push(f64::from_bits(e.to_bits() + u));
                    if e != 0.0 {
                        xs.push(f64::from_bits(e.to_bits() - u));
                    }
                }
            }
            for i in 0..40_001 {
                xs.push(m * (-3.5 + 7.0 * f64::from(i) / 40_000.0));
            }
            for x in xs {
                let (a, b) = (rem_euclid_near(x, m), x.rem_euclid(m));
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "m = {m}, x = {x:e}: {a:e} vs {b:e}"
                );
            }
        }
        assert!(rem_euclid_near(f64::NAN, 360.0).is_nan());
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
    }

    #[test]
    fn persistent_anchors_follow_a_moving_argument_without_drift() {
        // 200 000 calls moving by 1e-5 a call (far past each series' range,
        // so the anchors are refreshed many times): every value within a
        // few ulp of libm's.
        let (mut sc, mut ex, mut asr) = (
            SinCosAnchor::default(),
            ExpAnchor::default(),
            AsinRatioAnchor::default(),
        );
        let (mut ws, mut we, mut wb) = (0f64, 0f64, 0f64);
        for k in 0..200_000 {
            let x = -1.0 + 1e-5 * k as f64;
            let (s, c) = sc.sin_cos(x);
            ws = ws.max((s - x.sin()).abs().max((c - x.cos()).abs()) / f64::EPSILON);
            let e = ex.exp(3.0 * x);
            we = we.max(ulps(e, (3.0 * x).exp()));
            // β = asin(y/r) for a vector of slowly changing length.
            let (r, b) = (25.0 + x, 0.4 * x);
            let (y, h) = (r * b.sin(), r * b.cos());
            let bb = asr.asin_ratio(y, h, r);
            wb = wb.max((bb - (y / r).asin()).abs() / f64::EPSILON);
        }
        assert!(ws <= 2.0 && we <= 4.0 && wb <= 2.0, "{ws} {we} {wb}");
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
