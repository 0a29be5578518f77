//! Dryden turbulence, MIL-F-8785C low- and medium/high-altitude models, translational and angular
//! components, discretised exactly.
//!
//! References
//! - MIL-F-8785C (1980) §3.7.2.1 and §3.7.2.3 (low altitude, h < 1000 ft):
//!   L_w = h, L_u = L_v = h/(0.177 + 0.000823 h)^1.2 (h, L in FEET),
//!   σ_w = 0.1 W20, σ_u/σ_w = σ_v/σ_w = 1/(0.177 + 0.000823 h)^0.4,
//!   W20 (wind at 20 ft): light 15 kt, moderate 30 kt, severe 45 kt.
//! - Dryden spectra (MIL-F-8785C §3.7.2.3, spatial frequency Ω in rad/m):
//!   Φ_u(Ω) = σ_u² (2L_u/π) / (1 + (L_u Ω)²),
//!   Φ_v(Ω) = σ_v² (L_v/π) (1 + 3(L_v Ω)²)/(1 + (L_v Ω)²)², Φ_w likewise with L_w,
//!   Φ_p(Ω) = σ_w²/L_w · 0.8 (π L_w/(4b))^{1/3} / (1 + (4bΩ/π)²),
//!   q_g = ∂w_g/∂x → (s/V)/(1 + (4b/(πV)) s) · w_g,
//!   r_g = −∂v_g/∂x → −(s/V)/(1 + (3b/(πV)) s) · v_g,
//!   one-sided: ∫₀^∞ Φ dΩ = σ². In time, ω = VΩ and Φ(ω) = Φ(Ω)/V.
//! - Exact discretisation of a linear SDE ẋ = A x + G n (n white, intensity q):
//!   Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC
//!   23(3), 1978: exp([[−A, G q Gᵀ],[0, Aᵀ]] Δt) gives Φ = e^{AΔt} and the
//!   discrete noise covariance Q_d. First-order channels reduce to the exact AR(1)
//!   x_{k+1} = e^{−Δt/T} x_k + σ √(1 − e^{−2Δt/T}) ξ_k.
//! - Without the angular components the v and w outputs alone are generated as
//!   the ARMA(2,1) process with their sampled autocovariance ([`Arma21`]): one
//!   random draw a step instead of three, equal in law.
//!
//! - MIL-F-8785C §3.7.2.1 medium/high altitude (h > 2000 ft): σ_u = σ_v = σ_w
//!   from the probability-of-exceedance curves of Fig. 7 (reproduced in
//!   MIL-HDBK-1797 Fig. 266 and the MATLAB Aerospace Blockset "Dryden Wind
//!   Turbulence Model" page); light / moderate / severe = the 10⁻², 10⁻³, 10⁻⁵
//!   curves. Values (ft/s at 500, 1750, 3750, 7500, 15 000, 25 000, 35 000,
//!   45 000, 55 000, 65 000, 75 000, 80 000 ft) as tabulated in JSBSim
//!   `FGWinds.cpp` (`POE_Table`), linear in altitude between the points.
//!   Scale lengths: MIL-F-8785C writes L_u = L_v = L_w = 1750 ft for the spectra
//!   above (Φ_v with L_v); MIL-HDBK-1797 writes the same spectra with L_v = L_w =
//!   875 ft in its 2L_v form ("L_u = 2L_v = 2L_w = 1750 ft") — the same process.
//! - 1000 ft < h < 2000 ft: σ and L linear in h between the low-altitude values at
//!   1000 ft and the high-altitude ones at 2000 ft (MATLAB Dryden block, JSBSim).
//! - Other W20 than the three levels of Fig. 11 (the `w20_m_s` override): the
//!   high-altitude σ is interpolated linearly in W20 between the curves (0 kt → 0,
//!   15 kt → light, 30 kt → moderate, 45 kt → severe) and scaled ∝ W20 above 45 kt
//!   — insloop's choice, the standard ties the curves to the levels only.
//!
//! Each channel is generated with unit variance and scaled by its σ at output, so a
//! retune to a new height/airspeed (every `RETUNE_STEPS` steps, when L, σ or V
//! moved by more than 1 %) changes the statistics without a jump of the state.
//! Heights are above ground (the low-altitude model's h); below 10 ft the 10-ft
//! parameters are held, above 80 000 ft the 80 000-ft ones.

use crate::attitude::V3;
use crate::error::{Error, Result};
use crate::rng::{self, StreamRng};
use nalgebra::{SMatrix, SVector};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

pub const FT: f64 = 0.3048;
pub const KT: f64 = 1852.0 / 3600.0;
const RETUNE_STEPS: u32 = 100;

/// Turbulence severity (MIL-F-8785C fig. 11 W20 levels).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    #[default]
    None,
    Light,
    Moderate,
    Severe,
}

impl Severity {
    /// Wind speed at 20 ft, m/s.
    pub fn w20_m_s(self) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Light => 15.0 * KT,
            Self::Moderate => 30.0 * KT,
            Self::Severe => 45.0 * KT,
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "none" | "calm" => Some(Self::None),
            "light" => Some(Self::Light),
            "moderate" => Some(Self::Moderate),
            "severe" => Some(Self::Severe),
            _ => None,
        }
    }
}

/// Turbulence configuration (scenario key `turbulence`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TurbulenceConfig {
    pub severity: Severity,
    /// Overrides the severity's W20 (wind at 20 ft), m/s.
    pub w20_m_s: Option<f64>,
    /// Generate the angular components p_g, q_g, r_g (applied to the aerodynamic
    /// damping terms).
    pub angular: bool,
}

impl TurbulenceConfig {
    pub fn validate(&self, key: &str) -> Result<()> {
        if let Some(w) = self.w20_m_s {
            if !(0.0..60.0).contains(&w) {
                return Err(Error::config(
                    format!("{key}.w20_m_s"),
                    "must be ≥ 0 and < 60",
                ));
            }
        }
        Ok(())
    }
    pub fn w20(&self) -> f64 {
        self.w20_m_s.unwrap_or_else(|| self.severity.w20_m_s())
    }
    pub fn enabled(&self) -> bool {
        self.w20() > 0.0
    }
}

/// Dryden intensities and scale lengths at one height (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenParams {
    pub sigma_u_m_s: f64,
    pub sigma_v_m_s: f64,
    pub sigma_w_m_s: f64,
    pub l_u_m: f64,
    pub l_v_m: f64,
    pub l_w_m: f64,
}

impl DrydenParams {
    /// MIL-F-8785C low-altitude model at height `agl_m` above ground with wind
    /// `w20_m_s` at 20 ft. The formulas are in feet, as the standard writes them.
    pub fn low_altitude(agl_m: f64, w20_m_s: f64) -> Self {
        let h_ft = (agl_m / FT).clamp(10.0, 1000.0);
        let k = 0.177 + 0.000_823 * h_ft;
        let l_uv_ft = h_ft / k.powf(1.2);
        let sigma_w = 0.1 * w20_m_s;
        let sigma_uv = sigma_w / k.powf(0.4);
        Self {
            sigma_u_m_s: sigma_uv,
            sigma_v_m_s: sigma_uv,
            sigma_w_m_s: sigma_w,
            l_u_m: l_uv_ft * FT,
            l_v_m: l_uv_ft * FT,
            l_w_m: h_ft * FT,
        }
    }

    /// The MIL-F-8785C model at height `agl_m` above ground: low altitude below
    /// 1000 ft, medium/high altitude above 2000 ft, linear in height between.
    pub fn at_height(agl_m: f64, w20_m_s: f64) -> Self {
        let h_ft = agl_m / FT;
        if h_ft <= 1000.0 {
            return Self::low_altitude(agl_m, w20_m_s);
        }
        let high = Self::high_altitude(agl_m.max(2000.0 * FT), w20_m_s);
        if h_ft >= 2000.0 {
            return high;
        }
        let low = Self::low_altitude(1000.0 * FT, w20_m_s);
        let f = (h_ft - 1000.0) / 1000.0;
        let lerp = |a: f64, b: f64| a + f * (b - a);
        Self {
            sigma_u_m_s: lerp(low.sigma_u_m_s, high.sigma_u_m_s),
            sigma_v_m_s: lerp(low.sigma_v_m_s, high.sigma_v_m_s),
            sigma_w_m_s: lerp(low.sigma_w_m_s, high.sigma_w_m_s),
            l_u_m: lerp(low.l_u_m, high.l_u_m),
            l_v_m: lerp(low.l_v_m, high.l_v_m),
            l_w_m: lerp(low.l_w_m, high.l_w_m),
        }
    }

    /// MIL-F-8785C medium/high-altitude model (meant for h ≥ 2000 ft): σ from the
    /// exceedance curve of the W20 level, L = 1750 ft on all axes (spectra in the
    /// MIL-F-8785C form, see the module notes).
    pub fn high_altitude(alt_m: f64, w20_m_s: f64) -> Self {
        let sigma = high_altitude_sigma_m_s(alt_m / FT, w20_m_s);
        let l = HIGH_ALT_SCALE_FT * FT;
        Self {
            sigma_u_m_s: sigma,
            sigma_v_m_s: sigma,
            sigma_w_m_s: sigma,
            l_u_m: l,
            l_v_m: l,
            l_w_m: l,
        }
    }

    /// Standard deviation of p_g, rad/s: ∫₀^∞ Φ_p dΩ = Φ_p(0)·π²/(8b).
    pub fn sigma_p_rad_s(&self, wingspan_m: f64) -> f64 {
        let b = wingspan_m;
        let phi0 = self.sigma_w_m_s.powi(2) / self.l_w_m
            * 0.8
            * (std::f64::consts::PI * self.l_w_m / (4.0 * b)).powf(1.0 / 3.0);
        (phi0 * std::f64::consts::PI.powi(2) / (8.0 * b)).sqrt()
    }
}

/// Scale length of the medium/high-altitude model, ft (MIL-F-8785C §3.7.2.1).
pub const HIGH_ALT_SCALE_FT: f64 = 1750.0;

/// Altitudes of the exceedance table, ft (MIL-F-8785C Fig. 7).
const POE_ALT_FT: [f64; 12] = [
    500.0, 1750.0, 3750.0, 7500.0, 15_000.0, 25_000.0, 35_000.0, 45_000.0, 55_000.0, 65_000.0,
    75_000.0, 80_000.0,
];
/// σ (ft/s) of the 10⁻² (light), 10⁻³ (moderate) and 10⁻⁵ (severe) exceedance
/// curves at [`POE_ALT_FT`] (MIL-F-8785C Fig. 7 as tabulated by JSBSim).
const POE_SIGMA_FT_S: [[f64; 12]; 3] = [
    [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],
    [
        15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1,
    ],
];

/// Linear interpolation in a table, held at its ends.
fn interp(x: f64, xs: &[f64], ys: &[f64]) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    for i in 1..xs.len() {
        if x <= xs[i] {
            let f = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            return ys[i - 1] + f * (ys[i] - ys[i - 1]);
        }
    }
    ys[ys.len() - 1]
}

/// High-altitude σ, m/s, at `h_ft` for wind `w20_m_s` at 20 ft: the curve of the
/// W20 level, linear in W20 between the levels (see the module notes).
pub fn high_altitude_sigma_m_s(h_ft: f64, w20_m_s: f64) -> f64 {
    let curve = |i: usize| interp(h_ft, &POE_ALT_FT, &POE_SIGMA_FT_S[i]) * FT;
    let w20_kt = w20_m_s / KT;
    let levels = [0.0, 15.0, 30.0, 45.0];
    let at = |i: usize| if i == 0 { 0.0 } else { curve(i - 1) };
    if w20_kt >= 45.0 {
        return curve(2) * w20_kt / 45.0;
    }
    let i = levels.iter().rposition(|&l| w20_kt >= l).unwrap_or(0);
    let f = (w20_kt - levels[i]) / (levels[i + 1] - levels[i]);
    at(i) + f * (at(i + 1) - at(i))
}

/// Output of one step: gust velocity and angular rates, body axes (FRD).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TurbulenceSample {
    pub vel_b: V3,
    pub rate_b: V3,
}

type M3s = SMatrix<f64, 3, 3>;

/// One third-order channel: a unit-variance second-order Dryden filter (states
/// x1, x2) plus the first-order lag z for the angular rate derived from it.
#[derive(Clone, Debug)]
struct Channel3 {
    phi: M3s,
    chol: M3s,
    x: SVector<f64, 3>,
}

impl Channel3 {
    /// ẋ1 = (n − x1)/T, ẋ2 = (x1 − x2)/T, ż = (y − z)/T_r with
    /// y = √3 x1 + (1 − √3) x2 = (1 + √3 T s)/(1 + T s)² n; n white with
    /// intensity T makes Var(y) = 1.
    fn matrices(t: f64, t_r: f64) -> (M3s, SVector<f64, 3>) {
        let a = 1.0 / t;
        let s3 = 3f64.sqrt();
        let ar = 1.0 / t_r;
        let am = M3s::new(-a, 0.0, 0.0, a, -a, 0.0, ar * s3, ar * (1.0 - s3), -ar);
        (am, SVector::<f64, 3>::new(a, 0.0, 0.0))
    }

    fn discretise(t: f64, t_r: f64, dt: f64) -> (M3s, M3s) {
        let (a, g) = Self::matrices(t, t_r);
        let q = t; // noise intensity for unit output variance
        let gqg = g * g.transpose() * q;
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-a * dt));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(gqg * dt));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(a.transpose() * dt));
        let e = m.exp();
        let phi = e.fixed_view::<3, 3>(3, 3).transpose();
        let qd = phi * e.fixed_view::<3, 3>(0, 3);
        let qd = 0.5 * (qd + qd.transpose());
        (phi, chol3(&qd))
    }

    fn new(t: f64, t_r: f64, dt: f64, rng: &mut StreamRng) -> Self {
        let (phi, chol) = Self::discretise(t, t_r, dt);
        // Stationary covariance by the doubling algorithm P = Σ Φ^k Q Φ^kᵀ.
        let mut p = chol * chol.transpose();
        let mut f = phi;
        for _ in 0..40 {
            p += f * p * f.transpose();
            f = f * f;
        }
        let l = chol3(&(0.5 * (p + p.transpose())));
        let xi = SVector::<f64, 3>::from_fn(|_, _| StandardNormal.sample(rng));
        Self {
            phi,
            chol,
            x: l * xi,
        }
    }

    fn retune(&mut self, t: f64, t_r: f64, dt: f64) {
        let (phi, chol) = Self::discretise(t, t_r, dt);
        self.phi = phi;
        self.chol = chol;
    }

    #[inline]
    fn step(&mut self, rng: &mut StreamRng) {
        let xi = SVector::<f64, 3>::new(
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
        );
        self.x = self.phi * self.x + self.chol * xi;
    }

    /// Unit-variance velocity output y and its high-passed part y − z.
    #[inline]
    fn out(&self) -> (f64, f64) {
        let s3 = 3f64.sqrt();
        let y = s3 * self.x[0] + (1.0 - s3) * self.x[1];
        (y, y - self.x[2])
    }
}

/// Cholesky factor of a symmetric positive semi-definite 3×3 matrix; tiny
/// negative pivots (rounding) are treated as zero.
fn chol3(a: &M3s) -> M3s {
    let mut l = M3s::zeros();
    for j in 0..3 {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        let d = d.max(0.0).sqrt();
        l[(j, j)] = d;
        for i in (j + 1)..3 {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = if d > 0.0 { s / d } else { 0.0 };
        }
    }
    l
}

/// Exact AR(1) unit-variance channel.
#[derive(Clone, Debug)]
struct Channel1 {
    a: f64,
    b: f64,
    x: f64,
}

impl Channel1 {
    fn new(t: f64, dt: f64, rng: &mut StreamRng) -> Self {
        let mut c = Self {
            a: 0.0,
            b: 0.0,
            x: StandardNormal.sample(rng),
        };
        c.retune(t, dt);
        c
    }
    fn retune(&mut self, t: f64, dt: f64) {
        self.a = (-dt / t).exp();
        self.b = (1.0 - self.a * self.a).sqrt();
    }
    #[inline(always)]
    fn step(&mut self, rng: &mut StreamRng) {
        let xi: f64 = StandardNormal.sample(rng);
        self.x = self.a * self.x + self.b * xi;
    }
}

/// The velocity output alone of a v/w channel (no angular rate wanted), as
/// the ARMA(2,1) process with the same autocovariance: one innovation per
/// step instead of the three of the state form [`Channel3`].
///
/// The unit-variance output y = (1 + √3 T s)/(1 + T s)² n (n of intensity T)
/// has the Dryden lateral correlation R(τ) = (1 − τ/(2T)) e^{−τ/T}
/// (MIL-F-8785C §3.7.2.3; Hoblit, *Gust Loads on Aircraft*, 1988, eq. 2.19),
/// so sampled at Δt, with h = Δt/T and p = e^{−h}, γ_k = (1 − k h/2) p^k. The
/// sampled output of a linear system with a double pole p is ARMA(2,1)
/// (Granger & Morris 1976, as [`crate::imu::noise::WhiteAr1`]): z_k = y_k −
/// 2p y_{k−1} + p² y_{k−2} is MA(1) with the autocovariances (from γ_k)
///
/// ```text
/// c0 = 1 − p⁴ + 2h p²,   c1 = −p [(1 − p²) + (h/2)(1 + p²)],
/// c0 + 2c1 = (1 − p)² (1 − p² − h p)        (no cancellation at small h)
/// ```
///
/// matched by e_k + θ e_{k−1}: θ = 2c1/(c0 + √(c0² − 4c1²)) (the invertible
/// root of θ/(1 + θ²) = c1/c0, in the form without cancellation) and
/// σ_e² = c0/(1 + θ²). Gaussian processes with equal autocovariance are equal
/// in law, so this is an exact discretisation of the output, as the
/// Van Loan state form is of the state.
#[derive(Clone, Debug)]
struct Arma21 {
    a1: f64,
    a2: f64,
    theta: f64,
    sigma_e: f64,
    /// y_{k}, y_{k−1}, e_{k} (the newest output first).
    y1: f64,
    y2: f64,
    e1: f64,
}

impl Arma21 {
    /// (p, θ, σ_e) at h = Δt/T.
    fn coefficients(t: f64, dt: f64) -> (f64, f64, f64) {
        let h = dt / t;
        let p = (-h).exp();
        let p2 = p * p;
        let one_minus_p = -(-h).exp_m1();
        let one_minus_p2 = -(-2.0 * h).exp_m1();
        let c0 = -(-4.0 * h).exp_m1() + 2.0 * h * p2;
        let c1 = -p * (one_minus_p2 + 0.5 * h * (1.0 + p2));
        let c0_plus = one_minus_p * one_minus_p * (one_minus_p2 - h * p);
        let c0_minus = c0 - 2.0 * c1;
        let theta = 2.0 * c1 / (c0 + (c0_plus * c0_minus).sqrt());
        let sigma_e = (c0 / (1.0 + theta * theta)).sqrt();
        (p, theta, sigma_e)
    }

    /// Started from the stationary law of (y_{−1}, y_{−2}, e_{−1}):
    /// Var y = 1, Cov(y_{−1}, y_{−2}) = γ1, Cov(y_{−1}, e_{−1}) = σ_e²,
    /// Cov(y_{−2}, e_{−1}) = 0.
    fn new(t: f64, dt: f64, rng: &mut StreamRng) -> Self {
        let mut c = Self {
            a1: 0.0,
            a2: 0.0,
            theta: 0.0,
            sigma_e: 0.0,
            y1: 0.0,
            y2: 0.0,
            e1: 0.0,
        };
        c.retune(t, dt);
        let p = 0.5 * c.a1; // exact: a1 = 2p
        let g1 = p * (1.0 - 0.5 * dt / t);
        let s2 = c.sigma_e * c.sigma_e;
        let cov = M3s::new(1.0, g1, s2, g1, 1.0, 0.0, s2, 0.0, s2);
        let xi = SVector::<f64, 3>::from_fn(|_, _| StandardNormal.sample(rng));
        let s = chol3(&cov) * xi;
        c.y1 = s[0];
        c.y2 = s[1];
        c.e1 = s[2];
        c
    }

    fn retune(&mut self, t: f64, dt: f64) {
        let (p, theta, sigma_e) = Self::coefficients(t, dt);
        self.a1 = 2.0 * p;
        self.a2 = -p * p;
        self.theta = theta;
        self.sigma_e = sigma_e;
    }

    #[inline]
    fn step(&mut self, rng: &mut StreamRng) {
        let xi: f64 = StandardNormal.sample(rng);
        let e = self.sigma_e * xi;
        let y = self.a1 * self.y1 + self.a2 * self.y2 + (e + self.theta * self.e1);
        self.y2 = self.y1;
        self.y1 = y;
        self.e1 = e;
    }
}

/// A v or w channel: the full state (velocity and the angular rate derived
/// from it) when the angular components are generated, else the velocity
/// output alone (one random draw a step instead of three).
#[derive(Clone, Debug)]
enum Lateral {
    State(Channel3),
    Output(Arma21),
}

impl Lateral {
    fn new(angular: bool, t: f64, t_r: f64, dt: f64, rng: &mut StreamRng) -> Self {
        if angular {
            Self::State(Channel3::new(t, t_r, dt, rng))
        } else {
            Self::Output(Arma21::new(t, dt, rng))
        }
    }

    fn retune(&mut self, t: f64, t_r: f64, dt: f64) {
        match self {
            Self::State(c) => c.retune(t, t_r, dt),
            Self::Output(c) => c.retune(t, dt),
        }
    }

    #[inline(always)]
    fn step(&mut self, rng: &mut StreamRng) {
        match self {
            Self::State(c) => c.step(rng),
            Self::Output(c) => c.step(rng),
        }
    }

    /// Unit-variance velocity output y and its high-passed part y − z (the
    /// latter only in the state form; 0 otherwise, where nothing reads it).
    #[inline]
    fn out(&self) -> (f64, f64) {
        match self {
            Self::State(c) => c.out(),
            Self::Output(c) => (c.y1, 0.0),
        }
    }
}

/// The Dryden gust generator. A plain struct with a `step` method.
#[derive(Clone, Debug)]
pub struct Dryden {
    w20_m_s: f64,
    wingspan_m: f64,
    dt_s: f64,
    angular: bool,
    params: DrydenParams,
    v_tuned: f64,
    sigma_p: f64,
    u: Channel1,
    p: Channel1,
    v: Lateral,
    w: Lateral,
    rng_u: StreamRng,
    rng_v: StreamRng,
    rng_w: StreamRng,
    rng_p: StreamRng,
    since_retune: u32,
}

impl Dryden {
    /// A generator for height `agl_m` and airspeed `airspeed_m_s` (initial tuning),
    /// step `dt_s`; random streams `wind.dryden.{u,v,w,p}` of (seed, run).
    pub fn new(
        cfg: &TurbulenceConfig,
        wingspan_m: f64,
        dt_s: f64,
        agl_m: f64,
        airspeed_m_s: f64,
        seed: u64,
        run: u64,
    ) -> Self {
        let w20 = cfg.w20();
        let params = DrydenParams::at_height(agl_m, w20);
        let v = airspeed_m_s.max(5.0);
        let mut rng_u = rng::stream(seed, run, "wind.dryden.u");
        let mut rng_v = rng::stream(seed, run, "wind.dryden.v");
        let mut rng_w = rng::stream(seed, run, "wind.dryden.w");
        let mut rng_p = rng::stream(seed, run, "wind.dryden.p");
        let (tu, tv, tw, tp, tq, tr) = Self::time_constants(&params, wingspan_m, v);
        Self {
            w20_m_s: w20,
            wingspan_m,
            dt_s,
            angular: cfg.angular,
            params,
            v_tuned: v,
            sigma_p: params.sigma_p_rad_s(wingspan_m),
            u: Channel1::new(tu, dt_s, &mut rng_u),
            p: Channel1::new(tp, dt_s, &mut rng_p),
            v: Lateral::new(cfg.angular, tv, tr, dt_s, &mut rng_v),
            w: Lateral::new(cfg.angular, tw, tq, dt_s, &mut rng_w),
            rng_u,
            rng_v,
            rng_w,
            rng_p,
            since_retune: 0,
        }
    }

    fn time_constants(p: &DrydenParams, b: f64, v: f64) -> (f64, f64, f64, f64, f64, f64) {
        let pi = std::f64::consts::PI;
        (
            p.l_u_m / v,
            p.l_v_m / v,
            p.l_w_m / v,
            4.0 * b / (pi * v),
            4.0 * b / (pi * v),
            3.0 * b / (pi * v),
        )
    }

    pub fn params(&self) -> DrydenParams {
        self.params
    }
    pub fn sigma_p_rad_s(&self) -> f64 {
        self.sigma_p
    }
    pub fn tuned_airspeed_m_s(&self) -> f64 {
        self.v_tuned
    }

    fn maybe_retune(&mut self, agl_m: f64, airspeed_m_s: f64) {
        let np = DrydenParams::at_height(agl_m, self.w20_m_s);
        let v = airspeed_m_s.max(5.0);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let sigma_moved = |a: f64, b: f64| (a - b).abs() > 0.01 * b.max(1e-9);
        if rel(np.l_w_m, self.params.l_w_m) > 0.01
            || rel(np.l_u_m, self.params.l_u_m) > 0.01
            || sigma_moved(np.sigma_w_m_s, self.params.sigma_w_m_s)
            || sigma_moved(np.sigma_u_m_s, self.params.sigma_u_m_s)
            || rel(v, self.v_tuned) > 0.01
        {
            let (tu, tv, tw, tp, tq, tr) = Self::time_constants(&np, self.wingspan_m, v);
            self.u.retune(tu, self.dt_s);
            self.p.retune(tp, self.dt_s);
            self.v.retune(tv, tr, self.dt_s);
            self.w.retune(tw, tq, self.dt_s);
            self.params = np;
            self.v_tuned = v;
            self.sigma_p = np.sigma_p_rad_s(self.wingspan_m);
        }
    }

    /// Advance one step and return the gusts at the new time.
    #[inline]
    pub fn step(&mut self, agl_m: f64, airspeed_m_s: f64) -> TurbulenceSample {
        self.since_retune += 1;
        if self.since_retune >= RETUNE_STEPS {
            self.since_retune = 0;
            self.maybe_retune(agl_m, airspeed_m_s);
        }
        self.u.step(&mut self.rng_u);
        self.v.step(&mut self.rng_v);
        self.w.step(&mut self.rng_w);
        if self.angular {
            self.p.step(&mut self.rng_p);
        }
        self.sample()
    }

    /// `n` steps at constant height and airspeed (a test signal for spectra).
    pub fn series(&mut self, n: usize, agl_m: f64, airspeed_m_s: f64) -> Vec<TurbulenceSample> {
        (0..n).map(|_| self.step(agl_m, airspeed_m_s)).collect()
    }

    /// Current gusts without advancing.
    #[inline]
    pub fn sample(&self) -> TurbulenceSample {
        let pr = &self.params;
        let (yv, hv) = self.v.out();
        let (yw, hw) = self.w.out();
        let vel_b = V3::new(
            pr.sigma_u_m_s * self.u.x,
            pr.sigma_v_m_s * yv,
            pr.sigma_w_m_s * yw,
        );
        let rate_b = if self.angular {
            let pi = std::f64::consts::PI;
            let v = self.v_tuned;
            let b = self.wingspan_m;
            let tq = 4.0 * b / (pi * v);
            let tr = 3.0 * b / (pi * v);
            V3::new(
                self.sigma_p * self.p.x,
                pr.sigma_w_m_s * hw / (v * tq),
                -pr.sigma_v_m_s * hv / (v * tr),
            )
        } else {
            V3::zeros()
        };
        TurbulenceSample { vel_b, rate_b }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel3_stationary_unit_variance() {
        // The discrete stationary covariance of y must be 1 (continuous Lyapunov
        // solution Var(y) = q a = 1 for q = T), independent of Δt.
        let mut rng = rng::stream(1, 0, "t");
        for dt in [0.001, 0.01, 0.1] {
            let c = Channel3::new(4.0, 0.15, dt, &mut rng);
            let mut p = c.chol * c.chol.transpose();
            let mut f = c.phi;
            for _ in 0..40 {
                p += f * p * f.transpose();
                f = f * f;
            }
            let s3 = 3f64.sqrt();
            let h = nalgebra::RowVector3::new(s3, 1.0 - s3, 0.0);
            let var = (h * p * h.transpose())[(0, 0)];
            assert!((var - 1.0).abs() < 1e-9, "dt {dt}: {var}");
        }
    }

    /// Stationary covariance of x⁺ = F x + w, Cov w = Q, by doubling.
    fn stationary(f: &M3s, q: &M3s) -> M3s {
        let (mut p, mut f) = (*q, *f);
        for _ in 0..48 {
            p += f * p * f.transpose();
            f = f * f;
        }
        p
    }

    #[test]
    fn arma21_has_the_autocovariance_of_the_state_form() {
        // Reference 1: the Van Loan state form (Channel3), γ_k = H Φ^k P Hᵀ.
        // Reference 2: the Dryden lateral correlation (1 − τ/2T) e^{−τ/T}
        // (MIL-F-8785C; Hoblit 1988 eq. 2.19) at τ = kΔt.
        // h = Δt/T from the thesis cruise (T ≈ 21 s at 100 Hz) to Δt > T.
        let mut rng = rng::stream(1, 0, "t");
        let s3 = 3f64.sqrt();
        let hrow = nalgebra::RowVector3::new(s3, 1.0 - s3, 0.0);
        for (t, dt) in [
            (21.0, 0.01),
            (16.0, 0.01),
            (1.0, 0.01),
            (0.3, 0.1),
            (0.05, 0.1),
        ] {
            let c3 = Channel3::new(t, 0.2, dt, &mut rng);
            let p3 = stationary(&c3.phi, &(c3.chol * c3.chol.transpose()));
            let a = Arma21::new(t, dt, &mut rng);
            // The ARMA's own autocovariance from its MA(∞) weights
            // ψ_j = (j + 1)p^j + θ j p^{j−1} = p^j (1 + α j), α = 1 + θ/p:
            // γ_k = σ_e² p^k [(1 + αk) S0 + α(2 + αk) S1 + α² S2] with
            // S_m = Σ j^m q^j, q = p² (closed forms of the geometric sums).
            let p = 0.5 * a.a1;
            let alpha = 1.0 + a.theta / p;
            let q = p * p;
            let (s0, s1, s2) = (
                1.0 / (1.0 - q),
                q / (1.0 - q).powi(2),
                q * (1.0 + q) / (1.0 - q).powi(3),
            );
            let h = dt / t;
            let mut phik = M3s::identity();
            for k in 0..=400usize {
                let kf = k as f64;
                let state = (hrow * phik * p3 * hrow.transpose())[(0, 0)];
                let arma = a.sigma_e.powi(2)
                    * p.powi(k as i32)
                    * ((1.0 + alpha * kf) * s0
                        + alpha * (2.0 + alpha * kf) * s1
                        + alpha * alpha * s2);
                let exact = (1.0 - 0.5 * kf * h) * (-kf * h).exp();
                assert!(
                    (arma - state).abs() < 1e-9,
                    "T {t} dt {dt} lag {k}: {arma} vs {state}"
                );
                assert!(
                    (arma - exact).abs() < 1e-9,
                    "T {t} dt {dt} lag {k}: {arma} vs {exact}"
                );
                phik *= c3.phi;
            }
            // The start is drawn from the stationary law: E y = 0, and the
            // innovation is invertible.
            assert!(a.theta.abs() < 1.0 && a.sigma_e > 0.0);
        }
    }

    #[test]
    fn velocity_only_series_has_the_dryden_variance_and_correlation() {
        // A statistical check of the generated ARMA(2,1) output against
        // γ(τ) = σ² (1 − τ/2T) e^{−τ/T} (MIL-F-8785C lateral spectrum):
        // T = 0.5 s at 100 Hz, 2^21 samples ≈ 21 000 correlation times. The
        // standard error of a sample autocovariance of this process is about
        // √(2T/N Δt)·σ² ≈ 0.007σ²; the bounds are 5 of those.
        let cfg = TurbulenceConfig {
            severity: Severity::Moderate,
            w20_m_s: None,
            angular: false,
        };
        let v = 20.0;
        let agl = 10.0; // L_w = h = 10 m, T_w = L_w/V = 0.5 s
        let mut d = Dryden::new(&cfg, 2.9, 0.01, agl, v, 3, 0);
        let pr = d.params();
        let tw = pr.l_w_m / v;
        let n = 1 << 21;
        let w: Vec<f64> = d.series(n, agl, v).iter().map(|s| s.vel_b.z).collect();
        let var = pr.sigma_w_m_s.powi(2);
        let se = (2.0 * tw / (n as f64 * 0.01)).sqrt() * var;
        let mean = w.iter().sum::<f64>() / n as f64;
        for lag in [0usize, 10, 25, 50, 100, 200] {
            let c = w[..n - lag]
                .iter()
                .zip(&w[lag..])
                .map(|(a, b)| (a - mean) * (b - mean))
                .sum::<f64>()
                / (n - lag) as f64;
            let tau = lag as f64 * 0.01;
            let want = var * (1.0 - tau / (2.0 * tw)) * (-tau / tw).exp();
            assert!(
                (c - want).abs() < 5.0 * se,
                "lag {lag}: {c} vs {want} (se {se})"
            );
        }
        // No angular components without `angular`.
        assert_eq!(d.sample().rate_b, V3::zeros());
    }

    #[test]
    fn exceedance_table_at_its_points_and_between_levels() {
        // MIL-F-8785C Fig. 7 (JSBSim POE_Table): moderate 10.6 ft/s at 3750 ft,
        // severe 23.6 ft/s at 7500 ft, light 6.9 ft/s at 1750 ft.
        let m = DrydenParams::high_altitude(3750.0 * FT, Severity::Moderate.w20_m_s());
        assert!((m.sigma_w_m_s - 10.6 * FT).abs() < 1e-12);
        assert!((m.l_u_m - 1750.0 * FT).abs() < 1e-12 && m.l_w_m == m.l_u_m);
        let s = high_altitude_sigma_m_s(7500.0, Severity::Severe.w20_m_s());
        assert!((s - 23.6 * FT).abs() < 1e-12);
        let l = high_altitude_sigma_m_s(1750.0, Severity::Light.w20_m_s());
        assert!((l - 6.9 * FT).abs() < 1e-12);
        // Halfway between light and moderate in W20 (22.5 kt): mean of the curves.
        let mid = high_altitude_sigma_m_s(3750.0, 22.5 * KT);
        assert!((mid - 0.5 * (7.4 + 10.6) * FT).abs() < 1e-12);
        assert_eq!(high_altitude_sigma_m_s(3750.0, 0.0), 0.0);
    }

    #[test]
    fn transition_is_linear_between_1000_and_2000_ft() {
        // MATLAB Dryden block / JSBSim: σ and L linear in h between the
        // low-altitude values at 1000 ft and the high-altitude ones at 2000 ft.
        let w20 = Severity::Moderate.w20_m_s();
        let lo = DrydenParams::low_altitude(1000.0 * FT, w20);
        let hi = DrydenParams::high_altitude(2000.0 * FT, w20);
        for f in [0.0, 0.25, 0.5, 0.9, 1.0] {
            let p = DrydenParams::at_height((1000.0 + 1000.0 * f) * FT, w20);
            let want = |a: f64, b: f64| a + f * (b - a);
            assert!((p.sigma_u_m_s - want(lo.sigma_u_m_s, hi.sigma_u_m_s)).abs() < 1e-12);
            assert!((p.sigma_w_m_s - want(lo.sigma_w_m_s, hi.sigma_w_m_s)).abs() < 1e-12);
            assert!((p.l_u_m - want(lo.l_u_m, hi.l_u_m)).abs() < 1e-9);
            assert!((p.l_w_m - want(lo.l_w_m, hi.l_w_m)).abs() < 1e-9);
        }
        // Below 1000 ft the low-altitude model unchanged.
        assert_eq!(
            DrydenParams::at_height(200.0, w20),
            DrydenParams::low_altitude(200.0, w20)
        );
        // Moderate at 2000 ft: 9.6 + (2000 − 1750)/(3750 − 1750)·(10.6 − 9.6) ft/s.
        assert!((hi.sigma_w_m_s - 9.725 * FT).abs() < 1e-12);
    }

    #[test]
    fn low_altitude_formulas() {
        // h = 1000 ft: 0.177 + 0.823 = 1 → L_u = L_v = L_w = 1000 ft, σ_u = σ_w.
        let p = DrydenParams::low_altitude(1000.0 * FT, 10.0);
        assert!((p.l_u_m - 304.8).abs() < 1e-9 && (p.l_w_m - 304.8).abs() < 1e-9);
        assert!((p.sigma_u_m_s - 1.0).abs() < 1e-12 && (p.sigma_w_m_s - 1.0).abs() < 1e-12);
    }
}
