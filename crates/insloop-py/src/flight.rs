//! Bindings of the flight models: ISA, Dryden, trim (a closed-loop flight with
//! truth navigation is a scenario with `[navigation] source = "truth"`).
//! Conversion and errors only; the physics is in insloop-core.

use crate::convert;
use crate::errors::{bad_arg, to_py};
use insloop_core::aircraft::{trim as trim_core, Airframe, RigidBody, TrimCondition};
use insloop_core::attitude::{euler_from_c_nb, V3};
use insloop_core::environment::{
    AtmosphereConfig, Dryden, DrydenParams, Isa, Severity, TurbulenceConfig,
};
use insloop_core::flight::FlightConfig;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn severity(s: &str) -> PyResult<Severity> {
    Severity::parse(s).ok_or_else(|| {
        to_py(insloop_core::Error::config(
            "turbulence.severity",
            format!("unknown severity {s:?} (none, light, moderate, severe)"),
        ))
    })
}

/// U.S. Standard Atmosphere 1976 (−5 … 47 km geopotential) at geometric altitudes `alt_m` with an offset.
#[pyfunction]
#[pyo3(signature = (alt_m, temperature_offset_k = 0.0))]
fn isa<'py>(
    py: Python<'py>,
    alt_m: PyReadonlyArray1<'py, f64>,
    temperature_offset_k: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = AtmosphereConfig {
        temperature_offset_k,
    };
    cfg.validate("atmosphere").map_err(to_py)?;
    let model = Isa::new(&cfg);
    let h = alt_m
        .as_slice()
        .map_err(|_| bad_arg("alt_m must be contiguous"))?;
    if h.iter().any(|v| !v.is_finite()) {
        return Err(bad_arg("alt_m must be finite"));
    }
    for (i, &z) in h.iter().enumerate() {
        insloop_core::environment::atmosphere::check_altitude(z, &format!("alt_m[{i}]"))
            .map_err(to_py)?;
    }
    let s: Vec<_> = h.iter().map(|&z| model.sample(z)).collect();
    let d = PyDict::new(py);
    d.set_item(
        "temperature_k",
        s.iter()
            .map(|x| x.temperature_k)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "pressure_pa",
        s.iter()
            .map(|x| x.pressure_pa)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "density_kg_m3",
        s.iter()
            .map(|x| x.density_kg_m3)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "speed_of_sound_m_s",
        s.iter()
            .map(|x| x.speed_of_sound_m_s)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    Ok(d)
}

fn params_dict<'py>(
    py: Python<'py>,
    p: &DrydenParams,
    wingspan_m: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("sigma_u_m_s", p.sigma_u_m_s)?;
    d.set_item("sigma_v_m_s", p.sigma_v_m_s)?;
    d.set_item("sigma_w_m_s", p.sigma_w_m_s)?;
    d.set_item("l_u_m", p.l_u_m)?;
    d.set_item("l_v_m", p.l_v_m)?;
    d.set_item("l_w_m", p.l_w_m)?;
    d.set_item("sigma_p_rad_s", p.sigma_p_rad_s(wingspan_m))?;
    Ok(d)
}

/// MIL-F-8785C Dryden parameters at `alt_m` above ground (low altitude below
/// 1000 ft, medium/high altitude above 2000 ft, linear between).
#[pyfunction]
#[pyo3(signature = (alt_m, severity = "moderate", w20_m_s = None, wingspan_m = 2.8956))]
fn dryden_params<'py>(
    py: Python<'py>,
    alt_m: f64,
    severity: &str,
    w20_m_s: Option<f64>,
    wingspan_m: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = TurbulenceConfig {
        severity: self::severity(severity)?,
        w20_m_s,
        angular: true,
    };
    cfg.validate("turbulence").map_err(to_py)?;
    params_dict(py, &DrydenParams::at_height(alt_m, cfg.w20()), wingspan_m)
}

/// A Dryden gust series at constant height and airspeed (body axes).
#[pyfunction]
#[pyo3(signature = (n, dt_s, airspeed_m_s, alt_m, severity = "moderate", w20_m_s = None,
                    wingspan_m = 2.8956, seed = 0, run = 0))]
#[allow(clippy::too_many_arguments)]
fn dryden_series<'py>(
    py: Python<'py>,
    n: usize,
    dt_s: f64,
    airspeed_m_s: f64,
    alt_m: f64,
    severity: &str,
    w20_m_s: Option<f64>,
    wingspan_m: f64,
    seed: u64,
    run: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = TurbulenceConfig {
        severity: self::severity(severity)?,
        w20_m_s,
        angular: true,
    };
    cfg.validate("turbulence").map_err(to_py)?;
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return Err(bad_arg("dt_s must be > 0"));
    }
    if !(5.0..300.0).contains(&airspeed_m_s) {
        return Err(bad_arg("airspeed_m_s must be within [5, 300)"));
    }
    if wingspan_m.is_nan() || wingspan_m <= 0.0 {
        return Err(bad_arg("wingspan_m must be > 0"));
    }
    if n > 100_000_000 {
        return Err(bad_arg("n must be ≤ 1e8"));
    }
    let (series, params) = py.detach(|| {
        let mut d = Dryden::new(&cfg, wingspan_m, dt_s, alt_m, airspeed_m_s, seed, run);
        (d.series(n, alt_m, airspeed_m_s), d.params())
    });
    let out: Vec<Vec<f64>> = (0..6)
        .map(|k| {
            series
                .iter()
                .map(|s| if k < 3 { s.vel_b[k] } else { s.rate_b[k - 3] })
                .collect()
        })
        .collect();
    let d = PyDict::new(py);
    for (name, v) in ["u_m_s", "v_m_s", "w_m_s", "p_rad_s", "q_rad_s", "r_rad_s"]
        .iter()
        .zip(out)
    {
        d.set_item(*name, v.into_pyarray(py))?;
    }
    d.set_item("params", params_dict(py, &params, wingspan_m)?)?;
    Ok(d)
}

/// Trim for level flight (still air).
#[pyfunction]
#[pyo3(signature = (airspeed_m_s = 25.0, alt_m = 300.0, lat_deg = 55.75, heading_deg = 0.0,
                    airframe = "aerosonde", earth = "krasovsky", temperature_offset_k = 0.0))]
#[allow(clippy::too_many_arguments)]
fn trim<'py>(
    py: Python<'py>,
    airspeed_m_s: f64,
    alt_m: f64,
    lat_deg: f64,
    heading_deg: f64,
    airframe: &str,
    earth: &str,
    temperature_offset_k: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let af = Airframe::by_name_or_path(airframe).map_err(to_py)?;
    let earth = convert::earth(earth)?;
    let atm = AtmosphereConfig {
        temperature_offset_k,
    };
    atm.validate("atmosphere").map_err(to_py)?;
    let rb = RigidBody::new(af, earth, V3::zeros());
    let c = TrimCondition {
        lat: lat_deg.to_radians(),
        lon: 0.0,
        alt_m,
        course: heading_deg.to_radians(),
        airspeed_m_s,
        density_kg_m3: Isa::new(&atm).density(alt_m),
    };
    let t = trim_core(&rb, &c).map_err(to_py)?;
    let e = euler_from_c_nb(&t.state.c_nb());
    let d = PyDict::new(py);
    d.set_item("alpha_rad", t.alpha)?;
    d.set_item("beta_rad", t.beta)?;
    d.set_item("elevator_rad", t.controls.elevator)?;
    d.set_item("aileron_rad", t.controls.aileron)?;
    d.set_item("rudder_rad", t.controls.rudder)?;
    d.set_item("throttle", t.controls.throttle)?;
    d.set_item("pitch_rad", e.pitch)?;
    d.set_item("roll_rad", e.roll)?;
    d.set_item("residual_accel_m_s2", t.residual_accel_m_s2)?;
    d.set_item("residual_ang_accel_rad_s2", t.residual_ang_accel_rad_s2)?;
    Ok(d)
}

/// The default flight configuration as TOML text (a template for users).
#[pyfunction]
fn flight_config_default() -> PyResult<String> {
    FlightConfig::default().to_toml().map_err(to_py)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(isa, m)?)?;
    m.add_function(wrap_pyfunction!(dryden_params, m)?)?;
    m.add_function(wrap_pyfunction!(dryden_series, m)?)?;
    m.add_function(wrap_pyfunction!(trim, m)?)?;
    m.add_function(wrap_pyfunction!(flight_config_default, m)?)?;
    Ok(())
}
