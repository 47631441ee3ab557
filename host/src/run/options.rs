//! `dimdem run`: a run with the files of its options ([`crate::output::Files`]) and the console
//! ([`crate::console::Console`]).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::console::{Console, PROGRESS_EVERY};
use crate::output::Files;

use super::{run, Failure, Job, Outcome, Reporter as _};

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

/// How many of a run's newest checkpoints `dimdem run` keeps unless told (`--keep-checkpoints`).
pub const KEEP_CHECKPOINTS: usize = 3;

/// The output options a run's checkpoints carry, so that a resume goes on writing what the run
/// wrote: its checkpoints, VTK snapshots and stage packings (unless the resume's own options
/// say otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Outputs {
    /// `--checkpoint-every`
    pub checkpoint_every: Option<u64>,
    /// `--keep-checkpoints`
    pub keep_checkpoints: usize,
    /// `--vtk-every`
    pub vtk_every: Option<u64>,
    /// `--vtk-unwrapped`
    pub vtk_unwrapped: bool,
    /// `--save-packing`
    pub save_packing: bool,
}

impl RunOptions {
    /// The output options a checkpoint of this run carries.
    pub fn outputs(&self) -> Outputs {
        Outputs {
            checkpoint_every: self.checkpoint_every,
            keep_checkpoints: self.keep_checkpoints,
            vtk_every: self.vtk_every,
            vtk_unwrapped: self.vtk_unwrapped,
            save_packing: self.save_packing,
        }
    }

    /// These options continuing a run that wrote with `saved`: every output option these leave
    /// unset (`None`, `false`; `keep` is `--keep-checkpoints` as given, if given) is taken from
    /// `saved`. Returns the options and the flags taken, as a command line would spell them.
    pub fn continuing(mut self, keep: Option<usize>, saved: Outputs) -> (Self, Vec<String>) {
        let mut taken = Vec::new();
        if self.checkpoint_every.is_none() {
            if let Some(k) = saved.checkpoint_every {
                self.checkpoint_every = Some(k);
                taken.push(format!("--checkpoint-every {k}"));
            }
        }
        match keep {
            Some(k) => self.keep_checkpoints = k,
            None => {
                self.keep_checkpoints = saved.keep_checkpoints;
                if saved.checkpoint_every.is_some() && saved.keep_checkpoints != KEEP_CHECKPOINTS {
                    taken.push(format!("--keep-checkpoints {}", saved.keep_checkpoints));
                }
            }
        }
        if self.vtk_every.is_none() {
            if let Some(k) = saved.vtk_every {
                self.vtk_every = Some(k);
                taken.push(format!("--vtk-every {k}"));
            }
        }
        for (on, saved_on, flag) in [
            (&mut self.vtk_unwrapped, saved.vtk_unwrapped, "--vtk-unwrapped"),
            (&mut self.save_packing, saved.save_packing, "--save-packing"),
        ] {
            if !*on && saved_on {
                *on = true;
                taken.push(flag.to_string());
            }
        }
        (self, taken)
    }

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
    let mut files = Files::create(opts, &job)?;
    let mut console = Console::new(opts.progress, opts.warnings, opts.progress_every);
    if !files.cleared().is_empty() {
        console.warning(&format!(
            "notice: {}: removed what an earlier run had written there: {}",
            opts.out.display(),
            files.cleared().join(", ")
        ));
    }
    run(job, &mut [&mut files], &mut console)
}
