//! A process-wide "stop now" flag. The bindings set it when the user presses
//! Ctrl-C; the step loops poll it every [`CHECK_EVERY`] steps and end the run
//! keeping what was recorded (`RunStatus::Interrupted`). An atomic load every
//! 1024 steps costs nothing measurable and answers well within 0.5 s.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Steps between two polls of the flag in the step loops.
pub const CHECK_EVERY: usize = 1024;

/// Ask every running loop to stop.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Whether a stop was asked for (and not cleared since).
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Reset the flag (before a new run starts, after an interrupt was handled).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}
