//! Per-run sensor-error statistics in the thesis's layout (DESIGN.md §2),
//! appended to a run's record as the scalars `stat_…` ([`RunOutput::stats`]:
//! a single run's attributes; a Monte Carlo averages each over runs as a
//! channel of that constant value):
//!
//! - MO: mean of the non-thermal error (error − temperature-induced part);
//! - POST: peak-to-peak range of the temperature-induced part;
//! - SIGMA: sample standard deviation of the 1-s means of the error.
//!
//! The same definitions as `insloop.thermal.thesis_table` (its default for a
//! pair of single runs is the same with `systematic="non_thermal"`).

use super::channels::STAT_CHANNELS;
use super::output::RunOutput;

const SENSORS: [(&str, &str); 2] = [("accel", "m_s2"), ("gyro", "rad_s")];
const AXES: [&str; 3] = ["x", "y", "z"];

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Append the statistics of `out` (rows per second `per_s`) to its
/// scalars; values are NaN where the record is too short (< 2 one-second bins).
pub fn append(out: &mut RunOutput, per_s: usize) {
    let mut vals = Vec::with_capacity(STAT_CHANNELS.len());
    for (s, u) in SENSORS {
        let mut block = [[f64::NAN; 3]; 3];
        for (i, ax) in AXES.iter().enumerate() {
            let (Some(e), Some(t)) = (
                out.channel(&format!("{s}_err_{ax}_{u}")),
                out.channel(&format!("{s}_temp_err_{ax}_{u}")),
            ) else {
                continue;
            };
            let non_thermal: Vec<f64> = e.iter().zip(t).map(|(a, b)| a - b).collect();
            block[0][i] = mean(&non_thermal);
            let (lo, hi) = t
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(*v), h.max(*v))
                });
            block[1][i] = hi - lo;
            let per = per_s.max(1);
            let bins: Vec<f64> = e.chunks_exact(per).map(mean).collect();
            if bins.len() >= 2 {
                let m = mean(&bins);
                let var =
                    bins.iter().map(|b| (b - m).powi(2)).sum::<f64>() / (bins.len() - 1) as f64;
                block[2][i] = var.sqrt();
            }
        }
        for row in block {
            vals.extend_from_slice(&row);
        }
    }
    out.stats
        .extend(STAT_CHANNELS.iter().map(|ch| ch.name).zip(vals));
}
