//! World Magnetic Model 2025 (NOAA NCEI / BGS, degree and order 12): the main
//! geomagnetic field and its secular variation by spherical-harmonic synthesis.
//!
//! Coefficients: `data/wmm/WMM.COF`, the WMM2025 coefficient file (epoch
//! 2025.0, released 2024-11-13) as shipped in NOAA's `wmm-calculator` 1.4.4
//! package (byte-identical to `wmm/coefs/WMM.COF` of NOAA's
//! CIRES-Geomagnetism/wmm repository); a U.S. Government work, in the public
//! domain. Provenance of every file: `data/wmm/README.md`.
//!
//! Equations (Chulliat et al., *The US/UK World Magnetic Model for 2025–2030:
//! Technical Report*, NOAA NCEI / BGS, 2025, §1.2, eqs. 7–17):
//! - geodetic (φ, λ, h) → geocentric (r, φ′, λ) on WGS-84: p = (N + h) cos φ,
//!   z = (N(1 − e²) + h) sin φ, r = √(p² + z²), φ′ = atan2(z, p) (eq. 7);
//! - g(t) = g(t₀) + (t − t₀) ġ, likewise h (eq. 9);
//! - X′ = −Σₙ (a/r)ⁿ⁺² Σₘ (g cos mλ + h sin mλ) dP̆ₙᵐ(sin φ′)/dφ′,
//!   Y′ = Σₙ (a/r)ⁿ⁺² Σₘ m (g sin mλ − h cos mλ) P̆ₙᵐ(sin φ′)/cos φ′,
//!   Z′ = −Σₙ (n + 1)(a/r)ⁿ⁺² Σₘ (g cos mλ + h sin mλ) P̆ₙᵐ(sin φ′)
//!   with a = 6 371 200 m and P̆ₙᵐ the Schmidt semi-normalised associated
//!   Legendre functions (eqs. 10–12);
//! - back to geodetic axes: X = X′ cos(φ′ − φ) − Z′ sin(φ′ − φ), Y = Y′,
//!   Z = X′ sin(φ′ − φ) + Z′ cos(φ′ − φ) (eq. 17).
//!
//! The secular variation is the same synthesis with (ġ, ḣ) in place of (g, h)
//! (the field is linear in the coefficients).
//!
//! P̆ₙᵐ and dP̆ₙᵐ/dφ′ come from the standard recurrences in μ = sin φ′,
//! s = cos φ′ (e.g. Langel, *Main field*, in Jacobs (ed.) *Geomagnetism* vol. 1,
//! 1987, §4): P̆ₙⁿ = s √((2n − 1)/2n) P̆ₙ₋₁ⁿ⁻¹ (n ≥ 2, P̆₁¹ = s) and
//! P̆ₙᵐ = [(2n − 1) μ P̆ₙ₋₁ᵐ − √((n − 1)² − m²) P̆ₙ₋₂ᵐ]/√(n² − m²), differentiated
//! term by term for dP̆/dφ′. Y′ uses P̆ₙᵐ/s (m ≥ 1), carried by the same
//! recurrences from P̆₁¹/s = 1, so the poles need no special case.

use crate::attitude::V3;
use crate::earth::Earth;
use crate::error::{Error, Result};

/// Geomagnetic reference radius a, m (WMM report §1.2).
pub const A_REF_M: f64 = 6_371_200.0;
/// Highest degree of WMM2025.
pub const N_MAX: usize = 12;
/// Start of validity of WMM2025: its release, 2024-11-13 (decimal year 2024.866).
pub const VALID_FROM_YEAR: f64 = 2024.866;
/// End of validity (epoch + 5 years).
pub const VALID_TO_YEAR: f64 = 2030.0;

const WMM2025_COF: &str = include_str!("../../data/wmm/WMM.COF");

type Coef = [[f64; N_MAX + 1]; N_MAX + 1];

/// A degree-12 spherical-harmonic main-field model.
#[derive(Clone, Debug, PartialEq)]
pub struct Wmm {
    /// Model name from the file header, e.g. "WMM-2025".
    pub name: String,
    /// Coefficient epoch t₀, decimal year.
    pub epoch_year: f64,
    g: Coef,
    h: Coef,
    g_dot: Coef,
    h_dot: Coef,
}

impl Wmm {
    /// The embedded WMM2025 model.
    pub fn wmm2025() -> Self {
        Self::parse(WMM2025_COF).expect("embedded WMM.COF parses")
    }

    /// Read a coefficient file in NOAA's `WMM.COF` layout: a header line
    /// `epoch name date`, then lines `n m g h ġ ḣ` (nT, nT/yr), ended by a line
    /// of 9s.
    pub fn parse(text: &str) -> Result<Self> {
        let mut lines = text.lines().enumerate();
        let (_, header) = lines
            .next()
            .ok_or_else(|| Error::input("WMM coefficient file: empty"))?;
        let mut hw = header.split_whitespace();
        let epoch_year: f64 = hw
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| Error::input("WMM coefficient file, line 1: no epoch"))?;
        let name = hw.next().unwrap_or("").to_string();
        let mut c = [[[0.0; N_MAX + 1]; N_MAX + 1]; 4];
        let mut count = 0;
        for (i, line) in lines {
            let t = line.trim();
            if t.is_empty() {
                continue;
            }
            if t.starts_with("9999") {
                break;
            }
            let f: Vec<&str> = t.split_whitespace().collect();
            let bad =
                |what: &str| Error::input(format!("WMM coefficient file, line {}: {what}", i + 1));
            if f.len() != 6 {
                return Err(bad("expected 6 columns: n m g h gdot hdot"));
            }
            let n: usize = f[0]
                .parse()
                .map_err(|_| bad("degree n is not an integer"))?;
            let m: usize = f[1].parse().map_err(|_| bad("order m is not an integer"))?;
            if n == 0 || n > N_MAX || m > n {
                return Err(bad("need 1 ≤ n ≤ 12 and m ≤ n"));
            }
            for j in 0..4 {
                c[j][n][m] = f[2 + j]
                    .parse()
                    .map_err(|_| bad("coefficient is not a number"))?;
            }
            count += 1;
        }
        // Degrees 1..=12: Σ (n + 1) = 90 (n, m) pairs.
        if count != 90 {
            return Err(Error::input(format!(
                "WMM coefficient file: {count} coefficient lines, expected 90"
            )));
        }
        Ok(Self {
            name,
            epoch_year,
            g: c[0],
            h: c[1],
            g_dot: c[2],
            h_dot: c[3],
        })
    }

    /// Main field, nT, in geodetic axes (X north, Y east, Z down) at geodetic
    /// latitude `lat`, longitude `lon` (rad), height `h_m` above the WGS-84
    /// ellipsoid, at `year` (decimal).
    pub fn field_ned_nt(&self, lat: f64, lon: f64, h_m: f64, year: f64) -> V3 {
        let dt = year - self.epoch_year;
        let mut g = self.g;
        let mut h = self.h;
        for n in 1..=N_MAX {
            for m in 0..=n {
                g[n][m] += dt * self.g_dot[n][m];
                h[n][m] += dt * self.h_dot[n][m];
            }
        }
        synthesise(&g, &h, lat, lon, h_m)
    }

    /// Secular variation of (X, Y, Z), nT/yr (time-independent in this model).
    pub fn secular_variation_ned_nt_yr(&self, lat: f64, lon: f64, h_m: f64) -> V3 {
        synthesise(&self.g_dot, &self.h_dot, lat, lon, h_m)
    }

    /// Main field in the ENU navigation frame, nT: (Y, X, −Z).
    pub fn field_enu_nt(&self, lat: f64, lon: f64, h_m: f64, year: f64) -> V3 {
        let b = self.field_ned_nt(lat, lon, h_m, year);
        V3::new(b.y, b.x, -b.z)
    }
}

fn synthesise(g: &Coef, h: &Coef, lat: f64, lon: f64, h_m: f64) -> V3 {
    let e = Earth::wgs84();
    let (sl, cl) = lat.sin_cos();
    let n_rad = e.a_m / (1.0 - e.e2 * sl * sl).sqrt();
    let p = (n_rad + h_m) * cl;
    let z = (n_rad * (1.0 - e.e2) + h_m) * sl;
    let r = p.hypot(z);
    let lat_c = z.atan2(p);
    let mu = z / r;
    let s = p / r;

    // Legendre tables: P̆ₙᵐ, dP̆ₙᵐ/dφ′ and P̆ₙᵐ/s (m ≥ 1).
    let mut pp = [[0.0; N_MAX + 1]; N_MAX + 1];
    let mut dp = [[0.0; N_MAX + 1]; N_MAX + 1];
    let mut qp = [[0.0; N_MAX + 1]; N_MAX + 1];
    pp[0][0] = 1.0;
    for n in 1..=N_MAX {
        let nf = n as f64;
        if n == 1 {
            pp[1][1] = s;
            dp[1][1] = -mu;
            qp[1][1] = 1.0;
        } else {
            let k = ((2.0 * nf - 1.0) / (2.0 * nf)).sqrt();
            pp[n][n] = k * s * pp[n - 1][n - 1];
            dp[n][n] = k * (s * dp[n - 1][n - 1] - mu * pp[n - 1][n - 1]);
            qp[n][n] = k * s * qp[n - 1][n - 1];
        }
        for m in 0..n {
            let mf = m as f64;
            let den = (nf * nf - mf * mf).sqrt();
            let a = (2.0 * nf - 1.0) / den;
            // P̆ₙ₋₂ᵐ exists only for m ≤ n − 2; the factor vanishes at m = n − 1.
            let (b, p2, d2, q2) = if m + 2 <= n {
                (
                    ((nf - 1.0).powi(2) - mf * mf).sqrt() / den,
                    pp[n - 2][m],
                    dp[n - 2][m],
                    qp[n - 2][m],
                )
            } else {
                (0.0, 0.0, 0.0, 0.0)
            };
            pp[n][m] = a * mu * pp[n - 1][m] - b * p2;
            dp[n][m] = a * (s * pp[n - 1][m] + mu * dp[n - 1][m]) - b * d2;
            if m >= 1 {
                qp[n][m] = a * mu * qp[n - 1][m] - b * q2;
            }
        }
    }

    let mut cos_ml = [0.0; N_MAX + 1];
    let mut sin_ml = [0.0; N_MAX + 1];
    for m in 0..=N_MAX {
        let (sm, cm) = (m as f64 * lon).sin_cos();
        sin_ml[m] = sm;
        cos_ml[m] = cm;
    }

    let ratio = A_REF_M / r;
    let mut x_c = 0.0;
    let mut y_c = 0.0;
    let mut z_c = 0.0;
    let mut rn = ratio * ratio; // (a/r)^{n+2} at n = 0
    for n in 1..=N_MAX {
        rn *= ratio;
        let mut sx = 0.0;
        let mut sy = 0.0;
        let mut sz = 0.0;
        for m in 0..=n {
            let gc = g[n][m] * cos_ml[m] + h[n][m] * sin_ml[m];
            sx += gc * dp[n][m];
            sz += gc * pp[n][m];
            if m >= 1 {
                sy += m as f64 * (g[n][m] * sin_ml[m] - h[n][m] * cos_ml[m]) * qp[n][m];
            }
        }
        x_c -= rn * sx;
        y_c += rn * sy;
        z_c -= (n as f64 + 1.0) * rn * sz;
    }

    let (sp, cp) = (lat_c - lat).sin_cos();
    V3::new(x_c * cp - z_c * sp, y_c, x_c * sp + z_c * cp)
}
