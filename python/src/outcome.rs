//! A run's [`Outcome`] as a `dimdem.Result` (`python/dimdem/result.py`): the history's columns
//! as NumPy arrays that take over the history's own vectors (no copy), the summary as the JSON
//! text of `summary.json` (the `Result` reads it into a dict), the final packing as arrays.

use std::path::PathBuf;

use dimdem::packing::Packing;
use dimdem::run::Outcome;
use dimdem_core::Particle;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The spheres and cell of `p` as arrays: `position`, `velocity`, `spin` (N×3), `radius` (N),
/// `cell` (3), `matrix` (3×3, rows; `None` for a box). Dimensionless (L0, L0/T0, 1/T0), as
/// `final_packing.csv`.
pub(crate) fn packing<'py>(py: Python<'py>, p: &Packing) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = p.particles.len();
    let rows = |f: &dyn Fn(&Particle) -> [f64; 3]| -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = p.particles.iter().flat_map(f).collect();
        Ok(PyArray1::from_vec(py, flat).reshape([n, 3])?.into_any())
    };
    d.set_item("position", rows(&|q| q.position)?)?;
    d.set_item("velocity", rows(&|q| q.velocity)?)?;
    d.set_item("spin", rows(&|q| q.spin)?)?;
    d.set_item("radius", PyArray1::from_vec(py, p.particles.iter().map(|q| q.radius).collect()))?;
    d.set_item("cell", p.cell.map(|c| PyArray1::from_vec(py, c.to_vec())))?;
    let matrix = match p.matrix {
        Some(m) => Some(PyArray1::from_vec(py, m.iter().flatten().copied().collect()).reshape([3, 3])?),
        None => None,
    };
    d.set_item("matrix", matrix)?;
    Ok(d)
}

/// `outcome` as a `dimdem.Result`, with the run's end state when kept, its `warnings` and its
/// output directory `out`.
pub fn result<'py>(
    py: Python<'py>,
    outcome: Outcome,
    state: Option<Vec<u8>>,
    warnings: Vec<String>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let summary = serde_json::to_string_pretty(&outcome.summary)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let final_packing = packing(py, &outcome.final_packing)?;
    let snapshot = state.map(|b| pyo3::types::PyBytes::new(py, &b));
    let (kinds, columns) = outcome.history.into_columns();
    let history = PyDict::new(py);
    for (name, values) in columns {
        history.set_item(name, PyArray1::from_vec(py, values))?;
    }
    let class = py.import("dimdem.result")?.getattr("Result")?;
    class.call1((history, kinds, summary, final_packing, warnings, out, snapshot))
}
