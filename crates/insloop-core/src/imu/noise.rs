//! Noise processes of one sensor axis, each a plain struct with a `step`
//! method that owns its own named random stream (DESIGN.md §3).
//!
//! All are exact discretisations at the sample interval Δt:
//! - white rate noise of density N: σ = N/√Δt per rate sample (its integral
//!   over Δt has σ = N·√Δt, the increment form) — IEEE Std 952 Annex C;
//! - first-order Gauss–Markov b(k+1) = φ·b(k) + σ√(1−φ²)·w, φ = exp(−Δt/τ)
//!   (Groves 2nd ed. §B.4.3), started from its stationary distribution;
//! - random walk b(k+1) = b(k) + K√Δt·w, started at zero;
//! - the seed's AR(1) v(n) = C·χ(n) + d·v(n−1), started stationary
//!   (variance C²/(1−d²)).

use rand_distr::{Distribution, StandardNormal};

use crate::attitude::V3;
use crate::rng::{stream, StreamRng};

#[inline]
fn gauss(rng: &mut StreamRng) -> f64 {
    StandardNormal.sample(rng)
}

/// White noise with a fixed standard deviation per sample.
#[derive(Clone, Debug)]
pub struct White {
    pub sigma: f64,
    rng: StreamRng,
}

impl White {
    pub fn new(sigma: f64, rng: StreamRng) -> Self {
        Self { sigma, rng }
    }
    #[inline]
    pub fn step(&mut self) -> f64 {
        self.sigma * gauss(&mut self.rng)
    }
}

/// First-order Gauss–Markov process (exponentially correlated), which is also
/// the seed's AR(1) with d = φ and C = σ√(1−φ²).
#[derive(Clone, Debug)]
pub struct GaussMarkov {
    /// One-step correlation φ (the seed's d).
    pub phi: f64,
    /// Driving standard deviation (the seed's C).
    pub drive: f64,
    state: f64,
    rng: StreamRng,
}

impl GaussMarkov {
    /// From the seed's (C, d): v(n) = C·χ(n) + d·v(n−1).
    pub fn from_ar1(c: f64, d: f64, mut rng: StreamRng) -> Self {
        let sigma = c / (1.0 - d * d).sqrt();
        let state = sigma * gauss(&mut rng);
        Self {
            phi: d,
            drive: c,
            state,
            rng,
        }
    }
    /// From a standard deviation σ and correlation time τ at step Δt.
    pub fn from_sigma_tau(sigma: f64, tau: f64, dt: f64, rng: StreamRng) -> Self {
        let phi = (-dt / tau).exp();
        Self::from_ar1(sigma * (1.0 - phi * phi).sqrt(), phi, rng)
    }
    /// The value at the current sample, then advance.
    #[inline]
    pub fn step(&mut self) -> f64 {
        let v = self.phi * self.state + self.drive * gauss(&mut self.rng);
        self.state = v;
        v
    }
}

/// White noise (σ_w) plus the seed's AR(1) (C, d) on the same axis, generated
/// as the ARMA(1,1) process with the same autocovariance and one innovation
/// per sample instead of two (Granger & Morris 1976, JRSS A 139(2): the sum
/// of an AR(1) and independent white noise is ARMA(1,1)). Gaussian processes
/// with equal autocovariance are equal in law, so this is exact:
/// y(n) = d·y(n−1) + e(n) + θ·e(n−1), where z(n) = y(n) − d·y(n−1) has
/// c0 = σ_w²(1+d²) + C², c1 = −d·σ_w², matched by the MA(1) e(n) + θe(n−1):
/// θ/(1+θ²) = c1/c0 (invertible root), σ_e² = c0/(1+θ²).
#[derive(Clone, Debug)]
pub struct WhiteAr1 {
    d: f64,
    theta: f64,
    sigma_e: f64,
    y: f64,
    e: f64,
    rng: StreamRng,
}

impl WhiteAr1 {
    pub fn new(sigma_w: f64, c: f64, d: f64, mut rng: StreamRng) -> Self {
        let c0 = sigma_w * sigma_w * (1.0 + d * d) + c * c;
        let c1 = -d * sigma_w * sigma_w;
        let rho = c1 / c0;
        let theta = if rho == 0.0 {
            0.0
        } else {
            (1.0 - (1.0 - 4.0 * rho * rho).sqrt()) / (2.0 * rho)
        };
        let sigma_e = (c0 / (1.0 + theta * theta)).sqrt();
        // Stationary start: y − e is independent of e, with variance γ0 − σ_e².
        let gamma0 = sigma_w * sigma_w + c * c / (1.0 - d * d);
        let e = sigma_e * gauss(&mut rng);
        let y = e + (gamma0 - sigma_e * sigma_e).max(0.0).sqrt() * gauss(&mut rng);
        Self {
            d,
            theta,
            sigma_e,
            y,
            e,
            rng,
        }
    }
    #[inline]
    pub fn step(&mut self) -> f64 {
        let e = self.sigma_e * gauss(&mut self.rng);
        let y = self.d * self.y + e + self.theta * self.e;
        self.y = y;
        self.e = e;
        y
    }
}

/// Random walk (rate random walk / acceleration random walk).
#[derive(Clone, Debug)]
pub struct RandomWalk {
    pub step_sigma: f64,
    state: f64,
    rng: StreamRng,
}

impl RandomWalk {
    pub fn new(k: f64, dt: f64, rng: StreamRng) -> Self {
        Self {
            step_sigma: k * dt.sqrt(),
            state: 0.0,
            rng,
        }
    }
    #[inline]
    pub fn step(&mut self) -> f64 {
        let v = self.state;
        self.state += self.step_sigma * gauss(&mut self.rng);
        v
    }
}

/// Bank of three Gauss–Markov processes approximating flicker (1/f) bias
/// noise, so that a datasheet bias-instability figure B produces the flat
/// Allan floor 0.664·B of IEEE Std 952 Annex C (floor = B·√(2 ln2/π)).
///
/// Correlation times τ/20, τ, 20τ with variances σ²·(1.2, 1, 1.2). The sum's
/// Allan deviation is flat within ±5 % for averaging times 0.05τ … 69τ at the
/// level 0.692·σ (computed from the exact Gauss–Markov Allan variance,
/// σ²_A(T) = (2σ²τ/T)[1 − (τ/2T)(3 − 4e^(−T/τ) + e^(−2T/τ))], IEEE Std 952
/// eq. C.23, by `scripts/flicker_bank.py`), hence σ = 0.664·B/0.692.
/// Sums of Lorentzians with log-spaced corners are the classic 1/f
/// synthesis (Keshner 1982, Proc. IEEE 70(3)).
#[derive(Clone, Debug)]
pub struct FlickerBank {
    parts: [GaussMarkov; 3],
}

/// Allan-deviation floor of the bank per unit σ (geometric middle of the
/// ±5 % band).
pub const FLICKER_FLOOR_PER_SIGMA: f64 = 0.692;
/// Ratio of neighbouring correlation times in the bank.
pub const FLICKER_TAU_RATIO: f64 = 20.0;
/// Variance weight of the two outer processes.
pub const FLICKER_EDGE_WEIGHT: f64 = 1.2;
/// Allan floor of flicker noise per unit bias-instability figure,
/// √(2 ln 2/π) (IEEE Std 952 Table C.1).
pub const FLICKER_FLOOR_PER_B: f64 = 0.664_282_636;

impl FlickerBank {
    /// `b`: datasheet bias instability; `tau`: centre correlation time, s.
    /// `seed, run, name`: the three processes use streams `name.0/1/2`.
    pub fn new(b: f64, tau: f64, dt: f64, seed: u64, run: u64, name: &str) -> Self {
        let sigma = FLICKER_FLOOR_PER_B * b / FLICKER_FLOOR_PER_SIGMA;
        let s_edge = sigma * FLICKER_EDGE_WEIGHT.sqrt();
        let mk = |j: usize, s: f64, t: f64| {
            GaussMarkov::from_sigma_tau(s, t, dt, stream(seed, run, &format!("{name}.{j}")))
        };
        Self {
            parts: [
                mk(0, s_edge, tau / FLICKER_TAU_RATIO),
                mk(1, sigma, tau),
                mk(2, s_edge, tau * FLICKER_TAU_RATIO),
            ],
        }
    }
    #[inline]
    pub fn step(&mut self) -> f64 {
        self.parts[0].step() + self.parts[1].step() + self.parts[2].step()
    }
}

/// The slowly varying terms of one axis (bias instability, Gauss–Markov,
/// random walk), advanced every `every` samples at their own exact
/// discretisation over `every`·Δt and held in between. The hold interval is
/// at most 0.1 s and at most 1/20 of the shortest correlation time, so the
/// hold changes the Allan deviation only at averaging times where white noise
/// dominates it by orders of magnitude — and it cuts the random draws per
/// sample from 7 to about 1.5 (the cost of the model is its Gaussian draws).
#[derive(Clone, Debug, Default)]
pub struct SlowNoise {
    pub flicker: Option<FlickerBank>,
    pub gm: Option<GaussMarkov>,
    pub rw: Option<RandomWalk>,
    every: u32,
    count: u32,
    value: f64,
}

/// Longest hold of the slow terms, s.
pub const SLOW_HOLD_MAX_S: f64 = 0.1;

impl SlowNoise {
    /// The hold (in samples) for sample interval `dt` and shortest
    /// correlation time `tau_min` of the slow terms on this axis.
    pub fn hold_samples(dt: f64, tau_min: f64) -> u32 {
        let h = SLOW_HOLD_MAX_S.min(tau_min / 20.0);
        ((h / dt).floor() as u32).max(1)
    }
    pub fn new(every: u32) -> Self {
        Self {
            every: every.max(1),
            ..Self::default()
        }
    }
    /// Whether any slow term is on (so `step` is worth calling).
    pub fn is_on(&self) -> bool {
        self.flicker.is_some() || self.gm.is_some() || self.rw.is_some()
    }
    #[inline]
    pub fn step(&mut self) -> f64 {
        if self.count == 0 {
            let mut v = 0.0;
            if let Some(p) = &mut self.flicker {
                v += p.step();
            }
            if let Some(p) = &mut self.gm {
                v += p.step();
            }
            if let Some(p) = &mut self.rw {
                v += p.step();
            }
            self.value = v;
        }
        self.count += 1;
        if self.count >= self.every {
            self.count = 0;
        }
        self.value
    }
}

/// The per-sample term of one axis: at most one of white noise, the seed's
/// AR(1), or both as one ARMA(1,1) stream.
#[derive(Clone, Debug, Default)]
pub enum FastNoise {
    #[default]
    None,
    White(White),
    Ar1(GaussMarkov),
    WhiteAr1(WhiteAr1),
}

/// All noise of one axis, in rate units (rad/s or m/s²). Terms that are
/// switched off draw nothing, so switching one term does not change another
/// (except that white noise and AR(1) together share one ARMA stream).
#[derive(Clone, Debug, Default)]
pub struct AxisNoise {
    pub fast: FastNoise,
    pub slow: SlowNoise,
    /// `slow.is_on()`, cached by [`AxisNoise::finish`].
    slow_on: bool,
}

impl AxisNoise {
    /// Call once after setting the terms.
    pub fn finish(&mut self) {
        self.slow_on = self.slow.is_on();
    }
    /// Whether any term is on (else every sample is 0).
    pub fn is_on(&self) -> bool {
        !matches!(self.fast, FastNoise::None) || self.slow.is_on()
    }
    /// The value at the current sample, then advance.
    #[inline(always)]
    pub fn step(&mut self) -> f64 {
        let v = match &mut self.fast {
            FastNoise::None => 0.0,
            FastNoise::White(p) => p.step(),
            FastNoise::Ar1(p) => p.step(),
            FastNoise::WhiteAr1(p) => p.step(),
        };
        if self.slow_on {
            v + self.slow.step()
        } else {
            v
        }
    }
    /// The next `out.len()` samples: the same bits as as many calls of
    /// [`AxisNoise::step`] (each term owns its stream, so running the fast
    /// term's recursion over the block before the slow one's changes no
    /// draw; fast + slow is the sum `step` forms). One `match` a block, and
    /// the draw inlined in each term's loop.
    pub fn fill(&mut self, out: &mut [f64]) {
        match &mut self.fast {
            FastNoise::None => out.fill(0.0),
            FastNoise::White(p) => out.iter_mut().for_each(|o| *o = p.step()),
            FastNoise::Ar1(p) => out.iter_mut().for_each(|o| *o = p.step()),
            FastNoise::WhiteAr1(p) => out.iter_mut().for_each(|o| *o = p.step()),
        }
        if self.slow_on {
            out.iter_mut().for_each(|o| *o += self.slow.step());
        }
    }
}

/// Samples per block of [`TriadNoise`].
pub const NOISE_BLOCK: usize = 64;

/// The noise of a triad's three axes, generated [`NOISE_BLOCK`] samples
/// ahead, one axis at a time ([`AxisNoise::fill`]). Every axis's sequence is
/// the one its own [`AxisNoise::step`] gives (the same bits, in the same
/// order; `triad_noise_is_the_axes_stepped`), so only the time at which a
/// sample is computed changes: the random draw, the process's recursion and
/// its dispatch run in one loop a block instead of once per sample and axis
/// (most of the IMU's cost per sample was the call and state traffic
/// around each draw). The processes' parameters are fixed at construction,
/// so a sample computed ahead is the sample.
#[derive(Clone, Debug)]
pub struct TriadNoise {
    axes: [AxisNoise; 3],
    block: [[f64; NOISE_BLOCK]; 3],
    /// Next sample of `block` (NOISE_BLOCK: the block is used up).
    next: usize,
    /// Some axis has a term on (else the noise is 0 and nothing is drawn).
    on: bool,
}

impl TriadNoise {
    /// The three axes, each set up ([`AxisNoise::finish`]).
    pub fn new(axes: [AxisNoise; 3]) -> Self {
        Self {
            on: axes.iter().any(AxisNoise::is_on),
            axes,
            block: [[0.0; NOISE_BLOCK]; 3],
            next: NOISE_BLOCK,
        }
    }
    /// The axes' values at the current sample, then advance.
    #[inline(always)]
    pub fn step(&mut self) -> V3 {
        if !self.on {
            return V3::zeros();
        }
        if self.next >= NOISE_BLOCK {
            self.refill();
        }
        let k = self.next;
        self.next = k + 1;
        V3::new(self.block[0][k], self.block[1][k], self.block[2][k])
    }
    #[inline(never)]
    fn refill(&mut self) {
        for (a, b) in self.axes.iter_mut().zip(self.block.iter_mut()) {
            a.fill(b);
        }
        self.next = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Axes with every combination of terms the IMU builds: none, white,
    /// AR(1), white + AR(1), each with and without slow terms held over a
    /// few samples.
    fn axes(seed: u64) -> Vec<AxisNoise> {
        let mut out = Vec::new();
        for (j, fast) in (0..4).enumerate() {
            for slow in [false, true] {
                let s = |name: &str| stream(seed, j as u64, name);
                let mut a = AxisNoise {
                    fast: match fast {
                        0 => FastNoise::None,
                        1 => FastNoise::White(White::new(0.3, s("white"))),
                        2 => FastNoise::Ar1(GaussMarkov::from_ar1(0.2, 0.9, s("ar1"))),
                        _ => FastNoise::WhiteAr1(WhiteAr1::new(0.3, 0.2, 0.9, s("white_ar1"))),
                    },
                    ..Default::default()
                };
                if slow {
                    a.slow = SlowNoise::new(3);
                    a.slow.flicker = Some(FlickerBank::new(1e-3, 50.0, 0.03, seed, 7, "bi"));
                    a.slow.gm = Some(GaussMarkov::from_sigma_tau(0.1, 5.0, 0.03, s("gm")));
                    a.slow.rw = Some(RandomWalk::new(0.01, 0.03, s("rw")));
                }
                a.finish();
                out.push(a);
            }
        }
        out
    }

    #[test]
    fn triad_noise_is_the_axes_stepped() {
        // Over several blocks (and a partial one), every axis's sample is
        // bit for bit the one its own `step` gives.
        let all = axes(11);
        for w in all.chunks(3).chain(std::iter::once(&all[..3])) {
            let mut reference: Vec<AxisNoise> = w.to_vec();
            while reference.len() < 3 {
                reference.push(AxisNoise::default());
            }
            let mut t = TriadNoise::new([
                reference[0].clone(),
                reference[1].clone(),
                reference[2].clone(),
            ]);
            for k in 0..(3 * NOISE_BLOCK + 5) {
                let got = t.step();
                for (i, r) in reference.iter_mut().enumerate() {
                    let e = r.step();
                    assert_eq!(got[i].to_bits(), e.to_bits(), "axis {i} sample {k}");
                }
            }
        }
        // Nothing on: zeros, nothing drawn.
        let mut off = TriadNoise::new(Default::default());
        assert_eq!(off.step(), V3::zeros());
    }
}
