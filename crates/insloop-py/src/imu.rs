//! Bindings of the IMU error model: presets, configuration merging and the
//! corruption of ideal samples (the time loop runs in Rust, GIL released).

use crate::convert::{dict_to_table, table_to_dict};
use crate::errors::{bad_arg, to_py};
use insloop_core::attitude::V3;
use insloop_core::imu::{Imu, ImuConfig, SensorPerturbation, PRESETS};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(imu_presets, m)?)?;
    m.add_function(wrap_pyfunction!(imu_config, m)?)?;
    m.add_function(wrap_pyfunction!(imu_corrupt, m)?)?;
    m.add_function(wrap_pyfunction!(imu_static, m)?)?;
    Ok(())
}

/// The preset `preset` with `overrides` (a dict laid out as the `[imu]`
/// scenario table) merged on top and validated.
pub(crate) fn build_config(
    preset: &str,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<ImuConfig> {
    let table = match overrides {
        Some(d) => dict_to_table("imu", d)?,
        None => toml::Table::new(),
    };
    ImuConfig::from_preset_with_overrides(preset, &table, "imu").map_err(to_py)
}

/// Names of the built-in IMU presets.
#[pyfunction]
fn imu_presets() -> Vec<&'static str> {
    PRESETS.to_vec()
}

/// The complete, validated configuration (nested dict, units in the keys) of
/// preset `preset` with `overrides` applied.
#[pyfunction]
#[pyo3(signature = (preset, overrides=None))]
fn imu_config<'py>(
    py: Python<'py>,
    preset: &str,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = build_config(preset, overrides)?;
    table_to_dict(py, &cfg.to_toml())
}

fn rows3(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<f64>> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(bad_arg(format!(
            "{name}: expected shape (N, 3), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    Ok(a.as_array().iter().copied().collect())
}

fn n3<'py>(py: Python<'py>, v: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    let n = v.len() / 3;
    Ok(PyArray1::from_vec(py, v).reshape([n, 3])?.into_any())
}

fn new_imu(cfg: &ImuConfig, rate_hz: f64, seed: u64, run: u64) -> PyResult<Imu> {
    Imu::new(cfg, rate_hz, seed, run).map_err(to_py)
}

/// Corrupt ideal samples: `gyro_in` (N, 3) ω_ib^b rad/s and `accel_in` (N, 3)
/// f_b m/s² — or Δθ rad and Δv m/s when `increments` — sampled at `rate_hz`.
/// Returns (gyro_out, accel_out), same shape and units.
#[pyfunction]
#[pyo3(signature = (gyro_in, accel_in, rate_hz, preset="ideal", overrides=None, seed=0, run=0, increments=false))]
#[allow(clippy::too_many_arguments)]
fn imu_corrupt<'py>(
    py: Python<'py>,
    gyro_in: PyReadonlyArray2<'py, f64>,
    accel_in: PyReadonlyArray2<'py, f64>,
    rate_hz: f64,
    preset: &str,
    overrides: Option<&Bound<'py, PyDict>>,
    seed: u64,
    run: u64,
    increments: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let cfg = build_config(preset, overrides)?;
    let g = rows3("gyro_in", &gyro_in)?;
    let a = rows3("accel_in", &accel_in)?;
    if g.len() != a.len() {
        return Err(bad_arg(format!(
            "gyro_in and accel_in must have the same number of rows, got {} and {}",
            g.len() / 3,
            a.len() / 3
        )));
    }
    let mut imu = new_imu(&cfg, rate_hz, seed, run)?;
    let (go, ao) = py.detach(move || {
        let pert = SensorPerturbation::default();
        let mut go = Vec::with_capacity(g.len());
        let mut ao = Vec::with_capacity(a.len());
        for (gi, ai) in g.chunks_exact(3).zip(a.chunks_exact(3)) {
            let w = V3::new(gi[0], gi[1], gi[2]);
            let f = V3::new(ai[0], ai[1], ai[2]);
            let o = if increments {
                imu.step_increments(&w, &f, &pert)
            } else {
                imu.step_rates(&w, &f, &pert)
            };
            go.extend_from_slice(o.gyro.as_slice());
            ao.extend_from_slice(o.accel.as_slice());
        }
        (go, ao)
    });
    Ok((n3(py, go)?, n3(py, ao)?))
}

/// A static IMU: constant ideal inputs `omega_ib_b` (rad/s) and `f_b` (m/s²)
/// for `n_samples` samples at `rate_hz`, corrupted; returned as block means
/// over `block` samples (rates), or block sums (increments) — block = 1 gives
/// every sample. Block averaging leaves the Allan variance at multiples of
/// the block length unchanged and keeps long records small.
#[pyfunction]
#[pyo3(signature = (n_samples, rate_hz, preset="ideal", overrides=None, seed=0, run=0, increments=false, omega_ib_b=(0.0, 0.0, 0.0), f_b=(0.0, 0.0, 0.0), block=1))]
#[allow(clippy::too_many_arguments)]
fn imu_static<'py>(
    py: Python<'py>,
    n_samples: usize,
    rate_hz: f64,
    preset: &str,
    overrides: Option<&Bound<'py, PyDict>>,
    seed: u64,
    run: u64,
    increments: bool,
    omega_ib_b: (f64, f64, f64),
    f_b: (f64, f64, f64),
    block: usize,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    if block == 0 {
        return Err(bad_arg("block must be >= 1"));
    }
    let cfg = build_config(preset, overrides)?;
    let mut imu = new_imu(&cfg, rate_hz, seed, run)?;
    let dt = 1.0 / rate_hz;
    let w = V3::new(omega_ib_b.0, omega_ib_b.1, omega_ib_b.2);
    let f = V3::new(f_b.0, f_b.1, f_b.2);
    let (go, ao) = py.detach(move || {
        let pert = SensorPerturbation::default();
        let nb = n_samples / block;
        let mut go = Vec::with_capacity(nb * 3);
        let mut ao = Vec::with_capacity(nb * 3);
        let (wi, fi) = if increments { (w * dt, f * dt) } else { (w, f) };
        let norm = if increments { 1.0 } else { 1.0 / block as f64 };
        for _ in 0..nb {
            let mut sg = V3::zeros();
            let mut sa = V3::zeros();
            for _ in 0..block {
                let o = if increments {
                    imu.step_increments(&wi, &fi, &pert)
                } else {
                    imu.step_rates(&wi, &fi, &pert)
                };
                sg += o.gyro;
                sa += o.accel;
            }
            go.extend_from_slice((sg * norm).as_slice());
            ao.extend_from_slice((sa * norm).as_slice());
        }
        (go, ao)
    });
    Ok((n3(py, go)?, n3(py, ao)?))
}
