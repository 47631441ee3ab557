//! `dimdem.run`: a scene prepared and run by the host library with the GIL released, on a
//! thread of its own; the calling thread waits, and when Python has a signal pending (Ctrl-C)
//! it asks the run to stop after its current step, through the run's reporter (so other runs
//! in the process go on). With `out`, the files of `dimdem run` are written as the run goes,
//! by the same sink, so they are the same bytes.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use dimdem::console::{Console, PROGRESS_EVERY};
use dimdem::output::Files;
use dimdem::run::{prepare, run as run_job, Failure, Outcome, Reporter, RunOptions, StageInfo};
use dimdem::scene::Scene;
use dimdem::view::View;
use dimdem_core::Measures;
use pyo3::prelude::*;

use crate::errors;
use crate::outcome::result;
use crate::scene::PyScene;

/// How often the waiting thread looks for a pending signal.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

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

/// Prepares `scene` and runs it into the sinks `opts` asks for (none without it).
fn prepare_and_run(scene: Scene, opts: Option<&RunOptions>, reporter: &mut Collect) -> Result<Outcome, Failure> {
    let job = prepare(scene)?;
    match opts {
        Some(o) => {
            let mut files = Files::create(o)?;
            run_job(job, &mut [&mut files], reporter)
        }
        None => run_job(job, &mut [], reporter),
    }
}

/// Runs on a thread of its own while this one, detached from Python, watches for signals.
fn supervise(scene: Scene, opts: Option<&RunOptions>, progress: bool) -> (Result<Outcome, Failure>, Vec<String>) {
    let stop = Arc::new(AtomicBool::new(false));
    let console = Console::new(progress, false, PROGRESS_EVERY);
    let mut reporter = Collect { warnings: Vec::new(), console, stop: stop.clone() };
    let waiter = std::thread::current();
    std::thread::scope(|s| {
        let worker = s.spawn(move || {
            let r = prepare_and_run(scene, opts, &mut reporter);
            waiter.unpark();
            (r, reporter.warnings)
        });
        while !worker.is_finished() {
            std::thread::park_timeout(SIGNAL_POLL);
            if !stop.load(Ordering::Relaxed) && Python::attach(|py| py.check_signals().is_err()) {
                stop.store(true, Ordering::Relaxed);
            }
        }
        worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

/// Runs `scene` (a `dimdem.Scene`) to its end and returns a `dimdem.Result`. See the
/// package's `dimdem.run` for the arguments.
#[pyfunction]
#[pyo3(signature = (scene, out = None, *, progress = false, checkpoint_every = None, keep_checkpoints = 1,
    vtk_every = None, vtk_unwrapped = false, save_packing = false))]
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
    let (done, warnings) = py.detach(|| supervise(scene, opts.as_ref(), progress));
    match done {
        Ok(outcome) => result(py, outcome, warnings, out),
        Err(Failure { error, outcome }) => {
            let partial = match outcome {
                Some(o) => Some(result(py, *o, warnings, out)?),
                None => None,
            };
            Err(errors::run_failed(py, &error, partial))
        }
    }
}
