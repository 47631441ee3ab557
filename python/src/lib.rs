//! # dimdem from Python
//!
//! The extension module `dimdem._dimdem`: a thin layer over the host library (`dimdem`). A
//! scene is the host's [`dimdem::scene::Scene`] ([`scene::PyScene`]); a run is the host's
//! [`dimdem::run::run`] with the GIL released, its outcome handed to Python as NumPy arrays
//! moved out of the history without a copy ([`run`]); bad input raises the Python package's
//! `dimdem.InputError` (a `ValueError`) with the command line's one-line message
//! ([`errors`]); the calculator is [`units::units`]. What Python adds (the `Result` class,
//! batches over executors) lives in `python/dimdem/`.
#![forbid(unsafe_code)]
#![allow(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

use pyo3::prelude::*;

mod cell;
mod errors;
mod outcome;
mod run;
mod scene;
mod sweep;
mod units;
mod watch;

/// The compiled core of the `dimdem` package (import `dimdem`, not this module).
#[pymodule]
fn _dimdem(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scene::PyScene>()?;
    m.add_class::<cell::PyCell>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(units::units, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::advise, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::run_task, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("COLUMNS", dimdem::output::COLUMNS.to_vec())?;
    Ok(())
}
