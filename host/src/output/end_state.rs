//! The run's whole end state, kept in memory when a caller asks for it: the kernel's state at
//! the end (or at the last good step of a failed run) as checkpoint bytes, from which a
//! step-by-step cell continues ([`crate::cell::Cell::restore`]), contacts and their tangential
//! histories included. It costs a copy of the kernel's state (`World::state_words`), so a run
//! builds it only for a sink that wants it.

use crate::error::Error;
use crate::run::Sink;

/// Keeps the end state's bytes.
#[derive(Debug, Default)]
pub struct EndState {
    /// the checkpoint bytes of the run's last state, once it has ended
    pub bytes: Option<Vec<u8>>,
}

impl Sink for EndState {
    fn wants_end_state(&self) -> bool {
        true
    }
    fn end_state(&mut self, bytes: &[u8]) -> Result<(), Error> {
        self.bytes = Some(bytes.to_vec());
        Ok(())
    }
}
