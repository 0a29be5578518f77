//! Ctrl-C while the core runs with the GIL released. Python only runs its
//! signal handlers when some thread holds the GIL and asks, so the long call
//! runs on a scoped thread while the calling thread polls the handlers every
//! 50 ms; a KeyboardInterrupt becomes `insloop_core::interrupt::request()`,
//! which the step loops see within 1024 steps.

use pyo3::prelude::*;
use std::time::{Duration, Instant};

const POLL: Duration = Duration::from_millis(50);

/// Run `f` off the GIL; returns its value and the error a signal handler
/// raised while it ran (usually KeyboardInterrupt), if any.
pub fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> (T, Option<PyErr>) {
    // The numpy crate imports its C-API capsule on first use and panics if
    // that import fails — which a pending KeyboardInterrupt makes it do.
    // Import it now, before anything can be pending.
    let _ = numpy::PyArray1::<f64>::zeros(py, 0, false);
    insloop_core::interrupt::clear();
    let mut raised: Option<PyErr> = None;
    let joined = std::thread::scope(|s| {
        let worker = s.spawn(f);
        loop {
            let finished = py.detach(|| {
                let t0 = Instant::now();
                while !worker.is_finished() && t0.elapsed() < POLL {
                    std::thread::sleep(Duration::from_millis(2));
                }
                worker.is_finished()
            });
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    insloop_core::interrupt::request();
                    raised = Some(e);
                }
            }
            if finished {
                break;
            }
        }
        worker.join()
    });
    insloop_core::interrupt::clear();
    match joined {
        Ok(v) => (v, raised),
        Err(p) => std::panic::resume_unwind(p),
    }
}

/// Ask every core loop running now to stop (as Ctrl-C does). For a caller
/// whose flights run on Python worker threads, where signals never arrive:
/// it catches KeyboardInterrupt on the main thread and passes it on. Each
/// call clears the flag when it starts and ends, so later calls run normally.
#[pyfunction]
fn request_interrupt() {
    insloop_core::interrupt::request();
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(request_interrupt, m)?)?;
    Ok(())
}
