//! Byte form of [`BatchStats`] (without stored outputs) for batch files and
//! Dask transport. Little-endian, floats as their IEEE bits (exact), a magic
//! and a version up front, the total length checked on reading.

use super::{BatchStats, Block, Failure, Hist, Layout, Moments, Spread};
use crate::error::{Error, Result};

const MAGIC: &[u8; 8] = b"INSLMCB\x02";

struct W(Vec<u8>);
impl W {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i64(&mut self, v: i64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// LEB128 varint: histogram counts are mostly 0 or small (1 byte).
    fn var(&mut self, mut v: u64) {
        loop {
            let b = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.0.push(b);
                return;
            }
            self.0.push(b | 0x80);
        }
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.0.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
}
impl R<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.b.len() - self.at < n {
            return Err(Error::input("Monte Carlo batch data: truncated"));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn i64(&mut self) -> Result<i64> {
        Ok(i64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn var(&mut self) -> Result<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = self.take(1)?[0];
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(Error::input("Monte Carlo batch data: bad varint"))
    }
    fn len(&mut self, elem: usize) -> Result<usize> {
        let n = self.u64()? as usize;
        if n.saturating_mul(elem) > self.b.len() - self.at {
            return Err(Error::input("Monte Carlo batch data: bad length"));
        }
        Ok(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.u64().map(f64::from_bits)).collect()
    }
    fn str(&mut self) -> Result<String> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| Error::input("Monte Carlo batch data: bad string"))
    }
}

pub fn to_bytes(b: &BatchStats) -> Vec<u8> {
    let mut w = W(MAGIC.to_vec());
    w.u64(b.runs.start);
    w.u64(b.runs.end);
    w.u64(b.percentile_bins as u64);
    match &b.layout {
        None => w.u32(0),
        Some(l) => {
            w.u32(1);
            w.f64s(&l.t_s);
            w.u64(l.names.len() as u64);
            for n in &l.names {
                w.str(n);
            }
        }
    }
    w.u64(b.blocks.len() as u64);
    for blk in &b.blocks {
        w.u64(blk.start);
        w.u32(blk.level);
        w.u64(blk.moments.n);
        w.f64s(&blk.moments.mean);
        w.f64s(&blk.moments.m2);
    }
    let s = &b.spread;
    w.u64(s.n);
    w.f64s(&s.min);
    w.f64s(&s.max);
    w.u64(s.hist.len() as u64);
    for h in &s.hist {
        w.i64(i64::from(h.exp));
        w.i64(i64::from(h.efloor));
        w.i64(h.lo);
        w.u64(h.counts.len() as u64);
        for c in h.counts.iter() {
            w.var(u64::from(c));
        }
    }
    w.u64(s.finals.len() as u64);
    for (run, v) in &s.finals {
        w.u64(*run);
        w.f64s(v);
    }
    w.u64(s.failures.len() as u64);
    for f in &s.failures {
        w.u64(f.run);
        w.u64(f.seed);
        w.str(&f.kind);
        w.str(&f.reason);
    }
    let total = w.0.len() as u64 + 8;
    w.u64(total);
    w.0
}

pub fn from_bytes(bytes: &[u8]) -> Result<BatchStats> {
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err(Error::input(
            "not Monte Carlo batch data (bad magic or version)",
        ));
    }
    let tail = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().unwrap());
    if tail != bytes.len() as u64 {
        return Err(Error::input("Monte Carlo batch data: truncated"));
    }
    let mut r = R {
        b: &bytes[..bytes.len() - 8],
        at: 8,
    };
    let runs = r.u64()?..r.u64()?;
    let percentile_bins = r.u64()? as usize;
    let layout = match r.u32()? {
        0 => None,
        _ => {
            let t_s = r.f64s()?;
            let n = r.len(8)?;
            let names = (0..n).map(|_| r.str()).collect::<Result<Vec<_>>>()?;
            let hist = names
                .iter()
                .enumerate()
                .filter(|(_, n)| n.starts_with(super::stats::PERCENTILE_PREFIX))
                .map(|(i, _)| i)
                .collect();
            Some(Layout { t_s, names, hist })
        }
    };
    let nb = r.len(8)?;
    let mut blocks = Vec::with_capacity(nb);
    for _ in 0..nb {
        let start = r.u64()?;
        let level = r.u32()?;
        let n = r.u64()?;
        let mean = r.f64s()?;
        let m2 = r.f64s()?;
        blocks.push(Block {
            start,
            level,
            moments: Moments { n, mean, m2 },
        });
    }
    let n = r.u64()?;
    let min = r.f64s()?;
    let max = r.f64s()?;
    let nh = r.len(25)?;
    let mut hist = Vec::with_capacity(nh);
    for _ in 0..nh {
        let exp = r.i64()? as i32;
        let efloor = r.i64()? as i32;
        let lo = r.i64()?;
        let nc = r.len(1)?;
        let counts = (0..nc)
            .map(|_| {
                r.var().and_then(|v| {
                    u32::try_from(v).map_err(|_| Error::input("Monte Carlo batch data: bad count"))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        hist.push(Hist {
            exp,
            lo,
            counts: super::stats::Counts::from_u32(counts),
            efloor,
        });
    }
    let nf = r.len(16)?;
    let mut finals = Vec::with_capacity(nf);
    for _ in 0..nf {
        let run = r.u64()?;
        finals.push((run, r.f64s()?));
    }
    let nfail = r.len(32)?;
    let mut failures = Vec::with_capacity(nfail);
    for _ in 0..nfail {
        failures.push(Failure {
            run: r.u64()?,
            seed: r.u64()?,
            kind: r.str()?,
            reason: r.str()?,
        });
    }
    if r.at != r.b.len() {
        return Err(Error::input("Monte Carlo batch data: trailing bytes"));
    }
    // Every vector the size its layout gives (the summary indexes them by
    // channel and time).
    let (n_c, n_t, n_h) = layout
        .as_ref()
        .map_or((0, 0, 0), |l| (l.n_c(), l.n_t(), l.hist.len()));
    let shape = |what: String, got: usize, want: usize| {
        if got == want {
            Ok(())
        } else {
            Err(Error::input(format!(
                "Monte Carlo batch data: {what} holds {got} values, not {want} \
                 ({n_c} channels, {n_h} of them with histograms, x {n_t} times)"
            )))
        }
    };
    for b in &blocks {
        if b.moments.n > 0 {
            shape(
                format!("block at run {}: mean", b.start),
                b.moments.mean.len(),
                n_c * n_t,
            )?;
            shape(
                format!("block at run {}: M2", b.start),
                b.moments.m2.len(),
                n_c * n_t,
            )?;
        }
    }
    if n > 0 {
        shape("min".into(), min.len(), n_c * n_t)?;
        shape("max".into(), max.len(), n_c * n_t)?;
        shape("histograms".into(), hist.len(), n_h * n_t)?;
    }
    for (run, f) in &finals {
        shape(format!("final values of run {run}"), f.len(), n_c)?;
    }
    Ok(BatchStats {
        runs,
        percentile_bins,
        layout,
        blocks,
        spread: Spread {
            n,
            min,
            max,
            hist,
            finals,
            failures,
        },
        outputs: Vec::new(),
    })
}
