//! U.S. Standard Atmosphere 1976, the four lowest layers (−5 km … 47 km
//! geopotential: troposphere, the isothermal tropopause layer, two stratospheric
//! gradient layers), with a temperature offset.
//!
//! References
//! - U.S. Standard Atmosphere, 1976 (NOAA/NASA/USAF, NOAA-S/T 76-1562): sea-level
//!   T0 = 288.15 K, P0 = 101 325 Pa, g0 = 9.806 65 m/s², R* = 8.314 32 J/(mol·K),
//!   M0 = 28.9644 kg/kmol, effective Earth radius r0 = 6 356 766 m for the
//!   geometric → geopotential conversion H = r0 z/(r0 + z) (eq. 18).
//! - Table 4 (layer bases H_b and molecular-scale lapse rates L_b, K/km):
//!   0 km −6.5, 11 km 0, 20 km +1.0, 32 km +2.8, top of the modelled range 47 km.
//!   Temperature T = T_b + L_b (H − H_b) (eq. 23).
//! - Pressure, eq. 33a (L_b ≠ 0): P = P_b [T_b/(T_b + L_b (H − H_b))]^{g0 M0/(R* L_b)};
//!   eq. 33b (L_b = 0): P = P_b exp[−g0 M0 (H − H_b)/(R* T_b)]. The base pressures
//!   P_b follow from the layer below (continuity), as the standard defines them
//!   (22 632.06, 5 474.889, 868.0187 Pa).
//!
//! Below 80 km the molecular-scale temperature equals the kinetic temperature
//! (M = M0), so these are the tabulated T, P, ρ.
//!
//! Range: geopotential −5 km (the lower edge of the 1976 tables) to 47 km. A
//! configuration asking for a height outside it is rejected by
//! [`check_altitude`]; the per-step [`Isa::sample`] (which must not fail inside
//! a run) clamps to the range.
//!
//! Temperature offset ΔT ("ISA + ΔT"): the pressure stays the standard function of
//! height and the temperature is shifted, so density ρ = P/(R (T_std + ΔT)) —
//! the usual convention of flight-test and performance work.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Sea-level temperature, K (USSA 1976 table 4).
pub const T0_K: f64 = 288.15;
/// Sea-level pressure, Pa.
pub const P0_PA: f64 = 101_325.0;
/// Troposphere lapse rate dT/dH, K/m (geopotential).
pub const LAPSE_K_M: f64 = -0.0065;
/// Standard gravity, m/s².
pub const G0: f64 = 9.806_65;
/// Specific gas constant of air R*/M0 = 8314.32/28.9644, J/(kg·K).
pub const R_AIR: f64 = 8_314.32 / 28.9644;
/// Effective Earth radius of the geopotential conversion, m.
pub const R0_M: f64 = 6_356_766.0;
/// The tropopause (base of the isothermal layer), geopotential m.
pub const H_TROPOPAUSE_M: f64 = 11_000.0;
/// Lowest modelled height (lower edge of the 1976 tables), geopotential m.
pub const H_MIN_M: f64 = -5_000.0;
/// Top of the modelled layers, geopotential m.
pub const H_MAX_M: f64 = 47_000.0;
/// Ratio of specific heats of air.
pub const GAMMA_AIR: f64 = 1.4;

/// Layer bases H_b (geopotential m) and lapse rates L_b (K/m), USSA 1976 table 4.
const LAYERS: [(f64, f64); 4] = [
    (0.0, -0.0065),
    (11_000.0, 0.0),
    (20_000.0, 0.0010),
    (32_000.0, 0.0028),
];

/// One layer with its base temperature and pressure.
#[derive(Clone, Copy, Debug)]
struct Layer {
    h_b: f64,
    lapse: f64,
    t_b: f64,
    p_b: f64,
}

impl Layer {
    #[inline]
    fn temperature(&self, h: f64) -> f64 {
        self.t_b + self.lapse * (h - self.h_b)
    }
    /// Eq. 33a / 33b.
    #[inline]
    fn pressure(&self, h: f64) -> f64 {
        if self.lapse == 0.0 {
            self.p_b * (-G0 * (h - self.h_b) / (R_AIR * self.t_b)).exp()
        } else {
            self.p_b * (self.t_b / self.temperature(h)).powf(G0 / (R_AIR * self.lapse))
        }
    }
}

/// The troposphere: its base values are the sea-level constants.
const TROPOSPHERE: Layer = Layer {
    h_b: 0.0,
    lapse: LAYERS[0].1,
    t_b: T0_K,
    p_b: P0_PA,
};

/// The layer table with base values by continuity from sea level.
fn layers() -> [Layer; 4] {
    let mut out = [TROPOSPHERE; 4];
    for i in 1..4 {
        let below = out[i - 1];
        let (h_b, lapse) = LAYERS[i];
        out[i] = Layer {
            h_b,
            lapse,
            t_b: below.temperature(h_b),
            p_b: below.pressure(h_b),
        };
    }
    out
}

static LAYER_TABLE: std::sync::LazyLock<[Layer; 4]> = std::sync::LazyLock::new(layers);

/// Geopotential height, m, of geometric altitude `alt_m` (USSA 1976 eq. 18).
#[inline]
pub fn geopotential_m(alt_m: f64) -> f64 {
    R0_M * alt_m / (R0_M + alt_m)
}

/// Geometric altitude, m, of geopotential height `h_m` (inverse of eq. 18).
#[inline]
pub fn geometric_m(h_m: f64) -> f64 {
    R0_M * h_m / (R0_M - h_m)
}

/// Reject a geometric altitude outside the modelled layers, naming the
/// configuration `key` that asked for it.
pub fn check_altitude(alt_m: f64, key: &str) -> Result<()> {
    let lo = geometric_m(H_MIN_M);
    let hi = geometric_m(H_MAX_M);
    if !(alt_m.is_finite() && (lo..=hi).contains(&alt_m)) {
        return Err(Error::config(
            key,
            format!(
                "{alt_m} m is outside the U.S. Standard Atmosphere 1976 layers modelled \
                 ({lo:.0} … {hi:.0} m geometric)"
            ),
        ));
    }
    Ok(())
}

#[inline]
fn layer_at(h: f64) -> &'static Layer {
    // The troposphere is the table's first entry, a constant: no table look-up
    // (nor its lazy initialisation) for the heights a flight spends its time at.
    // Below its base the table search gives it too.
    if h < H_TROPOPAUSE_M {
        return &TROPOSPHERE;
    }
    let t = &*LAYER_TABLE;
    let i = t.iter().rposition(|l| h >= l.h_b).unwrap_or(0);
    &t[i]
}

/// Atmosphere configuration (scenario key `atmosphere`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct AtmosphereConfig {
    /// Offset of the temperature from the standard day, K (ISA + ΔT).
    pub temperature_offset_k: f64,
}

impl Default for AtmosphereConfig {
    fn default() -> Self {
        Self {
            temperature_offset_k: 0.0,
        }
    }
}

impl AtmosphereConfig {
    pub fn validate(&self, key: &str) -> Result<()> {
        let dt = self.temperature_offset_k;
        if !dt.is_finite() || dt.abs() > 60.0 {
            return Err(Error::config(
                format!("{key}.temperature_offset_k"),
                "must be finite and within ±60 K",
            ));
        }
        Ok(())
    }
}

/// State of the air at one height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirSample {
    pub temperature_k: f64,
    pub pressure_pa: f64,
    pub density_kg_m3: f64,
    pub speed_of_sound_m_s: f64,
}

/// The ISA model with a temperature offset. A plain value: cheap to copy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isa {
    pub temperature_offset_k: f64,
}

impl Isa {
    pub fn new(cfg: &AtmosphereConfig) -> Self {
        Self {
            temperature_offset_k: cfg.temperature_offset_k,
        }
    }

    /// Air at geometric altitude `alt_m` (taken as height above mean sea level).
    /// Heights outside the modelled layers are clamped to them (configurations
    /// are checked by [`check_altitude`] before a run).
    #[inline]
    pub fn sample(&self, alt_m: f64) -> AirSample {
        let h = geopotential_m(alt_m).clamp(H_MIN_M, H_MAX_M);
        let layer = layer_at(h);
        let p = layer.pressure(h);
        let t = layer.temperature(h) + self.temperature_offset_k;
        AirSample {
            temperature_k: t,
            pressure_pa: p,
            density_kg_m3: p / (R_AIR * t),
            speed_of_sound_m_s: (GAMMA_AIR * R_AIR * t).sqrt(),
        }
    }

    /// Temperature and density as [`Isa::sample`], with the pressure from
    /// the anchor's (see [`PressureAnchor`]); no speed of sound.
    #[inline]
    pub fn temperature_density_near(&self, alt_m: f64, anchor: &mut PressureAnchor) -> (f64, f64) {
        let h = geopotential_m(alt_m).clamp(H_MIN_M, H_MAX_M);
        let layer = layer_at(h);
        let p = anchor.pressure(layer, h);
        let t = layer.temperature(h) + self.temperature_offset_k;
        (t, p / (R_AIR * t))
    }

    /// Standard-day temperature, K, at geometric altitude `alt_m` (the same
    /// layers and clamping as [`Isa::sample`], no offset).
    #[inline]
    pub fn standard_temperature_k(alt_m: f64) -> f64 {
        let h = geopotential_m(alt_m).clamp(H_MIN_M, H_MAX_M);
        layer_at(h).temperature(h)
    }

    /// Temperature only, K (ISA + ΔT): what a body exchanging heat with the
    /// air sees; no pressure power law evaluated.
    #[inline]
    pub fn temperature_k(&self, alt_m: f64) -> f64 {
        Self::standard_temperature_k(alt_m) + self.temperature_offset_k
    }

    /// Density only, kg/m³ (the aerodynamics need nothing else).
    #[inline]
    pub fn density(&self, alt_m: f64) -> f64 {
        self.sample(alt_m).density_kg_m3
    }
}

/// The pressure at heights near that of its last powf/exp evaluation (the
/// anchor H0, P0 = P(H0)), for the per-step environment, whose height moves by
/// centimetres a step. In a gradient layer (eq. 33a)
/// P(H) = P0 (1 + x)^p, x = L (H − H0)/T(H0), p = −g0 M0/(R* L), whose
/// binomial series is Σ_j C(p, j) x^j; in the isothermal layer (eq. 33b)
/// P = P0 e^y, y = −g0 M0 (H − H0)/(R* T_b), Σ_j y^j/j!. Either is a
/// polynomial in ΔH = H − H0 whose coefficients a_j = P0 C(p, j) (L/T0)^j
/// (or P0 (y/ΔH)^j/j!) are formed at the anchor, so a step evaluates
/// P0 + ΔH (a1 + ΔH (a2 + … + ΔH a5)) — five products and sums. Its range is
/// |x| ≤ 2e-4 and |p x| (= |y|) ≤ 1.1e-3: about ±7–9 m of height in every
/// layer (the |p x| limit is ΔH ≤ 1.1e-3·R·T0/g0 whatever the lapse rate;
/// in the troposphere |x| ≤ 2e-4 binds first): there the
/// j-th term is below (|p x| + j|x|)^j/j!, so the first omitted one (j = 6)
/// is < 4e-19 of P and P is within a few ulp of the direct formula; farther
/// away the direct formula is evaluated and becomes the new anchor, so errors
/// never accumulate.
#[derive(Clone, Copy, Debug)]
pub struct PressureAnchor {
    h0: f64,
    p0: f64,
    /// a1 … a5 of the polynomial in ΔH (Pa/m^j).
    a: [f64; 5],
    /// Largest |ΔH| of the series, m.
    dh_max: f64,
    /// Base height of the anchor's layer (NaN: no anchor yet).
    layer_h_b: f64,
}

impl Default for PressureAnchor {
    fn default() -> Self {
        Self {
            h0: f64::NAN,
            p0: f64::NAN,
            a: [f64::NAN; 5],
            dh_max: f64::NAN,
            layer_h_b: f64::NAN,
        }
    }
}

/// Largest |x| = |L ΔH/T0| of the binomial series.
const X_MAX: f64 = 2e-4;
/// Largest |y| = |p x| (or the isothermal exponent) of the series.
const Y_MAX: f64 = 1.1e-3;

impl PressureAnchor {
    #[inline]
    fn pressure(&mut self, layer: &Layer, h: f64) -> f64 {
        let dh = h - self.h0;
        // A NaN anchor fails both tests.
        if layer.h_b == self.layer_h_b && dh.abs() <= self.dh_max {
            let a = &self.a;
            return self.p0 + dh * (a[0] + dh * (a[1] + dh * (a[2] + dh * (a[3] + dh * a[4]))));
        }
        let p = layer.pressure(h);
        let t0 = layer.temperature(h);
        // x per metre and the exponent p (gradient), or y per metre
        // (isothermal); the j-th coefficient's factor c_j: C(p, j) k^j or
        // k^j/j!, from c_{j+1} = c_j k (p − j)/(j + 1) or c_j k/(j + 1).
        let (k, pow, dh_max) = if layer.lapse == 0.0 {
            let k = -G0 / (R_AIR * t0);
            (k, None, Y_MAX / k.abs())
        } else {
            let k = layer.lapse / t0;
            let pow = -G0 / (R_AIR * layer.lapse);
            (k, Some(pow), (X_MAX / k.abs()).min(Y_MAX / (pow * k).abs()))
        };
        let mut a = [0.0; 5];
        let mut c = 1.0;
        for (j, aj) in a.iter_mut().enumerate() {
            let jf = j as f64;
            c *= match pow {
                Some(pow) => k * (pow - jf) / (jf + 1.0),
                None => k / (jf + 1.0),
            };
            *aj = p * c;
        }
        *self = Self {
            h0: h,
            p0: p,
            a,
            dh_max,
            layer_h_b: layer.h_b,
        };
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn troposphere_shortcut_is_the_table_layer() {
        // `layer_at` returns the constant troposphere below 11 km; the table
        // search (USSA 1976 table 4 by continuity) must give the same layer.
        let t = layers();
        for h in [
            -5000.0, -1.0, 0.0, 400.0, 10_999.0, 11_000.0, 15_000.0, 33_000.0,
        ] {
            let i = t.iter().rposition(|l| h >= l.h_b).unwrap_or(0);
            let got = layer_at(h);
            assert_eq!(
                (got.h_b, got.lapse, got.t_b, got.p_b),
                (t[i].h_b, t[i].lapse, t[i].t_b, t[i].p_b),
                "{h}"
            );
        }
    }

    #[test]
    fn anchored_pressure_is_the_direct_formula_to_a_few_ulp() {
        // A climb from −1 km to 40 km, across three layer boundaries, then a
        // descent. The direct formula itself carries the rounding of its base
        // T_b/T (~1.5 ulp) raised to the power n = g0 M0/(R* L) (5.3 in the
        // troposphere, 34 at 20–32 km), so the two agree to (3n + 4) ulp.
        let isa = Isa::new(&AtmosphereConfig {
            temperature_offset_k: 7.0,
        });
        let mut anchor = PressureAnchor::default();
        let mut worst = 0f64;
        let mut refreshes = 0;
        let mut h = -1000.0;
        let mut step = |h: f64, anchor: &mut PressureAnchor| {
            let before = anchor.h0;
            let (t, rho) = isa.temperature_density_near(h, anchor);
            let s = isa.sample(h);
            assert_eq!(t, s.temperature_k);
            if anchor.h0 != before {
                refreshes += 1;
            }
            let l = layer_at(geopotential_m(h)).lapse;
            let n = if l == 0.0 {
                0.0
            } else {
                (G0 / (R_AIR * l)).abs()
            };
            (rho - s.density_kg_m3).abs() / (f64::EPSILON * s.density_kg_m3) / (3.0 * n + 4.0)
        };
        while h < 40_000.0 {
            worst = worst.max(step(h, &mut anchor));
            h += 0.37;
        }
        while h > 0.0 {
            worst = worst.max(step(h, &mut anchor));
            h -= 1.1;
        }
        assert!(worst <= 1.0, "{worst} of the bound");
        // The series did the work: one direct evaluation per ~9 m or so.
        assert!(refreshes < 20_000, "{refreshes}");
    }

    #[test]
    fn exponent_is_standard() {
        // g0 M0 / (R* |L|) = 5.255 88 (USSA 1976 eq. 33a for the first layer).
        let e = -G0 / (R_AIR * LAPSE_K_M);
        assert!((e - 5.255_88).abs() < 1e-4, "{e}");
    }

    #[test]
    fn offset_keeps_pressure() {
        let a = Isa {
            temperature_offset_k: 0.0,
        }
        .sample(1000.0);
        let b = Isa {
            temperature_offset_k: 15.0,
        }
        .sample(1000.0);
        assert_eq!(a.pressure_pa, b.pressure_pa);
        assert!((b.temperature_k - a.temperature_k - 15.0).abs() < 1e-12);
        assert!(b.density_kg_m3 < a.density_kg_m3);
    }

    #[test]
    fn layer_bases_are_the_standard_values() {
        // USSA 1976 table 4 / table I: base temperatures and pressures of the
        // layers at 11, 20, 32 km geopotential.
        let t = layers();
        let want = [(216.65, 22_632.06), (216.65, 5_474.889), (228.65, 868.0187)];
        for (l, (tb, pb)) in t[1..].iter().zip(want) {
            assert!((l.t_b - tb).abs() < 1e-9, "{l:?}");
            assert!(((l.p_b - pb) / pb).abs() < 2e-6, "{l:?}");
        }
    }

    #[test]
    fn out_of_range_heights_are_rejected_with_the_key() {
        assert!(check_altitude(47_000.0, "k").is_ok());
        assert!(check_altitude(-4_900.0, "k").is_ok());
        for bad in [48_000.0, -5_100.0, f64::NAN] {
            let e = check_altitude(bad, "waypoints[2].alt_m")
                .unwrap_err()
                .to_string();
            assert!(e.contains("waypoints[2].alt_m"), "{e}");
        }
    }
}
