//! Checkpoint files: `checkpoint-STEP.bin` in the output directory.
//!
//! Layout: the 8 bytes `DIMDEMCK`, a little-endian u64 length and that many bytes of JSON
//! (the scene text, what it was resolved with, the stage bookkeeping, the length and digest of
//! the history written so far), then a u64 count and that many little-endian u64 words of the
//! kernel's state (`World::save`), then the u64 [`Digest`] (FNV-1a) of every byte before it: a
//! damaged file is refused, not resumed.
//!
//! The history is stored once, in the run's `history.csv`, not in every checkpoint (a long run
//! checkpointed often would otherwise write its history again and again): a checkpoint holds
//! its length at the checkpoint and a digest of it, and a resume takes those rows from the
//! `history.csv` beside the checkpoint, after checking them.

use std::io::Read as _;

use dimdem_core::checkpoint::Digest;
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
    /// the scene was derived by the program (scale, sweep), not read from a file
    pub scene_derived: bool,
    /// the smallest radius of the scene's particles in the file's units (L0 = 2·R_min of SI
    /// scenes is taken from it)
    pub source_r_min: f64,
    /// R̃_min of the particles (L0): the scene's Δt̃ follows from it
    pub r_min: f64,
    /// particles in the world
    pub count: usize,
    /// cell sides when the run started (L0)
    pub cell: [f64; 3],
    /// stage being run (0-based)
    pub stage: usize,
    /// global step at which that stage started
    pub stage_start: u64,
    /// the q/p of largest magnitude so far in shear stages and ε_a there (none before a
    /// shear stage)
    pub peak: Option<[f64; 2]>,
    /// the τ/σ_n of largest magnitude so far in simple shear stages and γ there
    #[serde(default)]
    pub shear_peak: Option<[f64; 2]>,
    /// wall seconds spent before the checkpoint
    pub wall_s: f64,
    /// bytes of `history.csv` written up to the checkpoint (header included)
    pub history_len: u64,
    /// their FNV-1a digest ([`digest`])
    pub history_digest: u64,
    /// reports of the stages already finished
    pub stages_done: Vec<crate::output::StageReport>,
    /// the kernel's events counted so far
    pub events: crate::shim::Counts,
    /// the VTK series so far, when the run writes one
    pub vtk: Option<crate::output::VtkState>,
    /// the drive of the stage being run (direction and cycles of a cyclic stage)
    #[serde(default)]
    pub drive: crate::drive::Drive,
    /// the output options of the run that wrote it (none for a cell's snapshot)
    #[serde(default)]
    pub outputs: Option<crate::run::Outputs>,
}

impl Header {
    /// The header of `job`'s world of `count` particles before its first stage, with `events`
    /// counted: a run's stage fields are set over it, a step-by-step cell's snapshot is it.
    pub fn of_job(job: &crate::run::Job, count: usize, events: crate::shim::Counts) -> Self {
        let (scene, res) = (&job.scene, &job.resolved);
        Header {
            scene_text: scene.text.clone(),
            scene_source: scene.source.clone(),
            scene_dir: scene.dir.display().to_string(),
            scene_derived: scene.derived,
            source_r_min: res.door.source_r_min,
            r_min: res.r_min,
            count,
            cell: job.cell,
            stage: 0,
            stage_start: 0,
            peak: None,
            shear_peak: None,
            wall_s: 0.0,
            // the sink that writes the history fills these in
            history_len: 0,
            history_digest: 0,
            stages_done: Vec::new(),
            events,
            vtk: None,
            drive: crate::drive::Drive::default(),
            // the sink that writes the checkpoint fills this in
            outputs: None,
        }
    }
}

const MAGIC: &[u8; 8] = b"DIMDEMCK";

/// The FNV-1a digest of `bytes`.
pub fn digest(bytes: &[u8]) -> u64 {
    let mut d = Digest::new();
    d.bytes(bytes);
    d.finish()
}

/// The history rows a checkpoint continues from: the first `history_len` bytes of the
/// `history.csv` beside it, refused when that file is missing, shorter, or not what the run
/// had written when it wrote the checkpoint.
pub fn history_before(path: &std::path::Path, header: &Header) -> Result<String, InputError> {
    let hist = path.parent().unwrap_or_else(|| std::path::Path::new(".")).join("history.csv");
    let name = hist.display().to_string();
    let refuse = |why: &str| {
        InputError::at(
            &name,
            None,
            None,
            format!("{why}: checkpoint {} continues the rows of this file as its run wrote them", path.display()),
        )
    };
    // only the length the checkpoint records is read: the file may be longer (the run went on
    // after it) or be no file at all (a link to a device that never ends)
    let mut before = Vec::new();
    std::fs::File::open(&hist)
        .and_then(|f| f.take(header.history_len).read_to_end(&mut before))
        .map_err(|e| refuse(&format!("cannot read ({e})")))?;
    if (before.len() as u64) < header.history_len {
        return Err(refuse("shorter than at the checkpoint"));
    }
    let before = before.as_slice();
    if digest(before) != header.history_digest {
        return Err(refuse("changed since the checkpoint"));
    }
    String::from_utf8(before.to_vec()).map_err(|_| refuse("not text"))
}

/// The bytes of a checkpoint (the layout of the module's docs): what [`write`] writes and a
/// step-by-step cell's snapshot is.
pub fn to_bytes(header: &Header, words: &[u64]) -> Vec<u8> {
    // a header of strings, numbers and options always serialises
    let json = serde_json::to_vec(header).unwrap_or_default();
    let mut buf = Vec::with_capacity(24 + json.len() + 8 * words.len());
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&(json.len() as u64).to_le_bytes());
    buf.extend_from_slice(&json);
    buf.extend_from_slice(&(words.len() as u64).to_le_bytes());
    for w in words {
        buf.extend_from_slice(&w.to_le_bytes());
    }
    let mut d = Digest::new();
    d.bytes(&buf);
    buf.extend_from_slice(&d.finish().to_le_bytes());
    buf
}

/// Writes a checkpoint atomically (temporary file, then rename).
pub fn write(path: &std::path::Path, header: &Header, words: &[u64]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, to_bytes(header, words))?;
    std::fs::rename(&tmp, path)
}

/// Reads a checkpoint.
pub fn read(path: &std::path::Path) -> Result<(Header, Vec<u64>), InputError> {
    let name = path.display().to_string();
    let b = std::fs::read(path).map_err(|e| InputError::at(&name, None, None, format!("cannot read: {e}")))?;
    from_bytes(&b, &name)
}

/// The header and kernel words of checkpoint bytes `b`, named `name` in messages; damaged or
/// foreign bytes are refused.
pub fn from_bytes(b: &[u8], name: &str) -> Result<(Header, Vec<u64>), InputError> {
    let corrupt = |what: &str| InputError::at(name, None, None, format!("not a dimdem checkpoint ({what})"));
    if b.len() < 24 || &b[..8] != MAGIC {
        return Err(corrupt("bad magic"));
    }
    let (b, tail) = b.split_at(b.len() - 8);
    let stored = u64::from_le_bytes(tail.try_into().map_err(|_| corrupt("checksum"))?);
    let mut d = Digest::new();
    d.bytes(b);
    let computed = d.finish();
    if computed != stored {
        return Err(InputError::at(name, None, None, format!(
            "damaged checkpoint: its checksum is {stored:016x}, its contents give {computed:016x} (truncated, altered, or written by an older dimdem without one)"
        )));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            scene_text: "units = \"dimensionless\"\n".into(),
            scene_source: "s.toml".into(),
            scene_dir: ".".into(),
            scene_derived: false,
            source_r_min: 0.1 + 0.2,
            r_min: 0.5,
            count: 2,
            cell: [4.0; 3],
            stage: 0,
            stage_start: 0,
            peak: Some([0.5, 0.1 + 0.2]),
            shear_peak: Some([-0.25, 0.1 + 0.2]),
            wall_s: 0.5,
            history_len: 7,
            history_digest: digest(b"step\n0\n"),
            stages_done: Vec::new(),
            events: crate::shim::Counts { worst_dt_over_dt_crit: 0.1 + 0.7, ..Default::default() },
            vtk: None,
            drive: crate::drive::Drive {
                direction: -1.0,
                phase: 1,
                cycles_done: 3,
                start_time: 0.1 + 0.2,
                held: crate::held::Drift { reached: true, largest: 0.1 + 0.2, step: 7, which: 1 },
            },
            outputs: Some(crate::run::Outputs {
                checkpoint_every: Some(7),
                keep_checkpoints: 2,
                vtk_every: None,
                vtk_unwrapped: true,
                save_packing: false,
            }),
        }
    }

    #[test]
    fn a_checkpoint_reads_back_and_any_damage_is_refused() {
        let dir = std::env::temp_dir().join(format!("dimdem-ck-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.bin");
        let words = [1u64, f64::to_bits(0.25), u64::MAX, 0];
        write(&path, &header(), &words).unwrap();
        assert_eq!(read(&path).unwrap(), (header(), words.to_vec()));
        let good = std::fs::read(&path).unwrap();
        // one changed byte anywhere (header, state, checksum), or a byte short: refused
        let bad = dir.join("bad.bin");
        for at in [0, 9, 20, good.len() / 2, good.len() - 20, good.len() - 1] {
            let mut b = good.clone();
            b[at] ^= 0x10;
            std::fs::write(&bad, &b).unwrap();
            let e = read(&bad).expect_err("damaged");
            assert!(
                e.to_string().contains("checksum") || e.to_string().contains("not a dimdem checkpoint"),
                "byte {at}: {e}"
            );
            assert!(!e.to_string().contains('\n'));
        }
        std::fs::write(&bad, &good[..good.len() - 1]).unwrap();
        assert!(read(&bad).is_err());
        std::fs::write(&bad, &good[..good.len() - 8]).unwrap();
        assert!(read(&bad).expect_err("no checksum").to_string().contains("damaged checkpoint"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
