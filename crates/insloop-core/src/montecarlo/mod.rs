//! Monte Carlo over seeded runs with streaming statistics.
//!
//! A per-run function `f(run) -> Result<RunOutput>` is evaluated for run
//! indices in a range, in parallel (rayon, a pool of `threads` threads).
//! Every random stream of run k comes from `rng::stream(seed, k, name)`, so
//! run k is the same flight on any thread, in any batch, on any machine.
//!
//! Statistics stream over runs at every output time (memory O(output steps ×
//! channels), independent of the number of runs, except for one row of final
//! values per run): count, mean, sample standard deviation, RMS, min, max and
//! percentiles (histogram estimator, see [`stats::Hist`]). They are
//! bit-for-bit the same for any thread count, batch split or merge order:
//! - the moments are merged only along the canonical dyadic tree over run
//!   indices (node = aligned block [j·2^L, (j+1)·2^L), value = Chan merge of its
//!   two halves; the whole = left fold over the dyadic decomposition of
//!   [0, N)) — a batch contributes its maximal aligned blocks and
//!   [`Accumulator`] joins sibling blocks as they arrive;
//! - everything else is a function of the set of runs (see [`stats`]).
//!
//! A failed run (an error, a non-ok [`RunStatus`], a non-finite output, a
//! panic caught at this boundary) is recorded as a [`Failure`] and left out
//! of the statistics; the others go on.

pub mod kinds;
pub mod serial;
pub mod stats;

use std::collections::BTreeMap;
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::{Error, Result};
use crate::sim::{RunOutput, RunStatus};
pub use kinds::RunKind;
pub use stats::{Counts, Failure, Hist, Layout, Moments, Spread, HORIZONTAL};

/// Default number of percentile-histogram bins per channel and time.
pub const DEFAULT_PERCENTILE_BINS: usize = 256;

/// How to run a batch.
#[derive(Clone, Debug)]
pub struct BatchConfig {
    /// Scenario seed (recorded with each failure; the run function uses it).
    pub seed: u64,
    /// Worker threads; 0 = all cores.
    pub threads: usize,
    /// Maximum bins of each percentile histogram (≥ 8).
    pub percentile_bins: usize,
    /// Keep every successful run's output (off by default: memory O(runs)).
    pub store_runs: bool,
}

impl Default for BatchConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            threads: 0,
            percentile_bins: DEFAULT_PERCENTILE_BINS,
            store_runs: false,
        }
    }
}

/// Optional controls shared with the caller while a batch runs.
#[derive(Default, Clone, Copy)]
pub struct Control<'a> {
    /// Set to stop: runs not yet started are skipped and the batch returns `None`.
    pub cancel: Option<&'a AtomicBool>,
    /// Incremented after every finished run (progress bars).
    pub done: Option<&'a AtomicU64>,
}

/// An aligned block of runs [start, start + 2^level) and its moments.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    pub start: u64,
    pub level: u32,
    pub moments: Moments,
}

/// Partial statistics of the runs in `runs`.
#[derive(Clone, Debug)]
pub struct BatchStats {
    pub runs: Range<u64>,
    pub percentile_bins: usize,
    /// `None` if no run succeeded.
    pub layout: Option<Layout>,
    /// The maximal aligned blocks of `runs`, in order.
    pub blocks: Vec<Block>,
    pub spread: Spread,
    /// With `store_runs`: (run, output) of each successful run, in run order.
    pub outputs: Vec<(u64, RunOutput)>,
}

/// The maximal aligned dyadic blocks covering [s, e), in order.
pub fn dyadic_blocks(runs: Range<u64>) -> Vec<(u64, u32)> {
    let (mut s, e) = (runs.start, runs.end);
    let mut out = Vec::new();
    while s < e {
        let mut level = if s == 0 { 63 } else { s.trailing_zeros() };
        while level > 0 && (1u64 << level) > e - s {
            level -= 1;
        }
        out.push((s, level));
        s += 1u64 << level;
    }
    out
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".into()
    }
}

fn error_kind(e: &Error) -> &'static str {
    match e {
        Error::Diverged(_) => "diverged",
        Error::Config { .. } => "config_error",
        Error::Input { .. } => "input_error",
    }
}

struct Shared<'a, F> {
    f: &'a F,
    cfg: &'a BatchConfig,
    ctl: Control<'a>,
    layout: OnceLock<Layout>,
    mismatch: Mutex<Option<String>>,
    slots: Vec<Mutex<stats::Slot>>,
    outputs: Mutex<Vec<(u64, RunOutput)>>,
    cancelled: AtomicBool,
}

impl<F> Shared<'_, F>
where
    F: Fn(u64) -> Result<RunOutput> + Sync,
{
    fn slot(&self) -> std::sync::MutexGuard<'_, stats::Slot> {
        let i = rayon::current_thread_index().unwrap_or(0) % self.slots.len();
        self.slots[i].lock().unwrap_or_else(|e| e.into_inner())
    }
    fn fail(&self, run: u64, kind: &str, reason: String) {
        self.slot().spread.failures.push(Failure {
            run,
            seed: self.cfg.seed,
            kind: kind.to_string(),
            reason,
        });
    }
    /// One run: its moments leaf (empty if it failed or was skipped).
    fn leaf(&self, run: u64) -> Moments {
        if crate::interrupt::requested()
            || self.ctl.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
        {
            self.cancelled.store(true, Ordering::Relaxed);
            return Moments::default();
        }
        let res = catch_unwind(AssertUnwindSafe(|| (self.f)(run)));
        let m = match res {
            Err(p) => {
                self.fail(run, "panic", panic_message(p.as_ref()));
                Moments::default()
            }
            Ok(Err(e)) => {
                self.fail(run, error_kind(&e), e.to_string());
                Moments::default()
            }
            Ok(Ok(out)) => match out.status.as_ref().unwrap_or(&RunStatus::Ok) {
                // A run cut short by Ctrl-C is not a failure: the batch is dropped.
                RunStatus::Interrupted { .. } => {
                    self.cancelled.store(true, Ordering::Relaxed);
                    Moments::default()
                }
                s if !s.is_ok() => {
                    self.fail(run, s.name(), s.describe());
                    Moments::default()
                }
                _ => {
                    // The statistics take the record's block; a stored run is a copy.
                    let kept = self.cfg.store_runs.then(|| out.clone());
                    match stats::flatten(out) {
                        Err((kind, reason)) => {
                            self.fail(run, &kind, reason);
                            Moments::default()
                        }
                        Ok((lay, x)) => {
                            let reference = self.layout.get_or_init(|| lay.clone());
                            if !reference.same(&lay) {
                                let mut m = self.mismatch.lock().unwrap_or_else(|e| e.into_inner());
                                m.get_or_insert_with(|| {
                                    format!(
                                        "run {run}: output times or channel names differ from other runs"
                                    )
                                });
                                Moments::default()
                            } else {
                                self.slot().add_run(run, &lay, &x, self.cfg.percentile_bins);
                                if let Some(out) = kept {
                                    self.outputs
                                        .lock()
                                        .unwrap_or_else(|e| e.into_inner())
                                        .push((run, out));
                                }
                                Moments::leaf_owned(x)
                            }
                        }
                    }
                }
            },
        };
        if let Some(d) = self.ctl.done {
            d.fetch_add(1, Ordering::Relaxed);
        }
        m
    }
    /// The moments of the aligned block [s, s + 2^level): the Chan merge of
    /// its halves, whichever threads compute them.
    fn block(&self, s: u64, level: u32) -> Moments {
        if level == 0 {
            return self.leaf(s);
        }
        let half = 1u64 << (level - 1);
        let (a, b) = rayon::join(
            || self.block(s, level - 1),
            || self.block(s + half, level - 1),
        );
        Moments::merge(a, b)
    }
}

/// The worker pool of `threads` threads (0 = all cores), made once per
/// process and reused by every batch: the same threads, so the allocator's
/// per-thread arenas are reused too (a new pool per batch spread a long
/// Monte Carlo's buffers over ever more arenas, and the resident memory
/// crept up with the number of batches).
fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>> {
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Ok(Arc::clone(p));
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::config("threads", e.to_string()))?,
    );
    pools.push((threads, Arc::clone(&p)));
    Ok(p)
}

/// Run `f` for every run index in `runs` and return their partial statistics.
pub fn run_batch<F>(f: F, runs: Range<u64>, cfg: &BatchConfig) -> Result<BatchStats>
where
    F: Fn(u64) -> Result<RunOutput> + Sync,
{
    run_batch_with(f, runs, cfg, Control::default())
        .map(|b| b.expect("no cancel flag, never cancelled"))
}

/// As [`run_batch`] with a cancel flag and a progress counter; `Ok(None)` if
/// cancelled (a batch is the unit of work that is kept or dropped).
pub fn run_batch_with<F>(
    f: F,
    runs: Range<u64>,
    cfg: &BatchConfig,
    ctl: Control<'_>,
) -> Result<Option<BatchStats>>
where
    F: Fn(u64) -> Result<RunOutput> + Sync,
{
    if cfg.percentile_bins < 8 || cfg.percentile_bins > 1 << 20 {
        return Err(Error::config(
            "percentile_bins",
            format!("must be in 8..=1048576, got {}", cfg.percentile_bins),
        ));
    }
    if runs.start > runs.end {
        return Err(Error::config(
            "runs",
            format!("empty range {}..{}", runs.start, runs.end),
        ));
    }
    let pool = pool(cfg.threads)?;
    let sh = Shared {
        f: &f,
        cfg,
        ctl,
        layout: OnceLock::new(),
        mismatch: Mutex::new(None),
        slots: (0..pool.current_num_threads().max(1))
            .map(|_| Mutex::new(stats::Slot::default()))
            .collect(),
        outputs: Mutex::new(Vec::new()),
        cancelled: AtomicBool::new(false),
    };
    let parts = dyadic_blocks(runs.clone());
    let blocks: Vec<Block> = pool.install(|| {
        use rayon::prelude::*;
        parts
            .par_iter()
            .map(|&(start, level)| {
                let mut moments = sh.block(start, level);
                moments.materialise();
                Block {
                    start,
                    level,
                    moments,
                }
            })
            .collect()
    });
    if sh.cancelled.load(Ordering::Relaxed) {
        return Ok(None);
    }
    if let Some(m) = sh.mismatch.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(Error::input(m));
    }
    // Each slot bins its buffered runs on its own thread; the merge of the
    // order-free parts is the same in any grouping.
    let bins = cfg.percentile_bins;
    let spread = pool.install(|| {
        use rayon::prelude::*;
        sh.slots
            .into_par_iter()
            .map(|s| {
                s.into_inner()
                    .unwrap_or_else(|e| e.into_inner())
                    .finish(bins)
            })
            .reduce(Spread::default, |mut a, b| {
                a.merge(b, bins);
                a
            })
    });
    let mut outputs = sh.outputs.into_inner().unwrap_or_else(|e| e.into_inner());
    outputs.sort_by_key(|o| o.0);
    Ok(Some(BatchStats {
        runs,
        percentile_bins: cfg.percentile_bins,
        layout: sh.layout.into_inner(),
        blocks,
        spread,
        outputs,
    }))
}

/// Merges batches (in any order, from any machine) into the statistics of
/// runs [0, n_runs).
#[derive(Clone, Debug)]
pub struct Accumulator {
    pub n_runs: u64,
    percentile_bins: Option<usize>,
    layout: Option<Layout>,
    /// Completed aligned blocks keyed by (level, start).
    forest: BTreeMap<(u32, u64), Moments>,
    spread: Spread,
    /// Ranges added so far, start → end.
    covered: BTreeMap<u64, u64>,
}

impl Accumulator {
    pub fn new(n_runs: u64) -> Self {
        Self {
            n_runs,
            percentile_bins: None,
            layout: None,
            forest: BTreeMap::new(),
            spread: Spread::default(),
            covered: BTreeMap::new(),
        }
    }

    /// Runs added so far.
    pub fn runs_done(&self) -> u64 {
        self.covered.iter().map(|(s, e)| e - s).sum()
    }

    /// Run ranges not yet added, in order.
    pub fn missing(&self) -> Vec<Range<u64>> {
        let mut out = Vec::new();
        let mut at = 0;
        for (&s, &e) in &self.covered {
            if s > at {
                out.push(at..s);
            }
            at = e;
        }
        if at < self.n_runs {
            out.push(at..self.n_runs);
        }
        out
    }

    pub fn add(&mut self, b: BatchStats) -> Result<()> {
        let r = b.runs.clone();
        if r.end > self.n_runs {
            return Err(Error::input(format!(
                "batch of runs {}..{} beyond the run count {}",
                r.start, r.end, self.n_runs
            )));
        }
        let prev = self.covered.range(..r.end).next_back();
        if let Some((&s, &e)) = prev {
            if e > r.start && s < r.end {
                return Err(Error::input(format!(
                    "batch of runs {}..{} overlaps runs {s}..{e} already merged",
                    r.start, r.end
                )));
            }
        }
        match self.percentile_bins {
            Some(p) if p != b.percentile_bins => {
                return Err(Error::input(format!(
                    "batch {}..{} has {} percentile bins, others {p}",
                    r.start, r.end, b.percentile_bins
                )))
            }
            _ => self.percentile_bins = Some(b.percentile_bins),
        }
        if let Some(l) = b.layout {
            match &self.layout {
                Some(have) if !have.same(&l) => {
                    return Err(Error::input(format!(
                        "batch {}..{}: output times or channel names differ from other batches",
                        r.start, r.end
                    )))
                }
                Some(_) => {}
                None => self.layout = Some(l),
            }
        }
        let expect = dyadic_blocks(r.clone());
        let got: Vec<(u64, u32)> = b.blocks.iter().map(|x| (x.start, x.level)).collect();
        if expect != got {
            return Err(Error::input(format!(
                "batch {}..{}: blocks are not the dyadic decomposition of its runs",
                r.start, r.end
            )));
        }
        if r.start < r.end {
            self.covered.insert(r.start, r.end);
        }
        for blk in b.blocks {
            self.insert(blk.start, blk.level, blk.moments);
        }
        self.spread.merge(b.spread, b.percentile_bins);
        Ok(())
    }

    fn insert(&mut self, mut start: u64, mut level: u32, mut m: Moments) {
        loop {
            let sib = start ^ (1u64 << level);
            match self.forest.remove(&(level, sib)) {
                Some(other) => {
                    m = if sib < start {
                        Moments::merge(other, m)
                    } else {
                        Moments::merge(m, other)
                    };
                    start = start.min(sib);
                    level += 1;
                }
                None => {
                    self.forest.insert((level, start), m);
                    return;
                }
            }
        }
    }

    /// The statistics of all runs; every run of [0, n_runs) must have been added.
    pub fn finish(self) -> Result<Summary> {
        let missing = self.missing();
        if !missing.is_empty() {
            let list: Vec<String> = missing
                .iter()
                .take(5)
                .map(|r| format!("{}..{}", r.start, r.end))
                .collect();
            return Err(Error::input(format!(
                "runs missing from the Monte Carlo statistics: {}",
                list.join(", ")
            )));
        }
        let mut nodes: Vec<(u64, Moments)> =
            self.forest.into_iter().map(|((_, s), m)| (s, m)).collect();
        nodes.sort_by_key(|n| n.0);
        let moments = nodes
            .into_iter()
            .fold(Moments::default(), |acc, (_, m)| Moments::merge(acc, m));
        let mut spread = self.spread;
        spread.normalise();
        Ok(Summary {
            n_runs: self.n_runs,
            layout: self.layout,
            moments,
            spread,
        })
    }
}

/// The sample standard deviation √(M2/(n−1)) of `n` runs written over M2
/// (NaN for fewer than 2 runs).
fn std_over_m2(m2: &mut [f64], n: u64) {
    if n < 2 {
        m2.fill(f64::NAN);
    } else {
        let d = (n - 1) as f64;
        m2.iter_mut().for_each(|q| *q = (*q / d).sqrt());
    }
}

/// A statistic over runs of every channel at every time ([`Summary::flat`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stat {
    Mean,
    /// Sample standard deviation √(M2/(n−1)).
    Std,
    /// √(Σx²/n).
    Rms,
    Min,
    Max,
}

/// Final statistics of a Monte Carlo.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    pub n_runs: u64,
    pub layout: Option<Layout>,
    pub moments: Moments,
    pub spread: Spread,
}

impl Summary {
    pub fn n_ok(&self) -> u64 {
        self.moments.n
    }
    pub fn failures(&self) -> &[Failure] {
        &self.spread.failures
    }
    fn per_channel(&self, stat: Stat) -> Vec<Vec<f64>> {
        match &self.layout {
            None => Vec::new(),
            Some(l) if l.n_t() == 0 => vec![Vec::new(); l.n_c()],
            Some(l) => self
                .flat(stat)
                .chunks_exact(l.n_t())
                .map(<[f64]>::to_vec)
                .collect(),
        }
    }
    /// `stat` of every channel at every time, flat channel-major
    /// `[c * n_t + k]` (empty without a layout): the values of
    /// [`Summary::mean`] and the others, in one vector.
    pub fn flat(&self, stat: Stat) -> Vec<f64> {
        if self.layout.is_none() {
            return Vec::new();
        }
        let (mean, m2) = (&self.moments.mean, &self.moments.m2);
        let n = self.moments.n;
        match stat {
            Stat::Mean => mean.clone(),
            Stat::Min => self.spread.min.clone(),
            Stat::Max => self.spread.max.clone(),
            Stat::Std => {
                let mut s = m2.clone();
                std_over_m2(&mut s, n);
                s
            }
            // RMS over runs √(Σx²/n) = √(x̄² + M2/n): a sum of non-negative
            // terms, so no cancellation.
            Stat::Rms => mean
                .iter()
                .zip(m2)
                .map(|(m, q)| (m * m + q / n as f64).sqrt())
                .collect(),
        }
    }
    /// [`Summary::flat`] of `[Mean, Std, Rms, Min, Max]`, taking the
    /// statistics' own vectors where a table is one of them (the mean, min
    /// and max as they are, the standard deviation over M2): one new vector
    /// instead of five, each the size of a run's record.
    pub fn into_flat(self) -> [Vec<f64>; 5] {
        if self.layout.is_none() {
            return Default::default();
        }
        let rms = self.flat(Stat::Rms);
        let mut std = self.moments.m2;
        std_over_m2(&mut std, self.moments.n);
        [
            self.moments.mean,
            std,
            rms,
            self.spread.min,
            self.spread.max,
        ]
    }
    /// Mean over runs, `[channel][time]`.
    pub fn mean(&self) -> Vec<Vec<f64>> {
        self.per_channel(Stat::Mean)
    }
    /// Sample standard deviation √(M2/(n−1)) (NaN for fewer than 2 runs).
    pub fn std(&self) -> Vec<Vec<f64>> {
        self.per_channel(Stat::Std)
    }
    /// RMS over runs √(Σx²/n) = √(x̄² + M2/n).
    pub fn rms(&self) -> Vec<Vec<f64>> {
        self.per_channel(Stat::Rms)
    }
    pub fn min(&self) -> Vec<Vec<f64>> {
        self.per_channel(Stat::Min)
    }
    pub fn max(&self) -> Vec<Vec<f64>> {
        self.per_channel(Stat::Max)
    }
    /// Percentile p ∈ [0, 1] of histogram channel `h` (an index into
    /// `layout.hist`) at every time.
    pub fn percentile(&self, h: usize, p: f64) -> Vec<f64> {
        self.percentiles(h, &[p]).pop().unwrap_or_default()
    }
    /// Percentiles `ps` (each ∈ [0, 1]) of histogram channel `h` at every
    /// time: `[i][k]` is `ps[i]` at time k, as [`Summary::percentile`] gives
    /// it; each time's histogram is scanned once for all of them.
    pub fn percentiles(&self, h: usize, ps: &[f64]) -> Vec<Vec<f64>> {
        let Some(l) = &self.layout else {
            return vec![Vec::new(); ps.len()];
        };
        let (n_t, c) = (l.n_t(), l.hist[h]);
        let mut out = vec![vec![f64::NAN; n_t]; ps.len()];
        let mut q = vec![f64::NAN; ps.len()];
        let mut scratch = stats::QuantileScratch::default();
        for k in 0..n_t {
            self.spread.hist[h * n_t + k].quantiles(
                ps,
                self.moments.n,
                self.spread.min[c * n_t + k],
                self.spread.max[c * n_t + k],
                &mut q,
                &mut scratch,
            );
            for (o, &v) in out.iter_mut().zip(&q) {
                o[k] = v;
            }
        }
        out
    }
    /// Percentiles `ps` of every histogram channel at every time, flat
    /// `[(i * n_hist + h) * n_t + k]`, the channels shared out over
    /// `threads` threads (0 = all cores): each value is that of
    /// [`Summary::percentiles`], a function of one histogram, so the table
    /// is the same on any thread count.
    pub fn percentile_table(&self, ps: &[f64], threads: usize) -> Result<Vec<f64>> {
        use rayon::prelude::*;
        let Some(l) = &self.layout else {
            return Ok(Vec::new());
        };
        let (n_h, n_t) = (l.hist.len(), l.n_t());
        let per: Vec<Vec<Vec<f64>>> = pool(threads)?.install(|| {
            (0..n_h)
                .into_par_iter()
                .map(|h| self.percentiles(h, ps))
                .collect()
        });
        let mut out = vec![f64::NAN; ps.len() * n_h * n_t];
        for (h, rows) in per.into_iter().enumerate() {
            for (i, v) in rows.into_iter().enumerate() {
                let at = (i * n_h + h) * n_t;
                out[at..at + n_t].copy_from_slice(&v);
            }
        }
        Ok(out)
    }
    /// Bin width of histogram channel `h` at every time (the error bound of
    /// its percentiles).
    pub fn percentile_bin_width(&self, h: usize) -> Vec<f64> {
        let Some(l) = &self.layout else {
            return Vec::new();
        };
        let n_t = l.n_t();
        (0..n_t)
            .map(|k| self.spread.hist[h * n_t + k].width())
            .collect()
    }
}
