//! The command line's one error type, [`Error`]: bad input (exit code 2, one line naming the
//! file, line or key and what is allowed), a step the kernel refused, a stage whose step budget
//! ran out, an output that could not be written (exit code 1, everything computed so far kept
//! on disk) and an interruption by Ctrl-C (exit code 130, with the checkpoint to resume from).
//! `summary.json`'s status and the sweep's verdicts are read from the variant, never from the
//! text of a message.

use std::fmt;
use std::path::PathBuf;

use dimdem_core::{Bound, StepError};

/// Bad input: a malformed or meaningless scene, packing, checkpoint or flag. Shown as
/// `FILE:LINE: KEY MESSAGE`, each part present when known.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// the file at fault (scene, packing, checkpoint), when there is one
    pub file: Option<String>,
    /// its line (1-based), when known
    pub line: Option<usize>,
    /// the key or flag at fault, as shown (`[[stage]] #2 \`strain_rate\``, `--radii`)
    pub key: Option<String>,
    /// what is wrong and what is allowed
    pub message: String,
}

impl InputError {
    /// An error with no location (or one already written into `message`).
    pub fn new(message: impl fmt::Display) -> Self {
        Self { file: None, line: None, key: None, message: message.to_string() }
    }
    /// An error at `file`, its `line` and `key` when known.
    pub fn at(file: &str, line: Option<usize>, key: Option<String>, message: impl fmt::Display) -> Self {
        Self { file: Some(file.to_string()), line, key, message: message.to_string() }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.file, self.line) {
            (Some(file), Some(line)) => write!(f, "{file}:{line}: ")?,
            (Some(file), None) => write!(f, "{file}: ")?,
            _ => {}
        }
        if let Some(k) = &self.key {
            write!(f, "{k} ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for InputError {}

/// `PATH: cannot write: …`: an output file or directory that cannot be made, found before any
/// step (so it is bad input, exit 2, as an unreadable input is).
pub fn cannot_write(path: &std::path::Path, e: impl fmt::Display) -> InputError {
    InputError::at(&path.display().to_string(), None, None, format!("cannot write: {e}"))
}

/// Shorthand: an `Err(InputError)` from anything displayable, with no location of its own.
pub fn bad<T>(msg: impl fmt::Display) -> Result<T, InputError> {
    Err(InputError::new(msg))
}

/// Shorthand: an `Err(InputError)` at line `line` of `file`.
pub fn bad_at<T>(file: &str, line: usize, msg: impl fmt::Display) -> Result<T, InputError> {
    Err(InputError::at(file, Some(line), None, msg))
}

/// Reads an input file (scene or packing) as text: `FILE: cannot read: …` when it cannot be
/// read, and without the byte-order mark some editors put at the start of UTF-8 files.
pub fn read_input(path: &std::path::Path) -> Result<String, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::at(&path.display().to_string(), None, None, format!("cannot read: {e}")))?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Bad input, found before anything was run (exit code 2).
    #[error("{0}")]
    Input(#[from] InputError),
    /// The kernel refused a step (exit code 1); the last good state is kept.
    #[error("stage {stage} ({kind}) at step {step}: {error}; the last good state is kept{}", hint(error))]
    Step {
        /// stage number (from 1)
        stage: usize,
        /// stage kind as in scene files
        kind: &'static str,
        /// the global step at which the refused step would have started
        step: u64,
        /// the kernel's reason
        error: StepError,
    },
    /// The kernel refused a step of a step-by-step cell (exit code 1); the cell is kept at its
    /// last good state.
    #[error("cell at step {step}: {error}; the last good state is kept{}", hint(error))]
    Cell {
        /// the step at which the refused step would have started
        step: u64,
        /// the kernel's reason
        error: StepError,
    },
    /// A stage did not reach its end condition within its step budget (exit code 1).
    #[error("stage {stage} ({kind}) at step {step}: {what}")]
    Budget {
        /// stage number (from 1)
        stage: usize,
        /// stage kind
        kind: &'static str,
        /// the global step
        step: u64,
        /// what was not reached, with the budget and the state
        what: String,
    },
    /// An output could not be written (exit code 1).
    #[error("{}: cannot write: {source}", path.display())]
    Io {
        /// the file or directory
        path: PathBuf,
        /// the system's reason
        #[source]
        source: std::io::Error,
    },
    /// A chart could not be drawn (exit code 1).
    #[error("{}: chart not written: {source}", path.display())]
    Chart {
        /// the chart's file
        path: PathBuf,
        /// the drawing's reason
        #[source]
        source: crate::output::ChartError,
    },
    /// A sweep's quasi-static reference did not run on any replica: there is nothing to
    /// measure errors against, so nothing to advise (exit code 1).
    #[error("the quasi-static reference did not run: nothing to advise against")]
    NoReference,
    /// `advise --sizes`: the largest sample did not run on any replica: no size can be
    /// measured against it (exit code 1).
    #[error("the largest sample ({count} spheres) did not run on any replica: no size is measured against it")]
    NoSizeReference {
        /// its spheres
        count: usize,
    },
    /// The benchmark could not run its scene (exit code 1).
    #[error("bench: {0}")]
    Bench(#[from] crate::bench::BenchError),
    /// Ctrl-C: the run stopped after a step and handed a checkpoint of it to its sinks (exit
    /// code 130).
    #[error("interrupted (Ctrl-C){}", resume.as_ref().map_or_else(String::new, |r| format!("; resume with `{r}`")))]
    Interrupted {
        /// the checkpoint written at the interruption (none when no sink writes one)
        checkpoint: Option<PathBuf>,
        /// the command that continues the run (with a checkpoint)
        resume: Option<String>,
    },
}

fn hint(e: &StepError) -> &'static str {
    match e {
        StepError::Unstable { bound: Bound::Paper, .. } => " (lower dt_over_dt_c, or use stability = \"rigorous\")",
        StepError::Unstable { .. } => " (lower dt_over_dt_c)",
        _ => "",
    }
}

impl Error {
    /// An I/O error at `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
    /// The process exit code: 2 bad input, 130 interrupted, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input(_) => 2,
            Self::Interrupted { .. } => 130,
            _ => 1,
        }
    }
    /// The one-word status written in `summary.json` and `sweep.csv`: `"refused"` (bad input),
    /// `"unstable"` (a step above the stability bound), `"failed"` (any other refused step),
    /// `"budget"`, `"io"` or `"interrupted"`.
    pub fn status(&self) -> &'static str {
        match self {
            Self::Input(_) => "refused",
            Self::Step { error: StepError::Unstable { .. }, .. }
            | Self::Cell { error: StepError::Unstable { .. }, .. } => "unstable",
            Self::Step { .. }
            | Self::Cell { .. }
            | Self::Bench(_)
            | Self::NoReference
            | Self::NoSizeReference { .. } => "failed",
            Self::Budget { .. } => "budget",
            Self::Io { .. } | Self::Chart { .. } => "io",
            Self::Interrupted { .. } => "interrupted",
        }
    }
}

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
        assert!(e.to_string().contains("missing.txt: cannot read"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn input_errors_show_the_parts_they_have() {
        let table = [
            (InputError::new("plain"), "plain"),
            (InputError::at("s.toml", None, None, "m"), "s.toml: m"),
            (InputError::at("s.toml", Some(3), None, "m"), "s.toml:3: m"),
            (
                InputError::at("s.toml", Some(3), Some("[material] `poisson`".into()), "= 1"),
                "s.toml:3: [material] `poisson` = 1",
            ),
        ];
        for (e, want) in table {
            assert_eq!(e.to_string(), want);
        }
    }

    #[test]
    fn status_and_exit_code_follow_the_variant() {
        let unstable = StepError::Unstable { dt: 1.0, dt_crit: 0.5, bound: Bound::Paper };
        let too_fast = StepError::TooFast { particle: 0, displacement: 1.0, limit: 0.5 };
        let chart = crate::output::ChartError::LayoutError;
        let table: [(Error, &str, u8); 9] = [
            (Error::NoReference, "failed", 1),
            (Error::Bench(crate::bench::BenchError::TooMany { count: 200_000, largest: 131_072 }), "failed", 1),
            (Error::Chart { path: "c.svg".into(), source: chart }, "io", 1),
            (InputError::new("x").into(), "refused", 2),
            (Error::Step { stage: 1, kind: "isotropic", step: 3, error: unstable }, "unstable", 1),
            (Error::Step { stage: 1, kind: "isotropic", step: 3, error: too_fast }, "failed", 1),
            (Error::Budget { stage: 2, kind: "triaxial", step: 9, what: "w".into() }, "budget", 1),
            (Error::io("o", std::io::Error::other("full")), "io", 1),
            (Error::Interrupted { checkpoint: Some("c".into()), resume: Some("r".into()) }, "interrupted", 130),
        ];
        for (e, status, code) in table {
            assert_eq!((e.status(), e.exit_code()), (status, code), "{e}");
            assert!(!e.to_string().contains('\n'));
        }
        let e = Error::Step { stage: 1, kind: "isotropic", step: 3, error: unstable };
        assert!(e.to_string().contains("stability = \"rigorous\""), "{e}");
    }
}
