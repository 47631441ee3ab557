//! Running a scene, as a library: a [`Job`] (a scene resolved with its particles,
//! [`prepare`], or a checkpoint to continue, [`resume`]) is run by [`run`] on the kernel its
//! scene asks for, stage by stage, and returns its [`Outcome`] in memory — the history (the
//! columns of `history.csv`), the summary (what `summary.json` holds) and the final packing.
//! What should be kept as the run goes is up to the caller: [`Sink`]s see every row, stage,
//! step and checkpoint (the files of `dimdem run` are one, [`crate::output::Files`]); progress
//! and warnings go to a [`Reporter`]. [`execute`] is `dimdem run`: the files of
//! [`RunOptions`] and the console.
//!
//! A run that fails keeps what it computed: the [`Failure`] carries the outcome up to the last
//! good step (when the run got as far as stepping), and the sinks were given everything before
//! it.

mod kernel;
mod options;
mod outcome;
mod prepare;
mod report;
pub mod room;
mod simulate;
mod sink;

use std::sync::atomic::AtomicBool;

pub(crate) use kernel::build_cell_world;
pub(crate) use kernel::{by_capacity, OnSize};
pub use kernel::{CAPACITIES, LARGEST, LARGEST_NOTE, PAIRS_PER_PARTICLE, RUN_STACK};
pub use options::{execute, Outputs, RunOptions, KEEP_CHECKPOINTS};
pub use outcome::Outcome;
pub use prepare::{job_of, prepare, resume, Job, Resume, MAX_CELLS_AWAY, MAX_CELL_DIAMETERS, MAX_INITIAL_OVERLAP};
pub use report::{Reporter, Silent, StageInfo};
pub(crate) use simulate::build_world;
pub use sink::Sink;

use crate::error::Error;

/// Set by the command line's Ctrl-C handler: every running simulation stops after its current
/// step, hands a checkpoint of it to its sinks, ends with status "interrupted", and returns.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// How a run ended when it did not end well: the error, and what was computed when the run had
/// started stepping.
#[derive(Debug)]
pub struct Failure {
    /// why
    pub error: Error,
    /// the outcome up to the last good step, when the run got as far as stepping
    pub outcome: Option<Box<Outcome>>,
}

impl<E: Into<Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Self { error: e.into(), outcome: None }
    }
}

/// Runs `job` to its end, handing what it computes to `sinks` (in order) and its progress and
/// warnings to `reporter`; returns the outcome in memory.
pub fn run(job: Job, sinks: &mut [&mut dyn Sink], reporter: &mut dyn Reporter) -> Result<Outcome, Failure> {
    kernel::run_on_kernel(job, (sinks, reporter))
}
