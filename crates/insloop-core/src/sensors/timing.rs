//! Sampling and delivery grid shared by the aiding sensors.
//!
//! Sensor epoch i is due at t_i = i / rate. It is sampled on the first IMU step
//! k with k·Δt ≥ t_i (so the rate is exact when 1/(rate·Δt) is an integer and
//! otherwise within one IMU step per epoch, never drifting), and delivered
//! `latency_steps = ⌈latency/Δt⌉` steps later: the latency is rounded up to the
//! IMU grid, since the loop cannot act between steps.

use crate::error::{Error, Result};
use std::collections::VecDeque;

/// Tolerance of the grid comparisons (in steps): absorbs the rounding of
/// i/(rate·Δt) so that, e.g., 5 Hz on a 100 Hz grid hits every 20th step.
const GRID_EPS: f64 = 1e-9;

/// When a sensor samples and when its samples are delivered.
#[derive(Clone, Debug)]
pub struct EpochClock {
    /// IMU steps per sensor period, 1/(rate·Δt) (not necessarily an integer).
    steps_per_epoch: f64,
    latency_steps: u64,
    next_epoch: u64,
    next_k: u64,
}

impl EpochClock {
    /// `key` names the sensor's config table in errors (`gnss` → `gnss.rate_hz`).
    pub fn new(rate_hz: f64, latency_s: f64, dt_s: f64, key: &str) -> Result<Self> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::config(
                key,
                format!("the IMU step must be > 0 s, got {dt_s}"),
            ));
        }
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(Error::config(format!("{key}.rate_hz"), "must be > 0"));
        }
        let steps_per_epoch = 1.0 / (rate_hz * dt_s);
        if steps_per_epoch < 1.0 - GRID_EPS {
            return Err(Error::config(
                format!("{key}.rate_hz"),
                format!(
                    "{rate_hz} Hz is faster than the IMU ({} Hz); a sensor samples at most once per IMU step",
                    1.0 / dt_s
                ),
            ));
        }
        if !(latency_s.is_finite() && latency_s >= 0.0) {
            return Err(Error::config(format!("{key}.latency_s"), "must be ≥ 0"));
        }
        let latency_steps = (latency_s / dt_s - GRID_EPS).ceil().max(0.0) as u64;
        Ok(Self {
            steps_per_epoch,
            latency_steps,
            next_epoch: 0,
            next_k: 0,
        })
    }

    /// Delivery delay, IMU steps.
    pub fn latency_steps(&self) -> u64 {
        self.latency_steps
    }

    /// Step index at which epoch `i` is sampled: ⌈i·steps_per_epoch⌉.
    fn k_of(&self, i: u64) -> u64 {
        (i as f64 * self.steps_per_epoch - GRID_EPS).ceil().max(0.0) as u64
    }

    /// True when step `k` samples an epoch. Steps must come in increasing order;
    /// epochs whose step was skipped (a caller starting at k = 1) are not
    /// sampled late in a burst: the clock moves on to the next one after `k`.
    pub fn sample_due(&mut self, k: u64) -> bool {
        if k < self.next_k {
            return false;
        }
        // First epoch strictly after k (usually next_epoch + 1).
        let mut i = self.next_epoch + 1;
        while self.k_of(i) <= k {
            i += 1;
        }
        self.next_epoch = i;
        self.next_k = self.k_of(i);
        true
    }
}

/// FIFO of measurements waiting for their delivery step.
#[derive(Clone, Debug)]
pub struct DelayLine<T> {
    queue: VecDeque<(u64, T)>,
}

impl<T> Default for DelayLine<T> {
    fn default() -> Self {
        Self {
            queue: VecDeque::new(),
        }
    }
}

impl<T> DelayLine<T> {
    pub fn push(&mut self, deliver_k: u64, item: T) {
        self.queue.push_back((deliver_k, item));
    }

    /// The oldest item due at or before step `k`, if any. Epochs are at least
    /// one step apart and share one latency, so at most one is due per step.
    pub fn pop_due(&mut self, k: u64) -> Option<T> {
        match self.queue.front() {
            Some((d, _)) if *d <= k => self.queue.pop_front().map(|(_, x)| x),
            _ => None,
        }
    }

    pub fn len(&self) -> usize {
        self.queue.len()
    }

    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_hz_on_a_hundred_hz_grid() {
        let mut c = EpochClock::new(5.0, 0.1, 0.01, "gnss").unwrap();
        let ks: Vec<u64> = (0..101).filter(|&k| c.sample_due(k)).collect();
        assert_eq!(ks, vec![0, 20, 40, 60, 80, 100]);
        assert_eq!(c.latency_steps(), 10);
    }

    #[test]
    fn non_integer_period_does_not_drift() {
        // 3 Hz on 100 Hz: epochs at ⌈100 i / 3⌉ = 0, 34, 67, 100, ...
        let mut c = EpochClock::new(3.0, 0.0, 0.01, "baro").unwrap();
        let ks: Vec<u64> = (0..=300).filter(|&k| c.sample_due(k)).collect();
        assert_eq!(ks.len(), 10);
        assert_eq!(&ks[..4], &[0, 34, 67, 100]);
        assert_eq!(ks[9], 300);
    }

    #[test]
    fn late_start_samples_once_then_keeps_the_grid() {
        // A caller whose first step is k = 1 gets epoch 0 at k = 1, then 20, 40.
        let mut c = EpochClock::new(5.0, 0.0, 0.01, "gnss").unwrap();
        let ks: Vec<u64> = (1..=40).filter(|&k| c.sample_due(k)).collect();
        assert_eq!(ks, vec![1, 20, 40]);
    }

    #[test]
    fn too_fast_is_a_config_error() {
        let e = EpochClock::new(200.0, 0.0, 0.01, "gnss").unwrap_err();
        assert!(e.to_string().starts_with("gnss.rate_hz"), "{e}");
    }
}
