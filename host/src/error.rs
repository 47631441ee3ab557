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

/// Reads an input file (scene or packing) as text: `FILE: cannot read: …` when it cannot be
/// read, and without the byte-order mark some editors put at the start of UTF-8 files.
pub fn read_input(path: &std::path::Path) -> Result<String, InputError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| InputError(format!("{}: cannot read: {e}", path.display())))?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_files_are_read_without_a_byte_order_mark() {
        let dir = std::env::temp_dir().join(format!("dimdem-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (bytes, want) in [(&b"\xef\xbb\xbf1 1 1 0.5\n"[..], "1 1 1 0.5\n"), (b"1 1 1 0.5\n", "1 1 1 0.5\n")] {
            std::fs::write(dir.join("f.txt"), bytes).unwrap();
            assert_eq!(read_input(&dir.join("f.txt")).unwrap(), want);
        }
        let e = read_input(&dir.join("missing.txt")).unwrap_err();
        assert!(e.0.contains("missing.txt: cannot read"), "{}", e.0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
