//! The two kinds of failure the command line reports: bad input (exit code 2, one line naming
//! the file, line or key and what is allowed) and a run that failed mid-way (exit code 1,
//! everything computed so far kept on disk).

use std::fmt;

/// Bad input: a malformed or meaningless scene, packing or flag.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Shorthand: an `Err(InputError)` from anything displayable.
pub fn bad<T>(msg: impl fmt::Display) -> Result<T, InputError> {
    Err(InputError(msg.to_string()))
}

/// A run that failed after it started (instability, servo that did not converge, I/O).
#[derive(Debug, Clone, PartialEq)]
pub struct RunFailed(pub String);

impl fmt::Display for RunFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RunFailed {}
