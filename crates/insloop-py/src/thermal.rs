//! Bindings of the thermal model: presets, a thermal time series,
//! compensation of arrays and the simulated chamber calibration. Configs cross
//! as dicts (converted to TOML values, so the Rust serde schema — unknown keys
//! refused, key paths in errors — is the single source of truth) and are
//! checked once, into the core's parameter types; each function then calls
//! one core function.

use crate::convert::{py_to_toml, rows_v3_len, ser_to_py};
use crate::errors::{bad_arg, to_py};
use insloop_core::attitude::V3;
use insloop_core::scenario::from_toml_value;
use insloop_core::thermal::{
    calibrate_with, thermal_series as run_series, ChamberConfig, ChamberParams, ChamberSensor,
    CompensationTable, Compensator, SensorFit, ThermalParams,
};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// `thermal` argument: None → thesis preset, a str → that preset, a dict → a config.
fn thermal_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ThermalParams> {
    match obj {
        None => ThermalParams::preset("thesis").map_err(to_py),
        Some(o) if o.is_none() => ThermalParams::preset("thesis").map_err(to_py),
        Some(o) if o.is_instance_of::<PyString>() => {
            ThermalParams::preset(&o.extract::<String>()?).map_err(to_py)
        }
        Some(o) => {
            ThermalParams::from_toml_value(py_to_toml("thermal", o)?, "thermal").map_err(to_py)
        }
    }
}

fn chamber_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ChamberParams> {
    let cfg = match obj {
        None => ChamberConfig::default(),
        Some(o) if o.is_none() => ChamberConfig::default(),
        Some(o) => from_toml_value(py_to_toml("chamber", o)?, "chamber").map_err(to_py)?,
    };
    cfg.params("chamber").map_err(to_py)
}

fn table_arg(obj: &Bound<'_, PyAny>) -> PyResult<CompensationTable> {
    let t: CompensationTable =
        from_toml_value(py_to_toml("table", obj)?, "table").map_err(to_py)?;
    t.validate("table").map_err(to_py)?;
    Ok(t)
}

fn arr3<'py>(py: Python<'py>, rows: &[[f64; 4]; 3], scale: f64) -> Bound<'py, PyArray2<f64>> {
    let v: Vec<f64> = rows
        .iter()
        .flat_map(|r| r.iter().map(|x| x * scale))
        .collect();
    PyArray2::from_owned_array(py, Array2::from_shape_vec((3, 4), v).expect("3×4"))
}

fn vecs<'py>(py: Python<'py>, v: impl Iterator<Item = V3>) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v.flat_map(|x| [x.x, x.y, x.z]).collect();
    let n = flat.len() / 3;
    PyArray2::from_owned_array(py, Array2::from_shape_vec((n, 3), flat).expect("n×3"))
}

fn fit_dict<'py>(py: Python<'py>, f: &SensorFit, gyro: bool) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let u = if gyro { "rad_s" } else { "m_s2" };
    d.set_item(format!("bias_poly_{u}"), arr3(py, &f.bias, 1.0))?;
    d.set_item(format!("bias_poly_sigma_{u}"), arr3(py, &f.bias_sigma, 1.0))?;
    d.set_item("scale_poly_ppm", arr3(py, &f.scale, 1e6))?;
    d.set_item("scale_poly_sigma_ppm", arr3(py, &f.scale_sigma, 1e6))?;
    d.set_item("scale_fitted", f.scale_fitted)?;
    d.set_item(format!("residual_rms_{u}"), f.residual_rms.to_vec())?;
    d.set_item("dof", f.dof)?;
    Ok(d)
}

/// Thermal configuration of a named IMU preset ("thesis" or "none") as a dict.
#[pyfunction]
fn thermal_preset<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    ser_to_py(py, &ThermalParams::preset(name).map_err(to_py)?)
}

/// Default thermal-chamber configuration as a dict.
#[pyfunction]
fn chamber_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    ser_to_py(py, &ChamberConfig::default())
}

/// Run the simulated chamber calibration and the least-squares fit. With
/// `imu_preset` (and optional `imu_overrides`, an `[imu]`-style dict) the
/// chamber runs the IMU model instead of its white-noise sensor.
#[pyfunction]
#[pyo3(signature = (thermal=None, chamber=None, seed=0, run=0, imu_preset=None, imu_overrides=None))]
fn thermal_calibrate<'py>(
    py: Python<'py>,
    thermal: Option<&Bound<'py, PyAny>>,
    chamber: Option<&Bound<'py, PyAny>>,
    seed: u64,
    run: u64,
    imu_preset: Option<&str>,
    imu_overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = thermal_arg(thermal)?;
    let c = chamber_arg(chamber)?;
    let imu = match imu_preset {
        Some(name) => Some(crate::imu::build_params(name, imu_overrides)?),
        None => None,
    };
    let sensor = match &imu {
        Some(p) => ChamberSensor::Imu(p),
        None => ChamberSensor::White,
    };
    let r = py
        .detach(|| calibrate_with(&t, &c, sensor, seed, run))
        .map_err(to_py)?;
    let out = PyDict::new(py);
    out.set_item("table", ser_to_py(py, &r.table)?)?;
    out.set_item(
        "table_toml",
        toml::to_string(&r.table).map_err(|e| bad_arg(format!("serialisation failed: {e}")))?,
    )?;
    out.set_item("accel", fit_dict(py, &r.accel, false)?)?;
    out.set_item("gyro", fit_dict(py, &r.gyro, true)?)?;
    out.set_item("t_ref_c", r.table.t_ref_c)?;
    out.set_item("order", r.table.order)?;
    // The truth the fit should recover.
    let truth_table = r.truth(&t);
    let truth = PyDict::new(py);
    truth.set_item(
        "accel_bias_poly_m_s2",
        arr3(py, &truth_table.accel_bias_poly_m_s2, 1.0),
    )?;
    truth.set_item(
        "accel_scale_poly_ppm",
        arr3(py, &truth_table.accel_scale_poly_ppm, 1.0),
    )?;
    truth.set_item(
        "gyro_bias_poly_rad_s",
        arr3(py, &truth_table.gyro_bias_poly_rad_s, 1.0),
    )?;
    truth.set_item(
        "gyro_scale_poly_ppm",
        arr3(py, &truth_table.gyro_scale_poly_ppm, 1.0),
    )?;
    out.set_item("truth", truth)?;
    let b = &r.data.bins;
    let data = PyDict::new(py);
    data.set_item(
        "position",
        PyArray1::from_vec(py, b.iter().map(|x| x.position as i64).collect()),
    )?;
    data.set_item(
        "imu_temp_c",
        PyArray1::from_vec(py, b.iter().map(|x| x.temp_c).collect()),
    )?;
    data.set_item(
        "imu_temp_meas_c",
        PyArray1::from_vec(py, b.iter().map(|x| x.temp_meas_c).collect()),
    )?;
    data.set_item(
        "dtdt_c_s",
        PyArray1::from_vec(py, b.iter().map(|x| x.dtdt_c_s).collect()),
    )?;
    data.set_item(
        "gyro_true_rad_s",
        vecs(py, b.iter().map(|x| x.gyro_true_rad_s)),
    )?;
    data.set_item(
        "accel_true_m_s2",
        vecs(py, b.iter().map(|x| x.accel_true_m_s2)),
    )?;
    data.set_item(
        "gyro_raw_rad_s",
        vecs(py, b.iter().map(|x| x.gyro_raw_rad_s)),
    )?;
    data.set_item(
        "accel_raw_m_s2",
        vecs(py, b.iter().map(|x| x.accel_raw_m_s2)),
    )?;
    data.set_item("average_s", r.data.average_s)?;
    out.set_item("data", data)?;
    out.set_item("chamber", ser_to_py(py, c.config())?)?;
    out.set_item("thermal", ser_to_py(py, t.config())?)?;
    out.set_item(
        "sensor",
        match &imu {
            Some(_) => "imu",
            None => "white",
        },
    )?;
    if let Some(p) = &imu {
        out.set_item("imu", ser_to_py(py, p.config())?)?;
    }
    Ok(out)
}

/// IMU temperature, its reading and the temperature-dependent errors along an
/// altitude profile sampled every `dt_s`.
#[pyfunction]
#[pyo3(signature = (alt_m, dt_s, thermal=None, seed=0, run=0))]
fn thermal_series<'py>(
    py: Python<'py>,
    alt_m: PyReadonlyArray1<'py, f64>,
    dt_s: f64,
    thermal: Option<&Bound<'py, PyAny>>,
    seed: u64,
    run: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let t = thermal_arg(thermal)?;
    let alt = alt_m
        .as_slice()
        .map_err(|_| bad_arg("alt_m: must be a contiguous 1-D float64 array"))?
        .to_vec();
    if alt.is_empty() {
        return Err(bad_arg("alt_m: empty"));
    }
    if let Some(i) = alt.iter().position(|h| !h.is_finite()) {
        return Err(bad_arg(format!("alt_m[{i}]: not a finite number")));
    }
    let s = py
        .detach(|| run_series(&t, &alt, dt_s, seed, run))
        .map_err(to_py)?;
    let n = s.temp_c.len();
    let d = PyDict::new(py);
    d.set_item(
        "t_s",
        PyArray1::from_vec(py, (1..=n).map(|k| k as f64 * dt_s).collect()),
    )?;
    d.set_item("imu_temp_c", PyArray1::from_vec(py, s.temp_c))?;
    d.set_item("imu_temp_meas_c", PyArray1::from_vec(py, s.temp_meas_c))?;
    d.set_item("dtdt_c_s", PyArray1::from_vec(py, s.dtdt_c_s))?;
    d.set_item("ambient_c", PyArray1::from_vec(py, s.ambient_c))?;
    d.set_item("accel_bias_m_s2", vecs(py, s.accel_bias_m_s2.into_iter()))?;
    d.set_item("accel_scale", vecs(py, s.accel_scale.into_iter()))?;
    d.set_item("gyro_bias_rad_s", vecs(py, s.gyro_bias_rad_s.into_iter()))?;
    d.set_item("gyro_scale", vecs(py, s.gyro_scale.into_iter()))?;
    Ok(d)
}

type ArrayPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Apply a compensation table to raw rates (or increments over `dt_s`) given
/// the temperature reading per sample; returns (gyro, accel) corrected.
#[pyfunction]
#[pyo3(signature = (table, temp_meas_c, gyro, accel, dt_s=None))]
fn thermal_compensate<'py>(
    py: Python<'py>,
    table: &Bound<'py, PyAny>,
    temp_meas_c: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    dt_s: Option<f64>,
) -> PyResult<ArrayPair<'py>> {
    let table = table_arg(table)?;
    let temp = temp_meas_c.as_array().to_vec();
    let n = temp.len();
    let mut g = rows_v3_len("gyro", &gyro, n)?;
    let mut a = rows_v3_len("accel", &accel, n)?;
    if let Some(dt) = dt_s {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad_arg(format!("dt_s: must be > 0, got {dt}")));
        }
    }
    py.detach(|| Compensator::new(&table, true).apply_series(&temp, &mut g, &mut a, dt_s));
    Ok((vecs(py, g.into_iter()), vecs(py, a.into_iter())))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(thermal_preset, m)?)?;
    m.add_function(wrap_pyfunction!(chamber_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(thermal_calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(thermal_series, m)?)?;
    m.add_function(wrap_pyfunction!(thermal_compensate, m)?)?;
    Ok(())
}
