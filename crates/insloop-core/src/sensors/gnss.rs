//! GNSS receiver: antenna position (lat, lon, height) and ENU velocity.
//!
//! Error model per ENU axis j (Groves, *Principles of GNSS, Inertial, and
//! Multisensor Integrated Navigation Systems*, 2nd ed., ch. 9 on GNSS error
//! sources; Brown & Hwang, *Introduction to Random Signals and Applied Kalman
//! Filtering*, 4th ed., ch. 2 on Gauss–Markov processes):
//! - position: δp_j = x_j + w_j, where x_j is a first-order Gauss–Markov process
//!   (σ_j, τ_j) — the slowly wandering ephemeris/atmosphere error that makes a
//!   receiver's fixes correlated over minutes — and w_j ~ N(0, σ_w,j²) is white;
//! - velocity: δv_j ~ N(0, σ_v,j²), white (Doppler-derived velocity errors are
//!   nearly uncorrelated epoch to epoch).
//!
//! The Gauss–Markov state is propagated over the true interval between epochs
//! Δt by its exact discretisation x⁺ = φ x + σ √(1 − φ²) ξ, φ = exp(−Δt/τ),
//! ξ ~ N(0, 1) (Brown & Hwang ch. 3, discrete model of a continuous process),
//! started from its stationary law x₀ ~ N(0, σ²): its variance is σ²
//! at every epoch and its autocorrelation at lag Δt is exp(−Δt/τ).
//!
//! Lever arm r^b (body FRD, antenna relative to the centre of mass; Groves
//! ch. 14, GNSS lever-arm correction, in ENU form; v is Earth-relative, hence
//! ω_eb = ω_ib − ω_ie):
//!   p_ant = p + C_nb r^b (as an ENU displacement),
//!   v_ant = v + C_nb (ω_ib^b × r^b) − ω_ie^n × (C_nb r^b).
//!
//! Metres → radians use the WGS-84 radii at the truth point (the receiver
//! reports WGS-84; the errors are metres against an Earth radius, so the
//! scenario's ellipsoid choice changes them by < 1e-5 relative).
//!
//! Random streams: `gnss.position` (Gauss–Markov and white position terms),
//! `gnss.velocity`, `gnss.dropout`. Every epoch draws the same numbers whether
//! or not it is lost to an outage or a dropout, so adding an outage changes no
//! other epoch's error.

use super::timing::{DelayLine, EpochClock};
use super::SensorTruth;
use crate::attitude::V3;
use crate::earth::Earth;
use crate::error::{Error, Result};
use crate::rng::{self, StreamRng};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Names of the built-in presets.
pub const PRESETS: &[&str] = &["ideal", "standard", "rtk"];

/// GNSS receiver configuration (scenario key `gnss`). Axis triples are
/// [E, N, U] unless named `_b` (body FRD).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GnssConfig {
    /// Output rate, Hz.
    pub rate_hz: f64,
    /// Delay from the time of validity to delivery, s (rounded up to the IMU step).
    pub latency_s: f64,
    /// Gauss–Markov position error 1σ, m, [E, N, U].
    pub pos_gm_sd_m: [f64; 3],
    /// Gauss–Markov correlation time, s, [E, N, U].
    pub pos_gm_tau_s: [f64; 3],
    /// White position noise 1σ, m, [E, N, U].
    pub pos_white_sd_m: [f64; 3],
    /// White velocity noise 1σ, m/s, [E, N, U].
    pub vel_white_sd_m_s: [f64; 3],
    /// Antenna position relative to the centre of mass, body FRD, m.
    pub lever_arm_b_m: [f64; 3],
    /// Windows [t0, t1) of simulation time, s, with no fix (e.g. a tunnel, jamming).
    pub outages_s: Vec<[f64; 2]>,
    /// Probability that an epoch is lost, independently of the others.
    pub dropout_probability: f64,
}

impl Default for GnssConfig {
    fn default() -> Self {
        Self::standard()
    }
}

impl GnssConfig {
    /// No errors, no latency: the truth at the antenna at 5 Hz.
    pub fn ideal() -> Self {
        Self {
            rate_hz: 5.0,
            latency_s: 0.0,
            pos_gm_sd_m: [0.0; 3],
            pos_gm_tau_s: [100.0; 3],
            pos_white_sd_m: [0.0; 3],
            vel_white_sd_m_s: [0.0; 3],
            lever_arm_b_m: [0.0; 3],
            outages_s: Vec::new(),
            dropout_probability: 0.0,
        }
    }

    /// Single-frequency code receiver, u-blox NEO-M8N class (u-blox NEO-M8
    /// data sheet UBX-15031086: horizontal position accuracy 2.5 m CEP,
    /// velocity accuracy 0.05 m/s, navigation update rate up to 10 Hz with two
    /// constellations). CEP 2.5 m is 2.5/1.1774 = 2.1 m 1σ per horizontal axis
    /// (circular normal); it is split into a 2.0 m Gauss–Markov part with
    /// τ = 200 s [assumed, class-typical correlation of code-receiver errors,
    /// 100–300 s] and 0.5 m of white noise (total 2.06 m). Vertical errors are
    /// taken as twice the horizontal (VDOP ≈ 2 HDOP, the usual open-sky ratio)
    /// [assumed]. Latency 0.1 s [assumed; data sheets do not state it].
    pub fn standard() -> Self {
        Self {
            rate_hz: 5.0,
            latency_s: 0.1,
            pos_gm_sd_m: [2.0, 2.0, 4.0],
            pos_gm_tau_s: [200.0; 3],
            pos_white_sd_m: [0.5, 0.5, 1.0],
            vel_white_sd_m_s: [0.05, 0.05, 0.1],
            lever_arm_b_m: [0.0; 3],
            outages_s: Vec::new(),
            dropout_probability: 0.0,
        }
    }

    /// Dual-frequency RTK receiver with a fixed solution, u-blox ZED-F9P class
    /// (ZED-F9P data sheet UBX-17051259: RTK position accuracy 0.01 m + 1 ppm
    /// CEP horizontal, 0.01 m + 1 ppm vertical; velocity 0.05 m/s; RTK rate up
    /// to 20 Hz). With a baseline of ~10 km, 1 ppm adds 1 cm: 2 cm CEP
    /// → 1.7 cm 1σ per axis, split 1.5 cm Gauss–Markov (τ = 60 s [assumed]) and
    /// 0.8 cm white; vertical twice that [assumed]. 10 Hz, latency 0.05 s [assumed].
    pub fn rtk() -> Self {
        Self {
            rate_hz: 10.0,
            latency_s: 0.05,
            pos_gm_sd_m: [0.015, 0.015, 0.03],
            pos_gm_tau_s: [60.0; 3],
            pos_white_sd_m: [0.008, 0.008, 0.016],
            vel_white_sd_m_s: [0.05, 0.05, 0.1],
            lever_arm_b_m: [0.0; 3],
            outages_s: Vec::new(),
            dropout_probability: 0.0,
        }
    }

    /// A built-in preset by name (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "ideal" => Ok(Self::ideal()),
            "standard" => Ok(Self::standard()),
            "rtk" => Ok(Self::rtk()),
            _ => Err(Error::config(
                "gnss.preset",
                format!(
                    "unknown GNSS preset {name:?}; known: {}",
                    PRESETS.join(", ")
                ),
            )),
        }
    }

    pub fn validate(&self, key: &str) -> Result<()> {
        let err = |k: &str, m: String| Err(Error::config(format!("{key}.{k}"), m));
        if !(self.rate_hz.is_finite() && (0.1..=20.0).contains(&self.rate_hz)) {
            return err(
                "rate_hz",
                format!("must be within 0.1–20 Hz, got {}", self.rate_hz),
            );
        }
        if !(self.latency_s.is_finite() && (0.0..=2.0).contains(&self.latency_s)) {
            return err(
                "latency_s",
                format!("must be within 0–2 s, got {}", self.latency_s),
            );
        }
        let triples: [(&str, &[f64; 3], f64); 4] = [
            ("pos_gm_sd_m", &self.pos_gm_sd_m, 1000.0),
            ("pos_white_sd_m", &self.pos_white_sd_m, 1000.0),
            ("vel_white_sd_m_s", &self.vel_white_sd_m_s, 100.0),
            ("lever_arm_b_m", &self.lever_arm_b_m, 100.0),
        ];
        for (name, v, max) in triples {
            for (j, x) in v.iter().enumerate() {
                let ok = x.is_finite() && x.abs() <= max && (name == "lever_arm_b_m" || *x >= 0.0);
                if !ok {
                    let range = if name == "lever_arm_b_m" {
                        format!("within ±{max}")
                    } else {
                        format!("≥ 0 and ≤ {max}")
                    };
                    return err(&format!("{name}[{j}]"), format!("must be {range}, got {x}"));
                }
            }
        }
        for (j, x) in self.pos_gm_tau_s.iter().enumerate() {
            if !(x.is_finite() && *x > 0.0) {
                return err(
                    &format!("pos_gm_tau_s[{j}]"),
                    format!("must be > 0 s, got {x}"),
                );
            }
        }
        for (i, w) in self.outages_s.iter().enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] >= 0.0 && w[1] > w[0]) {
                return err(
                    &format!("outages_s[{i}]"),
                    format!(
                        "must be [t0, t1] with 0 ≤ t0 < t1, got [{}, {}]",
                        w[0], w[1]
                    ),
                );
            }
        }
        let p = self.dropout_probability;
        if !(p.is_finite() && (0.0..1.0).contains(&p)) {
            return err("dropout_probability", format!("must be in [0, 1), got {p}"));
        }
        Ok(())
    }
}

/// One GNSS fix at the antenna.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssMeasurement {
    /// Time of validity, s (the truth step it was sampled at).
    pub t_valid_s: f64,
    /// Geodetic latitude, longitude, rad; height above the ellipsoid, m.
    pub lat: f64,
    pub lon: f64,
    pub alt_m: f64,
    /// Earth-relative antenna velocity, ENU, m/s.
    pub v_n: V3,
    /// Total position error 1σ per axis [E, N, U], m: √(σ_GM² + σ_white²).
    pub pos_sd_m: [f64; 3],
    /// Velocity error 1σ per axis [E, N, U], m/s.
    pub vel_sd_m_s: [f64; 3],
}

#[derive(Clone, Debug)]
pub struct Gnss {
    cfg: GnssConfig,
    dt_s: f64,
    earth: Earth,
    clock: EpochClock,
    line: DelayLine<GnssMeasurement>,
    rng_pos: StreamRng,
    rng_vel: StreamRng,
    rng_drop: StreamRng,
    /// Gauss–Markov state, m, [E, N, U].
    gm_m: [f64; 3],
    /// Step of the last epoch (None before the first).
    last_epoch_k: Option<u64>,
    available: bool,
}

impl Gnss {
    pub const KEY: &'static str = "gnss";

    pub fn new(cfg: &GnssConfig, dt_s: f64, seed: u64, run: u64) -> Result<Self> {
        cfg.validate(Self::KEY)?;
        let clock = EpochClock::new(cfg.rate_hz, cfg.latency_s, dt_s, Self::KEY)?;
        Ok(Self {
            cfg: cfg.clone(),
            dt_s,
            earth: Earth::wgs84(),
            clock,
            line: DelayLine::default(),
            rng_pos: rng::stream(seed, run, "gnss.position"),
            rng_vel: rng::stream(seed, run, "gnss.velocity"),
            rng_drop: rng::stream(seed, run, "gnss.dropout"),
            gm_m: [0.0; 3],
            last_epoch_k: None,
            available: false,
        })
    }

    pub fn config(&self) -> &GnssConfig {
        &self.cfg
    }

    /// Whether the last epoch produced a fix (false in an outage, after a
    /// dropout, and before the first epoch).
    pub fn available(&self) -> bool {
        self.available
    }

    /// The Gauss–Markov part of the position error now, m, [E, N, U].
    pub fn gm_error_m(&self) -> [f64; 3] {
        self.gm_m
    }

    fn in_outage(&self, t_s: f64) -> bool {
        self.cfg.outages_s.iter().any(|w| t_s >= w[0] && t_s < w[1])
    }

    /// Advance to step `k` (called every IMU step with the truth at its end).
    pub fn step(&mut self, k: u64, truth: &SensorTruth) -> Option<GnssMeasurement> {
        if self.clock.sample_due(k) {
            let m = self.sample(k, truth);
            if let Some(m) = m {
                self.line.push(k + self.clock.latency_steps(), m);
            }
        }
        self.line.pop_due(k)
    }

    fn sample(&mut self, k: u64, truth: &SensorTruth) -> Option<GnssMeasurement> {
        let c = &self.cfg;
        let mut xi = [0.0; 6];
        for x in xi.iter_mut() {
            *x = StandardNormal.sample(&mut self.rng_pos);
        }
        // Gauss–Markov: stationary start, exact discretisation over the elapsed time.
        for j in 0..3 {
            let s = c.pos_gm_sd_m[j];
            self.gm_m[j] = match self.last_epoch_k {
                None => s * xi[j],
                Some(k0) => {
                    let phi = (-((k - k0) as f64) * self.dt_s / c.pos_gm_tau_s[j]).exp();
                    phi * self.gm_m[j] + s * (1.0 - phi * phi).sqrt() * xi[j]
                }
            };
        }
        self.last_epoch_k = Some(k);
        let mut dv = [0.0; 3];
        for j in 0..3 {
            let x: f64 = StandardNormal.sample(&mut self.rng_vel);
            dv[j] = c.vel_white_sd_m_s[j] * x;
        }
        let u: f64 = self.rng_drop.random();
        let dropped = u < c.dropout_probability;

        self.available = !(dropped || self.in_outage(truth.t_s));
        if !self.available {
            return None;
        }

        let nav = &truth.nav;
        let r_b = V3::from(c.lever_arm_b_m);
        let r_n = nav.c_nb * r_b;
        let w_ie = self.earth.omega_ie_n(nav.lat);
        let v_ant = nav.v_n + nav.c_nb * truth.omega_ib_b.cross(&r_b) - w_ie.cross(&r_n);
        let mut d = [0.0; 3];
        for j in 0..3 {
            d[j] = r_n[j] + self.gm_m[j] + c.pos_white_sd_m[j] * xi[3 + j];
        }
        let (rho1, rho2) = self.earth.radii(nav.lat);
        let h = nav.alt_m;
        let mut pos_sd_m = [0.0; 3];
        for j in 0..3 {
            pos_sd_m[j] = c.pos_gm_sd_m[j].hypot(c.pos_white_sd_m[j]);
        }
        Some(GnssMeasurement {
            t_valid_s: truth.t_s,
            lat: nav.lat + d[1] / (rho1 + h),
            lon: nav.lon + d[0] / ((rho2 + h) * nav.lat.cos()),
            alt_m: h + d[2],
            v_n: v_ant + V3::from(dv),
            pos_sd_m,
            vel_sd_m_s: c.vel_white_sd_m_s,
        })
    }
}
