//! Map engine errors to the Python exception tree defined in `insloop.errors`
//! (ConfigError and InputError are ValueError subclasses, all InsloopError).
//! A divergence of a run is a result (its status), not an exception; the core's
//! `Error::Diverged` only reaches Python as a plain InsloopError.

use insloop_core::Error;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

fn class_err(py: Python<'_>, class: &str, msg: String) -> PyErr {
    match py.import("insloop.errors").and_then(|m| m.getattr(class)) {
        Ok(cls) => match cls.call1((msg.clone(),)) {
            Ok(inst) => PyErr::from_value(inst),
            Err(_) => PyValueError::new_err(msg),
        },
        Err(_) => PyValueError::new_err(msg),
    }
}

pub fn to_py(e: Error) -> PyErr {
    Python::attach(|py| match &e {
        Error::Config { .. } => class_err(py, "ConfigError", e.to_string()),
        Error::Input { .. } => class_err(py, "InputError", e.to_string()),
        Error::Diverged(_) => match py
            .import("insloop.errors")
            .and_then(|m| m.getattr("InsloopError"))
        {
            Ok(cls) => cls
                .call1((e.to_string(),))
                .map(PyErr::from_value)
                .unwrap_or_else(|x| x),
            Err(_) => PyRuntimeError::new_err(e.to_string()),
        },
    })
}

/// Shorthand for a ValueError naming a bad argument.
pub fn bad_arg(msg: impl Into<String>) -> PyErr {
    Python::attach(|py| class_err(py, "InputError", msg.into()))
}
