//! Thermal compensation of recorded IMU data (flight logs, imported IMU
//! files): a vectorised pass of the core's `Compensator` over N samples,
//! corrected = (raw − b̂(T_meas)) / (1 + ŝ(T_meas)) (docs/arch-thermal.md).
//! Increments take each row's own interval, so logger jitter is exact.

use crate::convert::rows_v3_len;
use crate::errors::{bad_arg, to_py};
use insloop_core::attitude::V3;
use insloop_core::thermal::{CompensationTable, Compensator};
use numpy::ndarray::Array2;
use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

type ArrayPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

fn array<'py>(py: Python<'py>, v: &[V3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    PyArray2::from_owned_array(py, Array2::from_shape_vec((v.len(), 3), flat).expect("n×3"))
}

/// Compensate N samples of (gyro, accel) rates, or of (Δθ, Δv) increments
/// when `dt_s` (one interval per row, s) is given. `table_toml` is the text
/// of a compensation table (as `insloop calibrate` writes it); `source`
/// names it in errors. Returns the corrected (gyro, accel) arrays.
#[pyfunction]
#[pyo3(signature = (table_toml, source, temp_meas_c, gyro, accel, dt_s=None))]
fn compensate_imu<'py>(
    py: Python<'py>,
    table_toml: &str,
    source: &str,
    temp_meas_c: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    dt_s: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<ArrayPair<'py>> {
    let table = CompensationTable::from_toml_str(table_toml, source).map_err(to_py)?;
    let temp = temp_meas_c.as_array().to_vec();
    let n = temp.len();
    if let Some(i) = temp.iter().position(|t| !t.is_finite()) {
        return Err(bad_arg(format!(
            "imu_temp_c: row {i} is {} (not finite)",
            temp[i]
        )));
    }
    let mut g = rows_v3_len("gyro", &gyro, n)?;
    let mut a = rows_v3_len("accel", &accel, n)?;
    let dt = match dt_s {
        Some(d) => {
            let d = d.as_array().to_vec();
            if d.len() != n {
                return Err(bad_arg(format!("dt_s: {} values for {n} rows", d.len())));
            }
            if let Some(i) = d.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(bad_arg(format!("dt_s: row {i} is {} (must be > 0)", d[i])));
            }
            Some(d)
        }
        None => None,
    };
    py.detach(|| {
        let mut comp = Compensator::new(&table, true);
        for k in 0..n {
            match &dt {
                Some(d) => comp.apply_increments(temp[k], d[k], &mut g[k], &mut a[k]),
                None => comp.apply_rates(temp[k], &mut g[k], &mut a[k]),
            }
        }
    });
    Ok((array(py, &g), array(py, &a)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(compensate_imu, m)?)?;
    Ok(())
}
