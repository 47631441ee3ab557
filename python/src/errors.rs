//! The host's errors as the Python package's exceptions (`python/dimdem/errors.py`): bad
//! input is `dimdem.InputError` (a `ValueError`) carrying `file`, `line` and `key`; a run that
//! failed is `dimdem.RunError` carrying `status`, `exit_code` and the `result` computed up to
//! its last good step; Ctrl-C is `dimdem.Interrupted` (also a `KeyboardInterrupt`), with the
//! `checkpoint` to resume from when one was written. Every message is the command line's.

use dimdem::error::{Error, InputError};
use pyo3::prelude::*;

/// The exception class `name` of `dimdem.errors`.
fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("dimdem.errors")?.getattr(name)
}

/// `dimdem.InputError` for `e`, with its location.
pub fn input(py: Python<'_>, e: &InputError) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let x = class(py, "InputError")?.call1((e.to_string(),))?;
        x.setattr("file", e.file.clone())?;
        x.setattr("line", e.line)?;
        x.setattr("key", e.key.clone())?;
        Ok(PyErr::from_value(x))
    };
    build().unwrap_or_else(|err| err)
}

/// The exception for a run that ended with `error`, carrying `result` (a `dimdem.Result` of
/// what was computed, or `None`).
pub fn run_failed(py: Python<'_>, error: &Error, result: Option<Bound<'_, PyAny>>) -> PyErr {
    if let Error::Input(e) = error {
        return input(py, e);
    }
    let build = || -> PyResult<PyErr> {
        let name = if matches!(error, Error::Interrupted { .. }) { "Interrupted" } else { "RunError" };
        let x = class(py, name)?.call1((error.to_string(),))?;
        x.setattr("status", error.status())?;
        x.setattr("exit_code", error.exit_code())?;
        x.setattr("result", result)?;
        let checkpoint = match error {
            Error::Interrupted { checkpoint, .. } => checkpoint.clone(),
            _ => None,
        };
        x.setattr("checkpoint", checkpoint)?;
        Ok(PyErr::from_value(x))
    };
    build().unwrap_or_else(|err| err)
}
