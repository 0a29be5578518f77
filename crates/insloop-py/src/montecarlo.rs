//! Bindings of the Monte Carlo machinery: one batch of runs in the Rust core
//! (GIL released, Ctrl-C and progress polled from the waiting thread), and
//! the accumulator that merges serialised batches.

use crate::convert::dict_to_table;
use crate::errors::{bad_arg, to_py};
use insloop_core::montecarlo::{
    kinds, run_batch_with, serial, Accumulator, BatchConfig, BatchStats, Control, RunKind,
};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(mc_run_kinds, m)?)?;
    m.add_function(wrap_pyfunction!(mc_run_batch, m)?)?;
    m.add_class::<McAccumulator>()?;
    m.add_class::<McBatch>()?;
    Ok(())
}

/// Names of the run kinds a Monte Carlo can drive.
#[pyfunction]
fn mc_run_kinds() -> Vec<&'static str> {
    kinds::NAMES.to_vec()
}

/// One batch's partial statistics, kept in the core: merged into an
/// accumulator without the byte form (which `to_bytes` gives for files and
/// Dask).
#[pyclass(module = "insloop._core")]
struct McBatch {
    inner: Option<BatchStats>,
    runs: (u64, u64),
}

#[pymethods]
impl McBatch {
    /// The run range (start, stop).
    #[getter]
    fn runs(&self) -> (u64, u64) {
        self.runs
    }
    /// The byte form (`McAccumulator.add` takes either).
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = self
            .inner
            .as_ref()
            .ok_or_else(|| bad_arg("McBatch: already merged into an accumulator"))?;
        let bytes = py.detach(|| serial::to_bytes(b));
        Ok(PyBytes::new(py, &bytes))
    }
}

/// Run runs `start..stop` of kind `kind` and return (batch, stored runs or
/// None); the batch is bytes, or an `McBatch` with `as_bytes=False`.
/// `progress(n)` is called with the number of runs finished since the last
/// call. Ctrl-C stops starting new runs and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (kind, config, seed, start, stop, threads=0, percentile_bins=256, store_runs=false, progress=None, as_bytes=true))]
#[allow(clippy::too_many_arguments)]
fn mc_run_batch<'py>(
    py: Python<'py>,
    kind: &str,
    config: Option<&Bound<'py, PyDict>>,
    seed: u64,
    start: u64,
    stop: u64,
    threads: usize,
    percentile_bins: usize,
    store_runs: bool,
    progress: Option<Bound<'py, PyAny>>,
    as_bytes: bool,
) -> PyResult<(Bound<'py, PyAny>, Option<Bound<'py, PyDict>>)> {
    if stop < start {
        return Err(bad_arg(format!("runs: stop ({stop}) < start ({start})")));
    }
    let table = match config {
        Some(d) => dict_to_table("config", d)?,
        None => toml::Table::new(),
    };
    let rk = RunKind::from_table(kind, &table).map_err(to_py)?;
    let cfg = BatchConfig {
        seed,
        threads,
        percentile_bins,
        store_runs,
    };
    insloop_core::interrupt::clear();
    let cancel = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let mut reported = 0u64;
    let mut interrupt: Option<PyErr> = None;
    let result = std::thread::scope(|s| {
        let worker = s.spawn(|| {
            run_batch_with(
                |run| rk.run(seed, run),
                start..stop,
                &cfg,
                Control {
                    cancel: Some(&cancel),
                    done: Some(&done),
                },
            )
        });
        loop {
            let finished = py.detach(|| {
                let t0 = std::time::Instant::now();
                while !worker.is_finished() && t0.elapsed() < Duration::from_millis(100) {
                    std::thread::sleep(Duration::from_millis(5));
                }
                worker.is_finished()
            });
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    // Runs in flight stop too (their batch is dropped).
                    insloop_core::interrupt::request();
                    cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
            let d = done.load(Ordering::Relaxed);
            if d > reported {
                if let Some(cb) = &progress {
                    if let Err(e) = cb.call1((d - reported,)) {
                        cancel.store(true, Ordering::Relaxed);
                        interrupt.get_or_insert(e);
                    }
                }
                reported = d;
            }
            if finished {
                break;
            }
        }
        worker.join()
    });
    insloop_core::interrupt::clear();
    if let Some(e) = interrupt {
        return Err(e);
    }
    let stats = match result {
        Ok(r) => r.map_err(to_py)?,
        Err(_) => return Err(bad_arg("Monte Carlo batch: worker thread panicked")),
    };
    let Some(stats) = stats else {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled"));
    };
    let runs = if store_runs {
        let d = PyDict::new(py);
        let idx: Vec<u64> = stats.outputs.iter().map(|o| o.0).collect();
        d.set_item("run", idx.into_pyarray(py))?;
        if let Some((_, first)) = stats.outputs.first() {
            d.set_item("t_s", first.t_s.clone().into_pyarray(py))?;
            // A run's scalars (the stat_… table) as channels of their
            // constant value, as the statistics see them.
            let mut names: Vec<&str> = first.names.to_vec();
            names.extend(first.stats.iter().map(|s| s.0));
            let n_t = first.t_s.len();
            let flat: Vec<f64> = stats
                .outputs
                .iter()
                .flat_map(|(_, o)| {
                    let consts = o
                        .stats
                        .iter()
                        .flat_map(move |s| std::iter::repeat_n(s.1, n_t));
                    o.columns().flatten().copied().chain(consts)
                })
                .collect();
            d.set_item("names", names)?;
            d.set_item("data", flat.into_pyarray(py))?;
        }
        Some(d)
    } else {
        None
    };
    if as_bytes {
        let bytes = py.detach(|| serial::to_bytes(&stats));
        return Ok((PyBytes::new(py, &bytes).into_any(), runs));
    }
    let mut stats = stats;
    stats.outputs = Vec::new();
    let batch = McBatch {
        runs: (stats.runs.start, stats.runs.end),
        inner: Some(stats),
    };
    Ok((Bound::new(py, batch)?.into_any(), runs))
}

/// Merges serialised batches (any order) into the statistics of runs
/// 0..n_runs.
#[pyclass(module = "insloop._core")]
struct McAccumulator {
    inner: Option<Accumulator>,
}

impl McAccumulator {
    fn get(&mut self) -> PyResult<&mut Accumulator> {
        self.inner
            .as_mut()
            .ok_or_else(|| bad_arg("McAccumulator: already finished"))
    }
}

#[pymethods]
impl McAccumulator {
    #[new]
    fn new(n_runs: u64) -> Self {
        Self {
            inner: Some(Accumulator::new(n_runs)),
        }
    }
    /// Add one batch (bytes or an `McBatch` from `mc_run_batch`; an McBatch
    /// is taken, not copied); returns its run range.
    fn add(&mut self, py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<(u64, u64)> {
        let b = if let Ok(batch) = data.cast::<McBatch>() {
            batch
                .borrow_mut()
                .inner
                .take()
                .ok_or_else(|| bad_arg("McBatch: already merged into an accumulator"))?
        } else {
            let bytes: &[u8] = data
                .extract()
                .map_err(|_| bad_arg("McAccumulator.add: expected bytes or an McBatch"))?;
            py.detach(|| serial::from_bytes(bytes)).map_err(to_py)?
        };
        let r = (b.runs.start, b.runs.end);
        let acc = self.get()?;
        py.detach(|| acc.add(b)).map_err(to_py)?;
        Ok(r)
    }
    #[getter]
    fn runs_done(&mut self) -> PyResult<u64> {
        Ok(self.get()?.runs_done())
    }
    /// Run ranges not yet added, as (start, stop) pairs.
    fn missing(&mut self) -> PyResult<Vec<(u64, u64)>> {
        Ok(self
            .get()?
            .missing()
            .into_iter()
            .map(|r| (r.start, r.end))
            .collect())
    }
    /// The statistics as flat arrays (the Python layer shapes them):
    /// channel-major `[c * n_t + k]`, percentiles `[(i * n_hist + h) * n_t + k]`.
    #[pyo3(signature = (percentiles, threads = 0))]
    fn finish<'py>(
        &mut self,
        py: Python<'py>,
        percentiles: Vec<f64>,
        threads: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let acc = self
            .inner
            .take()
            .ok_or_else(|| bad_arg("McAccumulator: already finished"))?;
        let s = py.detach(|| acc.finish()).map_err(to_py)?;
        let d = PyDict::new(py);
        d.set_item("n_runs", s.n_runs)?;
        d.set_item("n_ok", s.n_ok())?;
        let fails: Vec<(u64, u64, String, String)> = s
            .failures()
            .iter()
            .map(|f| (f.run, f.seed, f.kind.clone(), f.reason.clone()))
            .collect();
        d.set_item("failures", fails)?;
        let Some(lay) = s.layout.clone() else {
            return Ok(d);
        };
        d.set_item("t_s", lay.t_s.clone().into_pyarray(py))?;
        d.set_item("names", lay.names.clone())?;
        let hist_names: Vec<String> = lay.hist.iter().map(|&c| lay.names[c].clone()).collect();
        d.set_item("hist_names", hist_names)?;
        // The percentiles' histogram channels on all cores, without the GIL.
        let ps: Vec<f64> = percentiles.iter().map(|p| p / 100.0).collect();
        let pc = py
            .detach(|| s.percentile_table(&ps, threads))
            .map_err(to_py)?;
        // [percentile][histogram channel][time].
        d.set_item("percentiles", pc.into_pyarray(py))?;
        let mut bw = Vec::with_capacity(lay.hist.len() * lay.t_s.len());
        (0..lay.hist.len()).for_each(|h| bw.extend(s.percentile_bin_width(h)));
        d.set_item("percentile_bin_width", bw.into_pyarray(py))?;
        let runs: Vec<u64> = s.spread.finals.iter().map(|f| f.0).collect();
        let finals: Vec<f64> = s.spread.finals.iter().flat_map(|f| f.1.clone()).collect();
        // The flat tables from the statistics' own vectors (no copies).
        let tables = s.into_flat();
        for (name, t) in ["mean", "std", "rms", "min", "max"].into_iter().zip(tables) {
            d.set_item(name, t.into_pyarray(py))?;
        }
        d.set_item("final_run", runs.into_pyarray(py))?;
        d.set_item("final", finals.into_pyarray(py))?;
        Ok(d)
    }
}
