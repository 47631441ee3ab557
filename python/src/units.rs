//! `dimdem.units`: the paper's dimensionless calculator (`dimdem units`), returning the dict of
//! `dimdem units --json`.

use dimdem::units::{compute, UnitsInput, DEFAULT_POISSON};
use pyo3::prelude::*;

use crate::errors;

/// The characteristic scales of a sample (Yousefi & Ng 2017, section 2), SI in, the keys of
/// `dimdem units --json` out: T0 = L0·√(ρ/E) (`t0_s`), Δt_c = 2·R_min·√(ρ/E) (`dt_c_s`),
/// Δt̃_c = 2·R_min/L0, and with their inputs ε̇̃ = ε̇·T0, α̃ = α·T0, ξ, σ̃ = σ/E, the inertial
/// number I = ε̇̃·d̃/√σ̃ (d = 2·R_min), the steps to `strain` and the size ratio R_max/R_min.
/// `poisson` defaults to 0.3, `l0` to 2·R_min, `dt_fraction` (Δt/Δt_c) to 1. Bad values raise
/// `dimdem.InputError` with the command line's message (naming its flag).
#[pyfunction]
#[pyo3(signature = (*, density, youngs, r_min, poisson = None, r_max = None, l0 = None, strain_rate = None,
    stress = None, xi = None, alpha = None, strain = None, dt_fraction = None))]
#[allow(clippy::too_many_arguments)]
pub fn units<'py>(
    py: Python<'py>,
    density: f64,
    youngs: f64,
    r_min: f64,
    poisson: Option<f64>,
    r_max: Option<f64>,
    l0: Option<f64>,
    strain_rate: Option<f64>,
    stress: Option<f64>,
    xi: Option<f64>,
    alpha: Option<f64>,
    strain: Option<f64>,
    dt_fraction: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let poisson = poisson.unwrap_or(DEFAULT_POISSON);
    let i =
        UnitsInput { density, youngs, poisson, r_min, r_max, l0, strain_rate, stress, xi, alpha, strain, dt_fraction };
    let o = compute(&i).map_err(|e| errors::input(py, &e))?;
    let text = serde_json::to_string(&o).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}
