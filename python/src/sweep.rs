//! `dimdem.sweep` and `dimdem.advise`: the host's planning and reduction, their runs handed to a
//! Python callable (the package's `dimdem.map` over any executor) as [`Task`]s, each run by
//! [`run_task`] wherever the executor puts it. The runs are the same function of their tasks,
//! so `sweep.csv`, `advice.json` and `advice.toml` are the command line's, wall times aside.

use std::cell::RefCell;
use std::path::PathBuf;

use dimdem::error::cannot_write;
use dimdem::sweep::{Batch, Knobs, Options, RunResult, Task};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::scene::PyScene;

/// Runs one task of a sweep (its JSON, as the sweep hands it out) with the GIL released and
/// returns its record as TOML text (which keeps NaN and infinity, as `run.toml` does).
#[pyfunction]
pub fn run_task(py: Python<'_>, task: &str) -> PyResult<String> {
    let task: Task = serde_json::from_str(task)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("not a dimdem sweep task: {e}")))?;
    let record = py.detach(|| task.run());
    toml::to_string(&record).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
}

/// A batch run by a Python callable: `run_batch(list of task JSON) -> list of record TOML (or
/// the exception of an item that failed)`. An exception of the whole call (Ctrl-C) is kept,
/// the batch's runs and every later batch's count as not run, and the exception is raised
/// when the sweep returns.
struct PyBatch<'py> {
    run_batch: Bound<'py, PyAny>,
    raised: RefCell<Option<PyErr>>,
}

impl Batch for PyBatch<'_> {
    fn run(&self, tasks: &[Task]) -> Vec<Option<RunResult>> {
        if self.raised.borrow().is_some() {
            return tasks.iter().map(|_| None).collect();
        }
        let texts: Vec<String> = tasks.iter().map(|t| serde_json::to_string(t).unwrap_or_default()).collect();
        let items: Vec<Bound<'_, PyAny>> = match self.run_batch.call1((texts,)).and_then(|r| r.extract()) {
            Ok(items) => items,
            Err(e) => {
                *self.raised.borrow_mut() = Some(e);
                return tasks.iter().map(|_| None).collect();
            }
        };
        let failed = |why: String| RunResult { status: "failed".into(), ..RunResult::not_run(&why) };
        let mut out: Vec<Option<RunResult>> = items
            .iter()
            .map(|item| match item.extract::<String>() {
                Ok(text) => Some(toml::from_str(&text).unwrap_or_else(|e| failed(format!("unreadable record: {e}")))),
                Err(_) => Some(failed(item.str().map_or_else(|_| "the worker failed".into(), |s| s.to_string()))),
            })
            .collect();
        out.resize(tasks.len(), None);
        out
    }
}

impl PyBatch<'_> {
    /// The exception a batch raised, if any.
    fn raised(&self) -> PyResult<()> {
        self.raised.borrow_mut().take().map_or(Ok(()), Err)
    }
}

/// What `dimdem sweep` and `dimdem advise` check before they run.
fn start(py: Python<'_>, scene: &PyScene, out: &PathBuf, replicas: Option<usize>) -> PyResult<Options> {
    dimdem::sweep::check(&scene.inner).map_err(|e| errors::input(py, &e))?;
    if replicas == Some(0) {
        let e = dimdem::error::InputError::new("replicas = 0: at least 1");
        return Err(errors::input(py, &e));
    }
    std::fs::create_dir_all(out).map_err(|e| errors::input(py, &cannot_write(out, e)))?;
    Ok(Options::for_scene(&scene.inner, None, replicas))
}

/// The sweep of `scene` into `out`, its runs on `run_batch`; returns `{"out", "warnings",
/// "noise_floor"}` (the rows are in `out/sweep.csv`).
#[pyfunction]
#[pyo3(signature = (scene, out, run_batch, replicas = None, knobs = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    scene: &PyScene,
    out: PathBuf,
    run_batch: Bound<'py, PyAny>,
    replicas: Option<usize>,
    knobs: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut opts = start(py, scene, &out, replicas)?;
    if let Some(list) = knobs {
        opts = opts.with_knobs(Knobs::parse(&list, "knobs").map_err(|e| errors::input(py, &e))?);
    }
    let batch = PyBatch { run_batch, raised: RefCell::new(None) };
    let rep = dimdem::sweep::sweep(&scene.inner, &out, opts, &batch);
    batch.raised()?;
    let rep = rep.map_err(|e| errors::run_failed(py, &e, None))?;
    let d = PyDict::new(py);
    d.set_item("out", out)?;
    d.set_item("warnings", rep.warnings)?;
    d.set_item("noise_floor", rep.noise_floor)?;
    Ok(d)
}

/// The advice for `scene` at `tolerance` into `out` (after its sweep, or from the finished
/// sweep in `from_dir`), its runs on `run_batch`; returns `{"out", "table"}` (the advice in
/// `out/advice.json` and `out/advice.toml`). With `sizes`, the sample-size advice instead
/// (`advise --sizes`: `out/size_advice.json` and `out/sizes.csv`).
#[pyfunction]
#[pyo3(signature = (scene, tolerance, out, run_batch, replicas = None, from_dir = None, sizes = false))]
#[allow(clippy::too_many_arguments)]
pub fn advise<'py>(
    py: Python<'py>,
    scene: &PyScene,
    tolerance: f64,
    out: PathBuf,
    run_batch: Bound<'py, PyAny>,
    replicas: Option<usize>,
    from_dir: Option<PathBuf>,
    sizes: bool,
) -> PyResult<Bound<'py, PyDict>> {
    dimdem::advise::check_tolerance(tolerance).map_err(|e| errors::input(py, &e))?;
    let opts = start(py, scene, &out, replicas)?;
    let batch = PyBatch { run_batch, raised: RefCell::new(None) };
    if sizes {
        if from_dir.is_some() {
            let e = dimdem::error::InputError::new(
                "from_dir: the size advice runs its own samples (give one or the other)",
            );
            return Err(errors::input(py, &e));
        }
        let k = replicas.unwrap_or(dimdem::advise::sizes::DEFAULT_REPLICAS);
        let advice = dimdem::advise::sizes::advise_sizes(&scene.inner, &out, tolerance, k, &batch);
        batch.raised()?;
        let advice = advice.map_err(|e| errors::run_failed(py, &e, None))?;
        let d = PyDict::new(py);
        d.set_item("out", out)?;
        d.set_item("table", dimdem::advise::sizes::table(&advice))?;
        return Ok(d);
    }
    let advice =
        dimdem::advise::advise(&scene.inner, from_dir.as_deref(), &out, tolerance, opts, &batch, &|l| eprintln!("{l}"));
    batch.raised()?;
    let advice = advice.map_err(|e| errors::run_failed(py, &e, None))?;
    let d = PyDict::new(py);
    d.set_item("out", out)?;
    d.set_item("table", dimdem::advise::table(&advice))?;
    Ok(d)
}
