//! IMU noise of one sensor triad as the error model sees it: white noise,
//! bias random walk and first-order Gauss–Markov (exponentially correlated)
//! bias terms, each with a per-axis power spectral density.
//!
//! Mapping from the simulated IMU (`imu::TriadParams`):
//! - white-noise density N (ARW / VRW, unit·√s) → white PSD N² on the rate
//!   (IEEE Std 952 Annex C: σ²_ADEV(τ) = N²/τ);
//! - random-walk coefficient K (unit/√s) → bias random-walk PSD K²;
//! - bias-instability bank (`imu::noise::FlickerBank`: Gauss–Markov processes at
//!   τ/20, τ, 20τ with variances σ²·(1.2, 1, 1.2), σ = 0.664·B/0.692) → the
//!   same three Gauss–Markov triads, so the model matches the simulation exactly;
//! - single Gauss–Markov (σ, τ) → one Gauss–Markov triad (ẋ = −x/τ + w,
//!   PSD of w = 2σ²/τ, Groves 2nd ed. §B.4.3);
//! - the seed's AR(1) v(n) = C·χ(n) + d·v(n−1) at the IMU interval Δt: a
//!   Gauss–Markov process with τ = −Δt/ln d and σ² = C²/(1 − d²) when it is
//!   correlated over more than one sample (d ≥ e⁻¹); otherwise (the thesis:
//!   d = 0.00187) it is white at every time scale the error model resolves and
//!   enters the white PSD with its zero-frequency density Δt·C²/(1 − d)²
//!   (spectrum of an AR(1): Δt·C²/|1 − d e^{−iωΔt}|², Box & Jenkins §3.2).
//!
//! Constant bias, turn-on bias and scale factor are not noise: they are
//! initial covariances of the bias and scale-factor states (see `Source`).

use crate::imu::noise::{
    FLICKER_EDGE_WEIGHT, FLICKER_FLOOR_PER_B, FLICKER_FLOOR_PER_SIGMA, FLICKER_TAU_RATIO,
};
use crate::imu::TriadParams;

/// One Gauss–Markov triad: per-axis standard deviation and correlation time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkovTriad {
    pub sigma: [f64; 3],
    pub tau_s: [f64; 3],
}

impl MarkovTriad {
    /// PSD of the driving white noise, 2σ²/τ per axis.
    pub fn drive_psd(&self) -> [f64; 3] {
        std::array::from_fn(|i| 2.0 * self.sigma[i] * self.sigma[i] / self.tau_s[i])
    }
}

/// The noise of one triad (gyro: rad/s based; accelerometer: m/s² based).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SensorNoise {
    /// White-noise PSD on the rate, (unit)²·s (N² of ARW / VRW).
    pub white_psd: [f64; 3],
    /// PSD of the bias random walk, (unit)²/s (K²).
    pub bias_rw_psd: [f64; 3],
    /// Gauss–Markov bias terms, one triad of augmented states each.
    pub markov: Vec<MarkovTriad>,
}

/// AR(1) coefficients (C, d) at interval `dt` as a Gauss–Markov triad axis
/// (σ, τ), or `None` when it is white (d < e⁻¹).
pub fn ar1_as_markov(c: f64, d: f64, dt: f64) -> Option<(f64, f64)> {
    if c == 0.0 || d < (-1.0f64).exp() {
        return None;
    }
    Some((c / (1.0 - d * d).sqrt(), -dt / d.ln()))
}

/// Zero-frequency PSD of the AR(1) (C, d) sampled at `dt`: Δt·C²/(1 − d)².
pub fn ar1_white_psd(c: f64, d: f64, dt: f64) -> f64 {
    dt * c * c / ((1.0 - d) * (1.0 - d))
}

impl SensorNoise {
    /// From one triad of the IMU configuration, for IMU sample interval `imu_dt_s`.
    pub fn from_triad(p: &TriadParams, imu_dt_s: f64) -> Self {
        let mut white_psd: [f64; 3] = std::array::from_fn(|i| p.white_density[i].powi(2));
        let bias_rw_psd = std::array::from_fn(|i| p.random_walk[i].powi(2));
        let mut markov = Vec::new();
        if p.bias_instability.iter().any(|&b| b > 0.0) {
            let sigma: [f64; 3] = std::array::from_fn(|i| {
                FLICKER_FLOOR_PER_B * p.bias_instability[i] / FLICKER_FLOOR_PER_SIGMA
            });
            let w = FLICKER_EDGE_WEIGHT.sqrt();
            for (scale, weight) in [
                (1.0 / FLICKER_TAU_RATIO, w),
                (1.0, 1.0),
                (FLICKER_TAU_RATIO, w),
            ] {
                markov.push(MarkovTriad {
                    sigma: std::array::from_fn(|i| sigma[i] * weight),
                    tau_s: std::array::from_fn(|i| p.bias_instability_tau[i] * scale),
                });
            }
        }
        if p.gm_sigma.iter().any(|&s| s > 0.0) {
            markov.push(MarkovTriad {
                sigma: p.gm_sigma,
                tau_s: std::array::from_fn(|i| if p.gm_tau[i] > 0.0 { p.gm_tau[i] } else { 1.0 }),
            });
        }
        let ar1: [_; 3] = std::array::from_fn(|i| p.ar1(i, imu_dt_s));
        if ar1
            .iter()
            .any(|a| ar1_as_markov(a.c, a.d, imu_dt_s).is_some())
        {
            let m: [(f64, f64); 3] = std::array::from_fn(|i| {
                ar1_as_markov(ar1[i].c, ar1[i].d, imu_dt_s).unwrap_or((0.0, 1.0))
            });
            markov.push(MarkovTriad {
                sigma: m.map(|x| x.0),
                tau_s: m.map(|x| x.1),
            });
        }
        for i in 0..3 {
            if ar1_as_markov(ar1[i].c, ar1[i].d, imu_dt_s).is_none() {
                white_psd[i] += ar1_white_psd(ar1[i].c, ar1[i].d, imu_dt_s);
            }
        }
        Self {
            white_psd,
            bias_rw_psd,
            markov,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::imu::ImuConfig;

    #[test]
    fn ar1_white_psd_is_the_long_run_variance_rate() {
        // Var(Σ_{k<n} v_k Δt) = Δt² Σ_{i,j} σ² d^{|i−j|} (AR(1) autocovariance),
        // which grows as n Δt·q with q = Δt C²/(1 − d)² for n ≫ 1/(1 − d).
        let (c, d, dt): (f64, f64, f64) = (0.003, 0.3, 0.01);
        let s2 = c * c / (1.0 - d * d);
        let n = 100_000usize;
        let mut acf_sum = 1.0;
        for lag in 1..200 {
            acf_sum += 2.0 * (1.0 - lag as f64 / n as f64) * d.powi(lag);
        }
        let var = dt * dt * n as f64 * s2 * acf_sum;
        let q = ar1_white_psd(c, d, dt);
        assert!((var / (n as f64 * dt * q) - 1.0).abs() < 1e-4);
        assert!(ar1_as_markov(c, d, dt).is_none());
        let (sigma, tau) = ar1_as_markov(c, 0.9, dt).unwrap();
        assert!((sigma - c / (1.0 - 0.81f64).sqrt()).abs() < 1e-15);
        assert!((tau - (-dt / 0.9f64.ln())).abs() < 1e-15);
    }

    #[test]
    fn presets_map_to_the_expected_terms() {
        let dt = 0.01;
        // Thesis: white AR(1) (d = 0.00187) folded into the white PSD, no Markov.
        let p = ImuConfig::preset("thesis").unwrap().params("imu").unwrap();
        let g = SensorNoise::from_triad(&p.gyro, dt);
        assert!(g.markov.is_empty());
        let want = ar1_white_psd(0.00057, 0.00187, dt);
        assert!((g.white_psd[0] / want - 1.0).abs() < 1e-12);
        // Tactical: the bias-instability bank as three triads at τ/20, τ, 20τ
        // whose variances are those of noise::FlickerBank.
        let p = ImuConfig::preset("tactical")
            .unwrap()
            .params("imu")
            .unwrap();
        let g = SensorNoise::from_triad(&p.gyro, dt);
        assert_eq!(g.markov.len(), 3);
        let tau = p.gyro.bias_instability_tau[0];
        assert_eq!(
            g.markov.iter().map(|m| m.tau_s[0]).collect::<Vec<_>>(),
            [tau / 20.0, tau, tau * 20.0]
        );
        let s = FLICKER_FLOOR_PER_B * p.gyro.bias_instability[0] / FLICKER_FLOOR_PER_SIGMA;
        let total: f64 = g.markov.iter().map(|m| m.sigma[0].powi(2)).sum();
        assert!((total / (s * s * 3.4) - 1.0).abs() < 1e-12);
        assert!((g.white_psd[0] / p.gyro.white_density[0].powi(2) - 1.0).abs() < 1e-12);
        assert!((g.bias_rw_psd[0] / p.gyro.random_walk[0].powi(2) - 1.0).abs() < 1e-12);
    }
}
