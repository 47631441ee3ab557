//! Checkpoint files: `checkpoint-STEP.bin` in the output directory.
//!
//! Layout: the 8 bytes `DIMDEMCK`, a little-endian u64 length and that many bytes of JSON
//! (the scene text, the stage bookkeeping, the history written so far), then a u64 count
//! and that many little-endian u64 words of the kernel's state (`World::save`).

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// Host-side state that goes with the kernel's words.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Header {
    /// the scene's TOML text
    pub scene_text: String,
    /// the scene's name (file path or "built-in default scene")
    pub scene_source: String,
    /// directory the scene's relative paths are resolved against
    pub scene_dir: String,
    /// particles in the world
    pub count: usize,
    /// cell sides when the run started (L0)
    pub cell: [f64; 3],
    /// stage being run (0-based)
    pub stage: usize,
    /// global step at which that stage started
    pub stage_start: u64,
    /// largest q/p so far in shear stages and ε_a there
    pub peak: [f64; 2],
    /// wall seconds spent before the checkpoint
    pub wall_s: f64,
    /// the history text written so far (header included)
    pub history: String,
    /// reports of the stages already finished
    pub stages_done: Vec<crate::output::StageReport>,
}

const MAGIC: &[u8; 8] = b"DIMDEMCK";

/// Writes a checkpoint atomically (temporary file, then rename).
pub fn write(path: &std::path::Path, header: &Header, words: &[u64]) -> std::io::Result<()> {
    let json = serde_json::to_vec(header).map_err(std::io::Error::other)?;
    let mut buf = Vec::with_capacity(24 + json.len() + 8 * words.len());
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&(json.len() as u64).to_le_bytes());
    buf.extend_from_slice(&json);
    buf.extend_from_slice(&(words.len() as u64).to_le_bytes());
    for w in words {
        buf.extend_from_slice(&w.to_le_bytes());
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, &buf)?;
    std::fs::rename(&tmp, path)
}

/// Reads a checkpoint.
pub fn read(path: &std::path::Path) -> Result<(Header, Vec<u64>), InputError> {
    let name = path.display();
    let b = std::fs::read(path).map_err(|e| InputError(format!("{name}: cannot read: {e}")))?;
    let corrupt = |what: &str| InputError(format!("{name}: not a dimdem checkpoint ({what})"));
    if b.len() < 16 || &b[..8] != MAGIC {
        return Err(corrupt("bad magic"));
    }
    let n = u64::from_le_bytes(b[8..16].try_into().map_err(|_| corrupt("header length"))?) as usize;
    let json_end = 16usize.checked_add(n).filter(|&e| e + 8 <= b.len()).ok_or_else(|| corrupt("truncated header"))?;
    let header: Header = serde_json::from_slice(&b[16..json_end]).map_err(|e| corrupt(&format!("header: {e}")))?;
    let nw = u64::from_le_bytes(b[json_end..json_end + 8].try_into().map_err(|_| corrupt("word count"))?) as usize;
    let body = &b[json_end + 8..];
    if body.len() != nw.checked_mul(8).ok_or_else(|| corrupt("word count"))? {
        return Err(corrupt("truncated state"));
    }
    let words = body.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
    Ok((header, words))
}
