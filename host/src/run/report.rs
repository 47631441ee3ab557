//! Where a run says how it goes: progress and warnings go to a [`Reporter`] the caller provides
//! (the command line draws a bar or prints lines, [`crate::console::Console`]; a library caller
//! may show nothing, [`Silent`]). The library itself prints nothing.

use dimdem_core::Measures;

use crate::view::View;

/// A stage as the reporter is told of it.
#[derive(Debug, Clone, Copy)]
pub struct StageInfo {
    /// stage number (from 1)
    pub number: usize,
    /// the stage kind as in scene files
    pub kind: &'static str,
    /// the steps the stage should take when that is known beforehand (a strain-controlled
    /// stage to a target strain, a deformation for a duration)
    pub expected_steps: Option<u64>,
    /// the global step the stage started at
    pub start_step: u64,
    /// the global step now (later than `start_step` for the stage a resume continues)
    pub step: u64,
    /// the plane (i, j) of a stage driven in one (simple shear, a shearing deformation), whose
    /// γ and τ/σ_n progress reports show instead of ε_a and q/p
    pub plane: Option<(usize, usize)>,
}

/// Takes a run's progress and warnings.
pub trait Reporter: Send {
    /// A warning, one line: the scene's (before any step), the kernel's (a stability margin, the
    /// paper's bound no longer safe), an output's that was not written.
    fn warning(&mut self, _message: &str) {}
    /// A stage starts (or a resumed run continues it).
    fn stage_started(&mut self, _stage: &StageInfo) {}
    /// A step was taken; `w` is the state after it.
    fn stepped(&mut self, _w: &dyn View) {}
    /// A history row was taken at `m`.
    fn row(&mut self, _m: &Measures) {}
    /// The stage ended.
    fn stage_ended(&mut self) {}
    /// Asked after every step: `true` stops the run there, as Ctrl-C does ([`super::STOP`]):
    /// a checkpoint of the step is handed to the sinks and the run ends with status
    /// "interrupted". A library caller stops one run this way without stopping the others.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// A reporter that shows nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Reporter for Silent {}
