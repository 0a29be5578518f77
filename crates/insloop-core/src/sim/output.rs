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
    pub status: Option<RunStatus>,
}

impl RunOutput {
    pub fn new(names: Vec<&'static str>, capacity: usize) -> Self {
        let data = names.iter().map(|_| Vec::with_capacity(capacity)).collect();
        Self {
            t_s: Vec::with_capacity(capacity),
            names,
            data,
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
