//! `dimdem.run`: a scene prepared and run by the host library with the GIL released, on a
//! thread of its own ([`crate::watch`]); on Ctrl-C the run is asked to stop after its current
//! step through its reporter (so other runs in the process go on). With `out`, the files of `dimdem run` are written as the run goes,
//! by the same sink, so they are the same bytes.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use dimdem::console::{Console, PROGRESS_EVERY};
use dimdem::output::{EndState, Files};
use dimdem::run::{prepare, run as run_job, Failure, Outcome, Reporter, RunOptions, StageInfo};
use dimdem::scene::Scene;
use dimdem::view::View;
use dimdem_core::Measures;
use pyo3::prelude::*;

use crate::errors;
use crate::outcome::result;
use crate::scene::PyScene;
use crate::watch::watched;

/// The reporter of a run from Python: the warnings kept for the `Result`, the progress bar on
/// stderr when asked for, and the stop flag the waiting thread sets on Ctrl-C.
struct Collect {
    warnings: Vec<String>,
    console: Console,
    stop: Arc<AtomicBool>,
}

impl Reporter for Collect {
    fn warning(&mut self, message: &str) {
        self.warnings.push(message.strip_prefix("warning: ").unwrap_or(message).to_string());
    }
    fn stage_started(&mut self, stage: &StageInfo) {
        self.console.stage_started(stage);
    }
    fn stepped(&mut self, w: &dyn View) {
        self.console.stepped(w);
    }
    fn row(&mut self, m: &Measures) {
        self.console.row(m);
    }
    fn stage_ended(&mut self) {
        self.console.stage_ended();
    }
    fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Prepares `scene` and runs it into the sinks `opts` asks for (none without it), its end
/// state kept when `keep_state`.
fn prepare_and_run(
    scene: Scene,
    opts: Option<&RunOptions>,
    keep_state: bool,
    reporter: &mut Collect,
) -> (Result<Outcome, Failure>, Option<Vec<u8>>) {
    let job = match prepare(scene) {
        Ok(job) => job,
        Err(e) => return (Err(e.into()), None),
    };
    let mut files = match opts.map(|o| Files::create(o, &job)).transpose() {
        Ok(f) => f,
        Err(e) => return (Err(e.into()), None),
    };
    if let Some(cleared) = files.as_ref().map(Files::cleared).filter(|c| !c.is_empty()) {
        let dir = opts.map_or_else(String::new, |o| o.out.display().to_string());
        reporter
            .warning(&format!("notice: {dir}: removed what an earlier run had written there: {}", cleared.join(", ")));
    }
    let mut end = EndState::default();
    let mut sinks: Vec<&mut dyn dimdem::run::Sink> = Vec::new();
    if let Some(f) = files.as_mut() {
        sinks.push(f);
    }
    if keep_state {
        sinks.push(&mut end);
    }
    let r = run_job(job, &mut sinks, reporter);
    (r, end.bytes)
}

/// What a run from Python gives back: its outcome, its end state when kept, its warnings.
type Ran = (Result<Outcome, Failure>, Option<Vec<u8>>, Vec<String>);

/// Runs `scene` on a thread of its own, stopped by Ctrl-C.
fn supervise(scene: Scene, opts: Option<&RunOptions>, keep_state: bool, progress: bool) -> Ran {
    let stop = Arc::new(AtomicBool::new(false));
    let console = Console::new(progress, false, PROGRESS_EVERY);
    let mut reporter = Collect { warnings: Vec::new(), console, stop: stop.clone() };
    watched(&stop, move || {
        let (r, state) = prepare_and_run(scene, opts, keep_state, &mut reporter);
        (r, state, reporter.warnings)
    })
}

/// Runs `scene` (a `dimdem.Scene`) to its end and returns a `dimdem.Result`. The package's
/// `dimdem.run` states the arguments and their defaults (here every one is given).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    scene: &PyScene,
    out: Option<PathBuf>,
    progress: bool,
    checkpoint_every: Option<u64>,
    keep_checkpoints: usize,
    vtk_every: Option<u64>,
    vtk_unwrapped: bool,
    save_packing: bool,
    keep_state: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let opts = out.clone().map(|dir| RunOptions {
        checkpoint_every,
        keep_checkpoints,
        vtk_every,
        vtk_unwrapped,
        save_packing,
        ..RunOptions::quiet(dir)
    });
    let scene = scene.inner.clone();
    let (done, state, warnings) = py.detach(|| supervise(scene, opts.as_ref(), keep_state, progress));
    match done {
        Ok(outcome) => result(py, outcome, state, warnings, out),
        Err(Failure { error, outcome }) => {
            let partial = match outcome {
                Some(o) => Some(result(py, *o, state, warnings, out)?),
                None => None,
            };
            Err(errors::run_failed(py, &error, partial))
        }
    }
}
