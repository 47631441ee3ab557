//! What a caller attaches to a run to keep what it computes: a [`Sink`] sees every history row,
//! every stage's start and end, every step, the checkpoints and the finished outcome. The run
//! itself keeps everything in memory ([`super::Outcome`]); files are one sink among others
//! ([`crate::output::Files`]).

use std::path::PathBuf;

use crate::checkpoint::Header;
use crate::error::Error;
use crate::output::Row;
use crate::view::View;

use super::{Job, Outcome, Reporter};

/// Takes what a run computes as it goes. Every method has a default that does nothing; an error
/// ends the run there (status `"io"` for an output that could not be written), and what was
/// computed before it is kept.
pub trait Sink: Send {
    /// The run starts (after its world is built and checked, before the first row). A resumed
    /// job carries the history and the checkpoint it continues from.
    fn start(&mut self, _job: &Job) -> Result<(), Error> {
        Ok(())
    }
    /// A history row was taken (also in memory, [`super::Outcome::history`]).
    fn row(&mut self, _row: &Row) -> Result<(), Error> {
        Ok(())
    }
    /// Stage `stage` (0-based) starts from `w` (not called for the stage a resume continues).
    fn stage_started(&mut self, _stage: usize, _w: &dyn View) -> Result<(), Error> {
        Ok(())
    }
    /// A step was taken; `w` is the state after it.
    fn stepped(&mut self, _w: &dyn View) -> Result<(), Error> {
        Ok(())
    }
    /// Stage `stage` (0-based) ended at `w`, `ok` when it reached its end condition.
    fn stage_ended(&mut self, _stage: usize, _ok: bool, _w: &dyn View) -> Result<(), Error> {
        Ok(())
    }
    /// Whether the sink wants a checkpoint after step `step` (one is always made at Ctrl-C).
    fn wants_checkpoint(&self, _step: u64) -> bool {
        false
    }
    /// A checkpoint after step `step`: the host's `header` and the kernel's `words`; the path
    /// it was written to, if this sink writes one.
    fn checkpoint(&mut self, _step: u64, _header: &Header, _words: &[u64]) -> Result<Option<PathBuf>, Error> {
        Ok(None)
    }
    /// Whether the sink takes the run's whole end state ([`Self::end_state`]); building it
    /// costs a copy of the kernel's state, made only when a sink wants it.
    fn wants_end_state(&self) -> bool {
        false
    }
    /// The whole state at the end (or at the last good step), as checkpoint bytes
    /// ([`crate::output::EndState`]), before [`Self::finish`].
    fn end_state(&mut self, _bytes: &[u8]) -> Result<(), Error> {
        Ok(())
    }
    /// The run ended, well or not, with `outcome`; what the sink cannot do but need not fail
    /// for (a chart) goes to `reporter` as a warning.
    fn finish(&mut self, _outcome: &Outcome, _reporter: &mut dyn Reporter) -> Result<(), Error> {
        Ok(())
    }
}

/// The sinks of a run, called in order.
pub(super) struct Sinks<'a, 'b>(pub &'a mut [&'b mut dyn Sink]);

impl Sinks<'_, '_> {
    /// Calls `f` on every sink, stopping at the first error.
    pub fn each(&mut self, mut f: impl FnMut(&mut dyn Sink) -> Result<(), Error>) -> Result<(), Error> {
        self.0.iter_mut().try_for_each(|s| f(&mut **s))
    }
    /// Whether any sink wants a checkpoint after `step`.
    pub fn want_checkpoint(&self, step: u64) -> bool {
        self.0.iter().any(|s| s.wants_checkpoint(step))
    }
    /// Whether any sink wants the run's end state.
    pub fn want_end_state(&self) -> bool {
        self.0.iter().any(|s| s.wants_end_state())
    }
    /// Gives the checkpoint to every sink; the first path one wrote it to.
    pub fn checkpoint(&mut self, step: u64, header: &Header, words: &[u64]) -> Result<Option<PathBuf>, Error> {
        let mut path = None;
        for s in self.0.iter_mut() {
            if let Some(p) = s.checkpoint(step, header, words)? {
                path.get_or_insert(p);
            }
        }
        Ok(path)
    }
}
