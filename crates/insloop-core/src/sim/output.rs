//! What one run produces: named channels at the output rate, and how it ended.

use crate::nav::Divergence;

/// How a run ended. A result, never a panic: the channels hold everything
/// recorded up to `t_s`.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    Ok,
    /// The flight ended physically (ground impact, stall, loss of control).
    FlightEnded {
        kind: String,
        t_s: f64,
    },
    /// The SINS or the truth left its domain (NaN, runaway).
    Diverged(Divergence),
    /// Stopped on request (Ctrl-C, [`crate::interrupt`]) at `t_s`.
    Interrupted {
        t_s: f64,
    },
}

impl RunStatus {
    pub fn is_ok(&self) -> bool {
        matches!(self, Self::Ok)
    }
    /// Short machine-readable name: "ok", "ground_impact", "stall",
    /// "loss_of_control", "diverged", "interrupted".
    pub fn name(&self) -> &str {
        match self {
            Self::Ok => "ok",
            Self::FlightEnded { kind, .. } => kind,
            Self::Diverged(_) => "diverged",
            Self::Interrupted { .. } => "interrupted",
        }
    }
    /// When the run ended early (None for a complete run).
    pub fn t_s(&self) -> Option<f64> {
        match self {
            Self::Ok => None,
            Self::FlightEnded { t_s, .. } => Some(*t_s),
            Self::Diverged(d) => Some(d.t_s),
            Self::Interrupted { t_s } => Some(*t_s),
        }
    }
    pub fn describe(&self) -> String {
        match self {
            Self::Ok => "ok".into(),
            Self::FlightEnded { kind, t_s } => format!("{kind} at t = {t_s:.2} s"),
            Self::Diverged(d) => d.to_string(),
            Self::Interrupted { t_s } => format!("interrupted at t = {t_s:.2} s"),
        }
    }
}

/// Channels recorded at the output rate: `data[c][k]` is channel `names[c]`
/// at time `t_s[k]`. Names are those of DESIGN.md §8 (units in the names).
#[derive(Clone, Debug, Default)]
pub struct RunOutput {
    pub t_s: Vec<f64>,
    pub names: Vec<&'static str>,
    pub data: Vec<Vec<f64>>,
    /// Per-run statistics (name, value), e.g. the `stat_…` sensor-error
    /// table ([`super::stats`]): one number each, not a channel. A Monte
    /// Carlo treats each as a channel holding that value at every output
    /// time (`montecarlo::stats::flatten`).
    pub stats: Vec<(&'static str, f64)>,
    pub status: Option<RunStatus>,
}

impl RunOutput {
    pub fn new(names: Vec<&'static str>, capacity: usize) -> Self {
        let data = names.iter().map(|_| Vec::with_capacity(capacity)).collect();
        Self {
            t_s: Vec::with_capacity(capacity),
            names,
            data,
            stats: Vec::new(),
            status: None,
        }
    }
    /// Append one output row (values in the order of `names`).
    #[inline]
    pub fn push(&mut self, t_s: f64, row: &[f64]) {
        debug_assert_eq!(row.len(), self.names.len());
        self.t_s.push(t_s);
        for (c, v) in self.data.iter_mut().zip(row) {
            c.push(*v);
        }
    }
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| *n == name)
            .map(|i| self.data[i].as_slice())
    }
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

/// A [`RunOutput`] filled row by row through a small row-major stage: a row
/// is one copy into the stage, and every `STAGE_ROWS` rows (and at
/// [`StagedOutput::finish`]) the stage is moved into the channels, one
/// channel at a time (a tight loop per channel instead of one `Vec::push`
/// per value per row). The same values in the same places as
/// [`RunOutput::push`]; the stage bounds the extra memory to `STAGE_ROWS`
/// rows.
#[derive(Debug)]
pub(crate) struct StagedOutput {
    out: RunOutput,
    width: usize,
    stage_t: Vec<f64>,
    stage: Vec<f64>,
}

/// Rows held in the stage before they are moved into the channels.
const STAGE_ROWS: usize = 256;

impl StagedOutput {
    pub fn new(names: Vec<&'static str>, capacity: usize) -> Self {
        let width = names.len();
        Self {
            out: RunOutput::new(names, capacity),
            width,
            stage_t: Vec::with_capacity(STAGE_ROWS),
            stage: Vec::with_capacity(STAGE_ROWS * width),
        }
    }

    /// Append one output row (values in the order of the names).
    #[inline]
    pub fn push(&mut self, t_s: f64, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width);
        self.stage_t.push(t_s);
        self.stage.extend_from_slice(row);
        if self.stage_t.len() == STAGE_ROWS {
            self.flush();
        }
    }

    fn flush(&mut self) {
        self.out.t_s.extend_from_slice(&self.stage_t);
        for (c, col) in self.out.data.iter_mut().enumerate() {
            col.extend(self.stage.chunks_exact(self.width).map(|r| r[c]));
        }
        self.stage_t.clear();
        self.stage.clear();
    }

    /// The record with every row moved in, and its status.
    pub fn finish(mut self, status: RunStatus) -> RunOutput {
        self.flush();
        self.out.status = Some(status);
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staged_output_is_run_output_push() {
        // Row counts around the stage size: the same record as pushing each
        // row into the channels directly.
        let names = vec!["a", "b", "c"];
        for rows in [
            0,
            1,
            STAGE_ROWS - 1,
            STAGE_ROWS,
            STAGE_ROWS + 1,
            3 * STAGE_ROWS + 7,
        ] {
            let mut direct = RunOutput::new(names.clone(), 4);
            let mut staged = StagedOutput::new(names.clone(), 4);
            for k in 0..rows {
                let x = k as f64;
                let row = [x, -x * 0.5, x.sqrt()];
                direct.push(0.01 * x, &row);
                staged.push(0.01 * x, &row);
            }
            direct.status = Some(RunStatus::Ok);
            let staged = staged.finish(RunStatus::Ok);
            assert_eq!(staged.t_s, direct.t_s, "{rows} rows");
            assert_eq!(staged.data, direct.data, "{rows} rows");
            assert_eq!(staged.names, direct.names);
            assert_eq!(staged.status, direct.status);
        }
    }
}
