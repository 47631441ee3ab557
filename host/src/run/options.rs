//! `dimdem run`: a run with the files of its options ([`crate::output::Files`]) and the console
//! ([`crate::console::Console`]).

use std::path::PathBuf;

use crate::console::{Console, PROGRESS_EVERY};
use crate::output::Files;

use super::{run, Failure, Job, Outcome};

/// Options of `dimdem run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// output directory
    pub out: PathBuf,
    /// draw a progress bar on stderr
    pub progress: bool,
    /// write a checkpoint every K steps
    pub checkpoint_every: Option<u64>,
    /// print the warnings (the scene's, the kernel's: stability margin, heuristic unsafe) on stderr
    pub warnings: bool,
    /// how many of the run's newest checkpoints are kept (older ones are removed)
    pub keep_checkpoints: usize,
    /// when stderr is not a terminal, the interval between progress lines
    pub progress_every: std::time::Duration,
    /// VTK snapshots every K steps (overrides the scene's `[output] vtk_every`)
    pub vtk_every: Option<u64>,
    /// VTK positions continuous across the periodic boundary (else wrapped into the cell)
    pub vtk_unwrapped: bool,
    /// write the packing at the end of every stage (`packing-stageK.csv`, `.txt`)
    pub save_packing: bool,
}

impl RunOptions {
    /// Options for a run into `out` with no checkpoints and nothing printed (sweeps, tests).
    pub fn quiet(out: PathBuf) -> Self {
        Self {
            out,
            progress: false,
            checkpoint_every: None,
            warnings: false,
            keep_checkpoints: 1,
            progress_every: PROGRESS_EVERY,
            vtk_every: None,
            vtk_unwrapped: false,
            save_packing: false,
        }
    }
}

/// Runs `job` as `dimdem run` does: every file of `opts` written as the run goes (a failed run
/// keeps them), progress and warnings on stderr as `opts` asks.
pub fn execute(job: Job, opts: &RunOptions) -> Result<Outcome, Failure> {
    let mut files = Files::create(opts)?;
    let mut console = Console::new(opts.progress, opts.warnings, opts.progress_every);
    run(job, &mut [&mut files], &mut console)
}
