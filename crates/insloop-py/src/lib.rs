//! PyO3 bindings of insloop-core: conversion, errors, GIL release. No physics here.

use pyo3::prelude::*;

mod budget;
mod compensate;
mod convert;
mod errors;
mod flight;
mod imu;
mod interrupt;
mod montecarlo;
mod nav;
mod sim;
mod thermal;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("__build__", env!("INSLOOP_BUILD"))?;
    nav::register(m)?;
    sim::register(m)?;
    imu::register(m)?;
    flight::register(m)?;
    thermal::register(m)?;
    montecarlo::register(m)?;
    compensate::register(m)?;
    budget::register(m)?;
    interrupt::register(m)?;
    Ok(())
}
