//! `dimdem.Cell`: the host's [`Cell`] driven from Python, step by step, with the GIL released
//! while it steps. Values are dimensionless (L0, T0, E; stresses compression positive, as in
//! the history).

use std::collections::HashMap;

use dimdem::cell::{Cell, Loading, Until, COMPONENT_NAMES};
use dimdem::error::InputError;
use dimdem_core::{Mat3, Measures};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use crate::errors;
use crate::scene::PyScene;
use crate::watch::watched;

/// A periodic cell of spheres driven step by step: a scene's packing, or a run's final state,
/// deformed call by call under a velocity gradient with chosen stress components held by the
/// servo. For scripts and for coupling to other codes (FEM×DEM: one cell per Gauss point).
#[pyclass(module = "dimdem", name = "Cell")]
#[derive(Debug)]
pub struct PyCell {
    inner: Cell,
}

fn rows<'py>(py: Python<'py>, m: &[[f64; 3]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([m.len(), 3])?.into_any())
}

fn vector<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.to_vec()).into_any()
}

/// The measures as a dict, named as the history's columns where they are one.
fn measures<'py>(py: Python<'py>, m: &Measures) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", m.step)?;
    d.set_item("t", m.time)?;
    d.set_item("stress", rows(py, &m.stress)?)?;
    d.set_item("principal", vector(py, &m.principal))?;
    for (k, v) in [
        ("p", m.p),
        ("q", m.q),
        ("q_over_p", m.q_over_p),
        ("eps_a", m.eps_a),
        ("eps_v", m.eps_v),
        ("ufr", m.ufr),
        ("z", m.z),
        ("z_mech", m.z_mech),
        ("phi", m.solid_fraction),
        ("ke", m.kinetic),
        ("elastic", m.elastic),
        ("work", m.boundary_work),
        ("damping", m.damping_loss),
        ("friction", m.friction_loss),
        ("mindlin", m.mindlin_loss),
        ("rolling", m.rolling_loss),
        ("dt", m.dt),
        ("dt_crit_paper", m.dt_crit_paper),
        ("dt_crit_rigorous", m.dt_crit_rigorous),
        ("dt_over_dt_crit", m.dt_over_dt_crit()),
        ("max_overlap", m.max_overlap),
    ] {
        d.set_item(k, v)?;
    }
    d.set_item("contacts", m.contacts)?;
    d.set_item("sliding", m.sliding)?;
    d.set_item("flips", m.flips)?;
    d.set_item("strain", vector(py, &m.strain))?;
    d.set_item("shear_strain", vector(py, &m.shear_strain))?;
    d.set_item("cell_matrix", rows(py, &m.cell_matrix)?)?;
    d.set_item("deformation_gradient", rows(py, &m.deformation_gradient)?)?;
    Ok(d)
}

/// The held components of `stress` ({"xx": σ̃, ...}) by index, or the first unknown name.
fn held(stress: Option<HashMap<String, f64>>) -> Result<Vec<(usize, f64)>, InputError> {
    let mut out = Vec::new();
    for (name, v) in stress.unwrap_or_default() {
        let Some(k) = COMPONENT_NAMES.iter().position(|&c| c == name) else {
            let msg = format!("component {name:?}: allowed {}", COMPONENT_NAMES.join(", "));
            return Err(InputError::at("cell", None, Some("`stress`".into()), msg));
        };
        out.push((k, v));
    }
    out.sort_by_key(|&(k, _)| k);
    Ok(out)
}

#[pymethods]
impl PyCell {
    /// The cell of `scene`'s packing (generated or read), prepared as a run's first step is;
    /// no stage is run.
    #[staticmethod]
    fn from_scene(py: Python<'_>, scene: &PyScene) -> PyResult<Self> {
        let scene = scene.inner.clone();
        py.detach(|| Cell::new(scene)).map(|inner| Self { inner }).map_err(|e| errors::input(py, &e))
    }

    /// The cell of a finished run's final state (its `snapshot`): the contacts and their
    /// histories as the run left them, so the cell continues the run bit for bit.
    #[staticmethod]
    fn from_result(py: Python<'_>, result: &Bound<'_, PyAny>) -> PyResult<Self> {
        let data: Option<Vec<u8>> = result.getattr("snapshot")?.extract()?;
        let Some(data) = data else {
            let e = InputError::at(
                "result",
                None,
                Some("`snapshot`".into()),
                "the run kept no end state: run it with keep_state=True",
            );
            return Err(errors::input(py, &e));
        };
        Self::restore(py, &data, "<result>")
    }

    /// The cell of the packing file at `path` (CSV or Yade text, as a scene's
    /// `[particles] packing`) with `scene`'s material and numerics; `cell` = [lx, ly, lz] when
    /// the file states no `# cell` line.
    #[staticmethod]
    #[pyo3(signature = (path, scene, cell = None))]
    fn from_packing(
        py: Python<'_>,
        path: std::path::PathBuf,
        scene: &PyScene,
        cell: Option<[f64; 3]>,
    ) -> PyResult<Self> {
        let particles = PyDict::new(py);
        particles.set_item("packing", std::path::absolute(&path).unwrap_or(path).display().to_string())?;
        if let Some(c) = cell {
            particles.set_item("cell", c.to_vec())?;
        }
        let changes = PyDict::new(py);
        changes.set_item("particles", particles)?;
        let d = scene.to_dict(py)?;
        d.set_item("particles", changes.get_item("particles")?)?;
        let scene = PyScene::from_dict(py, &d, Some(scene.inner.dir.clone()))?;
        Self::from_scene(py, &scene)
    }

    /// The cell of the bytes of `snapshot()` (or of a checkpoint file's), continuing bit for
    /// bit.
    #[staticmethod]
    #[pyo3(signature = (data, name = "<snapshot>"))]
    fn restore(py: Python<'_>, data: &[u8], name: &str) -> PyResult<Self> {
        let data = data.to_vec();
        py.detach(|| Cell::restore(&data, name)).map(|inner| Self { inner }).map_err(|e| errors::input(py, &e))
    }

    /// Deforms the cell under the velocity gradient `velocity_gradient` (3×3, 1/T0, extension
    /// positive, v = L·x; default zero) for `steps` steps or a `duration` (T0), holding the
    /// stress components of `stress` ({"xx": σ̃, ..., "xy": σ̃}, units of E, compression
    /// positive) by the servo meanwhile (their entries of L are then ignored), at most
    /// `servo_max_rate` (default ten times L's largest rate, at least 1e-3). Returns the steps
    /// taken. A loading given again goes on where it was (the servo keeps its state), so calls
    /// of few steps give the bits of one long call. Ctrl-C stops it after its current step and
    /// raises `Interrupted`, the cell as that step left it.
    #[pyo3(signature = (velocity_gradient = None, steps = None, *, duration = None, stress = None, servo_max_rate = None))]
    fn deform(
        &mut self,
        py: Python<'_>,
        velocity_gradient: Option<[[f64; 3]; 3]>,
        steps: Option<u64>,
        duration: Option<f64>,
        stress: Option<HashMap<String, f64>>,
        servo_max_rate: Option<f64>,
    ) -> PyResult<u64> {
        let until = match (steps, duration) {
            (Some(n), None) => Until::Steps(n),
            (None, Some(d)) => Until::Duration(d),
            _ => {
                let e = InputError::at("cell", None, None, "give either `steps` or `duration`");
                return Err(errors::input(py, &e));
            }
        };
        let held = held(stress).map_err(|e| errors::input(py, &e))?;
        let l: Mat3 = velocity_gradient.unwrap_or([[0.0; 3]; 3]);
        let loading = Loading { velocity_gradient: l, held, until, servo_max_rate };
        let stop = self.inner.stop_flag();
        let inner = &mut self.inner;
        let done = py.detach(|| watched(&stop, || inner.deform(&loading)));
        let warnings = self.inner.take_warnings();
        if !warnings.is_empty() {
            let w = py.import("warnings")?;
            for m in warnings {
                let m = m.strip_prefix("warning: ").unwrap_or(&m).to_string();
                w.call_method1("warn", (m, py.get_type::<pyo3::exceptions::PyRuntimeWarning>()))?;
            }
        }
        done.map_err(|e| errors::run_failed(py, &e, None))
    }

    /// The stress tensor σ̃ (3×3, units of E, compression positive) of the present state.
    #[getter]
    fn stress<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.inner.measure().stress)
    }

    /// Every measure of the present state, named as the history's columns where they are one
    /// (p, q, q_over_p, eps_a, eps_v, ufr, z, z_mech, phi, ke, elastic, work, damping, friction,
    /// mindlin, rolling, dt, dt_over_dt_crit), with the stress and principal stresses, the
    /// strains, the cell matrix and the deformation gradient as arrays.
    fn measures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        measures(py, &self.inner.measure())
    }

    /// The homogenised contact stiffness (6×6, Voigt order xx, yy, zz, yz, xz, xy,
    /// engineering shear strains; units of E) of the present contacts, every contact's springs
    /// following the affine strain (Yade's getStressAndTangent); see docs/PHYSICS.md.
    fn tangent<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let c = self.inner.tangent();
        let flat: Vec<f64> = c.iter().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([6, 6])?.into_any())
    }

    /// The spheres now: position (wrapped into the cell), velocity (relative to the affine
    /// flow), spin (N×3), radius (N), and the cell matrix h (3×3 rows, columns the cell
    /// vectors). L0, L0/T0, 1/T0.
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (p, h) = self.inner.with_view(|v| (dimdem::view::packing_of(v, 1.0, 1.0), v.cell().h));
        let d = crate::outcome::packing(py, &p)?;
        d.set_item("matrix", rows(py, &h)?)?;
        Ok(d)
    }

    /// The damping ratio ξ of the steps to come (the scene's `damping_ratio` at first).
    fn set_damping_ratio(&mut self, py: Python<'_>, xi: f64) -> PyResult<()> {
        self.inner.set_damping_ratio(xi).map_err(|e| errors::input(py, &e))
    }

    /// Cundall's local damping α_l of the steps to come (0 <= α_l < 1; the scene's
    /// `local_damping` at first, 0 by default), as Yade's `NewtonIntegrator(damping=α_l)`.
    fn set_local_damping(&mut self, py: Python<'_>, alpha: f64) -> PyResult<()> {
        self.inner.set_local_damping(alpha).map_err(|e| errors::input(py, &e))
    }

    /// The restitution e of the contact dashpots of the steps to come (0 < e <= 1, 1: none;
    /// the scene's `[material] restitution` at first), as LIGGGHTS's `model hertz` and
    /// Yade's `MindlinPhys(en=e)`.
    fn set_restitution(&mut self, py: Python<'_>, e: f64) -> PyResult<()> {
        self.inner.set_restitution(e).map_err(|err| errors::input(py, &err))
    }

    /// Strains counted from here on.
    fn reset_strain(&mut self) {
        self.inner.reset_strain();
    }

    /// The cell's whole state as bytes (the checkpoint format): `Cell.restore(b)` continues
    /// bit for bit, here or in another process.
    fn snapshot<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let inner = &mut self.inner;
        let bytes = py.detach(|| inner.snapshot());
        PyBytes::new(py, &bytes)
    }

    /// Steps taken since the cell's world was made.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.with_view(|v| v.steps())
    }

    /// t̃ (T0).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.with_view(|v| v.time())
    }

    /// Δt̃ of the next step.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    fn __len__(&self) -> usize {
        self.inner.with_view(|v| v.len())
    }

    /// Pickles as its snapshot.
    fn __reduce__<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let bytes = self.snapshot(py);
        Ok((py.get_type::<Self>().getattr("restore")?, (bytes,).into_pyobject(py)?))
    }

    fn __repr__(&self) -> String {
        format!("dimdem.Cell({} spheres, step {}, scene {:?})", self.__len__(), self.steps(), self.inner.scene().source)
    }
}
