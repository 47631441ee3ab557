//! A job: a scene resolved with its particles, made dimensionless ([`prepare`]), or the state a
//! checkpoint continues from ([`resume`]).

use std::path::{Path, PathBuf};

use dimdem_core::{Number, Particle};

use crate::checkpoint::{self, Header};
use crate::error::InputError;
use crate::packing::{generate, Distribution, Packing};
use crate::resolve::{resolve, Door, Resolved};
use crate::scene::{Key, ParticleSource, Scene};

use super::kernel::{LARGEST, LARGEST_NOTE};

/// The largest overlap δ/min(R_i, R_j) accepted in a starting packing (10 %: a packing
/// stressed to σ̃ ≈ 1e-2 has overlaps of a few per cent; beyond that it is not a packing).
pub const MAX_INITIAL_OVERLAP: f64 = 0.1;

/// The largest cell side of a packing file, in sphere diameters (2·R_max).
pub const MAX_CELL_DIAMETERS: f64 = 1e6;

/// How far outside its cell a sphere of a packing file may lie (in cell sides; positions are
/// wrapped into the cell, and beyond this the wrapped position has lost its precision).
pub const MAX_CELLS_AWAY: f64 = 1e3;

/// A scene resolved with its particles, ready to run (or to continue from a checkpoint).
#[derive(Debug, Clone)]
pub struct Job {
    /// the scene as written
    pub scene: Scene,
    /// what the run uses, dimensionless
    pub resolved: Resolved,
    /// particles (dimensionless; empty when resuming: they are in the checkpoint)
    pub particles: Vec<Particle>,
    /// cell (L0) when the run started
    pub cell: [f64; 3],
    /// the cell matrix (L0) when the run started from a packing of a sheared cell
    pub matrix: Option<dimdem_core::Mat3>,
    /// checkpoint to continue from
    pub resume: Option<Resume>,
}

/// What a run continues from: a checkpoint's header and kernel state, and the history rows
/// written before it (from the `history.csv` beside the checkpoint, checked against the
/// checkpoint's digest of them).
#[derive(Debug, Clone)]
pub struct Resume {
    /// the host's side of the checkpoint
    pub header: Header,
    /// the kernel's state
    pub words: Vec<u64>,
    /// the history text up to the checkpoint
    pub history: String,
    /// the directory of the checkpoint (its run's outputs)
    pub dir: PathBuf,
}

/// The particles of a scene (generated, or read and scaled), made dimensionless, and the
/// scene resolved for them: the fresh path of every run.
pub fn prepare(scene: Scene) -> Result<Job, InputError> {
    let (door, packing) = match &scene.particles {
        ParticleSource::Generate { count, distribution, seed, solid_fraction } => {
            generated(&scene, *count, distribution, *solid_fraction, *seed)?
        }
        ParticleSource::File { path, cell, scale } => from_file(&scene, path, *cell, *scale)?,
    };
    let r_min = packing.r_min();
    let resolved = resolve(&scene, door, r_min)?;
    if let Err(why) = super::room::check(&resolved, &packing) {
        return Err(match &scene.particles {
            ParticleSource::Generate { count, .. } => {
                scene.error(Key::of("particles", "count"), format!("= {count}: {why}"))
            }
            ParticleSource::File { path, .. } => {
                let n = packing.particles.len();
                InputError::at(&scene.dir.join(path).display().to_string(), None, None, format!("{n} spheres: {why}"))
            }
        });
    }
    let cell = packing.cell.unwrap_or([1.0; 3]);
    Ok(Job { scene, resolved, particles: packing.particles, cell, matrix: packing.matrix, resume: None })
}

/// A generated loose packing of `count` spheres (at most [`LARGEST`]), its units fixed by the
/// distribution's smallest radius.
fn generated(
    scene: &Scene,
    count: usize,
    distribution: &Distribution,
    solid_fraction: f64,
    seed: u64,
) -> Result<(Door, Packing), InputError> {
    let key = Key::of("particles", "count");
    if count > LARGEST {
        return Err(scene.error(key, format!("= {count}: exceeds the largest capacity {LARGEST}{LARGEST_NOTE}")));
    }
    let door = Door::new(scene, distribution.r_min())?;
    let dist = distribution.scaled(door.length_factor());
    let p = generate(count, &dist, solid_fraction, seed, scene.numerics.skin).map_err(|e| scene.error(key, e))?;
    Ok((door, p))
}

/// A packing file (relative to the scene's directory), with the scene's `cell` when it states
/// none, checked ([`check_file_packing`]), scaled by `scale` and made dimensionless.
fn from_file(scene: &Scene, path: &Path, cell: Option<[f64; 3]>, scale: f64) -> Result<(Door, Packing), InputError> {
    let full = if path.is_absolute() { path.to_path_buf() } else { scene.dir.join(path) };
    let name = full.display().to_string();
    let mut p = Packing::read(&full)?;
    if p.particles.len() > LARGEST {
        let msg = format!("{} spheres exceed the largest capacity {LARGEST}{LARGEST_NOTE}", p.particles.len());
        return Err(InputError::at(&name, None, None, msg));
    }
    match (p.cell, cell) {
        (Some(_), Some(_)) => {
            return Err(scene.error(
                Key::of("particles", "cell"),
                format!("cannot be combined with a packing that states its own `# cell` line ({name})"),
            ))
        }
        (None, Some(c)) => p.cell = Some(c),
        _ => {}
    }
    check_file_packing(&p, &name, &scene.source)?;
    if scale != 1.0 {
        p = p.scaled(scale);
        for q in &mut p.particles {
            q.velocity = q.velocity.map(|v| v * scale);
        }
    }
    let door = Door::new(scene, p.r_min())?;
    let mut d = p.scaled(door.length_factor());
    for q in &mut d.particles {
        q.velocity = q.velocity.map(|v| door.velocity(v));
    }
    Ok((door, d))
}

/// What a packing file `name` (of the scene `source`) must be before anything is built from
/// it: a cell, no side beyond [`MAX_CELL_DIAMETERS`], no sphere beyond [`MAX_CELLS_AWAY`],
/// overlaps within [`MAX_INITIAL_OVERLAP`], a size ratio within the kernel's.
fn check_file_packing(p: &Packing, name: &str, source: &str) -> Result<(), InputError> {
    let bad = |msg: String| Err(InputError::at(name, None, None, msg));
    let Some(h) = p.cell else {
        return bad(format!(
            "the packing states no `# cell LX LY LZ` line: give `cell = [lx, ly, lz]` in [particles] of {source}"
        ));
    };
    let r_max = p.r_max();
    if let Some(k) = (0..3).find(|&k| h[k] > MAX_CELL_DIAMETERS * 2.0 * r_max) {
        return bad(format!(
            "the cell's side {} = {} is more than {} sphere diameters (2·R_max = {}): no granular sample needs it",
            ["x", "y", "z"][k],
            Number(h[k]),
            Number(MAX_CELL_DIAMETERS),
            Number(2.0 * r_max)
        ));
    }
    for (i, q) in p.particles.iter().enumerate() {
        if let Some(k) = (0..3).find(|&k| q.position[k].abs() > MAX_CELLS_AWAY * h[k]) {
            return bad(format!(
                "sphere {} (from 1): {} = {} lies more than {} cells outside the cell (side {})",
                i + 1,
                ["x", "y", "z"][k],
                Number(q.position[k]),
                Number(MAX_CELLS_AWAY),
                Number(h[k])
            ));
        }
    }
    if let Some((r, i, j)) = p.max_overlap_ratio() {
        if r > MAX_INITIAL_OVERLAP {
            return bad(format!(
                "spheres {} and {} (rows of the file, from 1) overlap by {:.3} of the smaller radius: at most {MAX_INITIAL_OVERLAP} is accepted",
                i + 1,
                j + 1,
                r
            ));
        }
    }
    let ratio = p.r_max() / p.r_min();
    if ratio > dimdem_core::MAX_SIZE_RATIO {
        return bad(format!(
            "size ratio R_max/R_min = {} exceeds the supported {}",
            Number(ratio),
            dimdem_core::MAX_SIZE_RATIO
        ));
    }
    Ok(())
}

/// The job that continues the run a checkpoint was written by: its scene, resolved with the
/// same inputs as when the run started (the file's R_min, stored in the checkpoint, and the
/// particles' R̃_min, in its state), so the continuation is the same, bit for bit.
pub fn resume(path: &Path) -> Result<Job, InputError> {
    let (header, words) = checkpoint::read(path)?;
    let history = checkpoint::history_before(path, &header)?;
    let dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    job_of(Resume { header, words, history, dir })
}

/// The job that continues from `resume` (a checkpoint read, or a cell's snapshot): its scene
/// read back from the header and resolved as when it started.
pub fn job_of(resume: Resume) -> Result<Job, InputError> {
    let h = &resume.header;
    let scene = Scene::parse_text(&h.scene_text, &h.scene_source, PathBuf::from(&h.scene_dir), h.scene_derived)?;
    let door = Door::new(&scene, h.source_r_min)?;
    let resolved = resolve(&scene, door, h.r_min)?;
    let cell = h.cell;
    Ok(Job { scene, resolved, particles: Vec::new(), cell, matrix: None, resume: Some(resume) })
}
