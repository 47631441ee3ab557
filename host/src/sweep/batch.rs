//! Who runs a sweep's runs: the sweep's own threads ([`Threads`], `dimdem sweep` and `dimdem
//! advise`), or a caller's executor (the Python package's `dimdem.sweep(executor=…)`: a process
//! pool, Dask, MPI). The planning before and the reduction after are the same Rust either way,
//! and every run is the same function of its [`Task`], so the sweep's results do not depend on
//! who ran them.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::runs::{parallel, run_scene, RunResult};
use crate::error::InputError;
use crate::scene::Scene;

/// One run of a sweep, as it travels to a worker: the scene (as a checkpoint keeps it), the
/// directory its outputs and record go to (shared with the workers), whether it saves its
/// packing, and what a progress line calls it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// the scene's TOML text
    pub scene_text: String,
    /// the scene's name
    pub scene_source: String,
    /// the directory its relative paths are found in
    pub scene_dir: PathBuf,
    /// the scene was derived by the program
    pub scene_derived: bool,
    /// where the run writes
    pub dir: PathBuf,
    /// write the packing at the end of every stage (a preparation, whose packing the shear
    /// stages start from)
    pub save_packing: bool,
    /// the progress line's name of the run, when it has one
    pub label: Option<String>,
}

impl Task {
    /// The task of `scene` into `dir`.
    pub fn new(scene: &Scene, dir: PathBuf, save_packing: bool, label: Option<String>) -> Self {
        Self {
            scene_text: scene.text.clone(),
            scene_source: scene.source.clone(),
            scene_dir: scene.dir.clone(),
            scene_derived: scene.derived,
            dir,
            save_packing,
            label,
        }
    }

    /// Runs it, wherever it is (the scene read back from its text is the scene it was made of).
    pub fn run(&self) -> RunResult {
        let scene = Scene::parse_text(&self.scene_text, &self.scene_source, self.scene_dir.clone(), self.scene_derived);
        run_scene(scene, &self.dir, self.save_packing)
    }
}

/// Runs batches of tasks.
pub trait Batch {
    /// Runs every task once, in any order, on any worker; the result of each in its place, or
    /// `None` for a task that was not run (interrupted).
    fn run(&self, tasks: &[Task]) -> Vec<Option<RunResult>>;
}

/// The sweep's own threads, the first task first; each run that has a label says
/// `sweep: LABEL -> STATUS (WALL s)` to `progress` when it ends (the command line prints it on
/// stderr; the library itself prints nothing).
#[derive(Debug, Clone, Copy)]
pub struct Threads {
    /// worker threads
    pub threads: usize,
    /// where each labelled run's line goes
    pub progress: fn(&str),
}

impl Batch for Threads {
    fn run(&self, tasks: &[Task]) -> Vec<Option<RunResult>> {
        parallel(tasks, self.threads, |t| {
            let r = t.run();
            if let Some(label) = &t.label {
                (self.progress)(&format!("sweep: {label} -> {} ({:.1} s)", r.status, r.wall_s));
            }
            r
        })
    }
}

/// One run the sweep asks for: its scene (or why there is none), directory, `save_packing`
/// and label.
pub type Job = (Result<Scene, InputError>, PathBuf, bool, Option<String>);

/// Runs `jobs` on `batch`, in their order: the ones with a scene as tasks, the others'
/// failures recorded at once, without a run.
pub fn run_all(batch: &dyn Batch, jobs: Vec<Job>) -> Vec<Option<RunResult>> {
    let tasks = jobs
        .into_iter()
        .map(|(scene, dir, save, label)| match scene {
            Ok(s) => Ok(Task::new(&s, dir, save, label)),
            Err(e) => Err(Box::new(run_scene(Err(e), &dir, save))),
        })
        .collect();
    in_place(tasks, |tasks| batch.run(&tasks))
}

/// The `Ok` items run by `run` at once, the `Err` ones their own result: every result in its
/// item's place (`None` where `run` gives none).
pub fn in_place<T, R>(items: Vec<Result<T, Box<R>>>, run: impl FnOnce(Vec<T>) -> Vec<Option<R>>) -> Vec<Option<R>> {
    let mut out = Vec::with_capacity(items.len());
    let (mut todo, mut slots) = (Vec::new(), Vec::new());
    for (k, item) in items.into_iter().enumerate() {
        match item {
            Ok(t) => {
                todo.push(t);
                slots.push(k);
                out.push(None);
            }
            Err(r) => out.push(Some(*r)),
        }
    }
    for (k, r) in slots.into_iter().zip(run(todo)) {
        out[k] = r;
    }
    out
}
