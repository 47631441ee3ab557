//! The replicas of a sweep: K packings from the seeds seed, seed + 1, …, each prepared once by
//! the scene's preparation stages (those before its first shear stage), and the scene of its
//! shear stages that every configuration then runs from that packing (paired: a knob's effect is
//! not mixed with sample preparation).
//!
//! A prepared packing is the `--save-packing` file of its last preparation stage: positions,
//! radii, velocities and spins, in the scene's units. Tangential contact histories are not part
//! of it, so every configuration starts its shear from the same packing without them.

use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::scene::{ParticleKeys, ParticleSource, Scene, StageKind};

/// The index of the first shear stage of `scene` (any stage but isotropic compression or
/// relaxation): the stages before it prepare the sample.
pub fn first_shear(scene: &Scene) -> usize {
    let st = &scene.keys.stages;
    st.iter().position(|s| !matches!(s.kind(), StageKind::Isotropic | StageKind::Relax)).unwrap_or(st.len())
}

/// The scene generates its packing from a seed (replicas can be drawn); a packing file has none.
pub fn seeded(scene: &Scene) -> bool {
    matches!(scene.particles, ParticleSource::Generate { .. })
}

/// The replicas a sweep of `scene` runs by default: 4 for a generated sample of at most 2,000
/// spheres, 2 above, 1 for a packing read from a file (there is no seed to vary).
pub fn default_replicas(scene: &Scene) -> usize {
    match scene.particles {
        ParticleSource::Generate { count, .. } if count <= 2000 => 4,
        ParticleSource::Generate { .. } => 2,
        ParticleSource::File { .. } => 1,
    }
}

/// `base` with the generator's seed moved by `replica` and its count times `sample`; the
/// scene itself for a packing file (replica 0, sample 1 only: the caller asks for no other).
pub fn sampled(base: &Scene, replica: usize, sample: f64) -> Result<Scene, InputError> {
    if !seeded(base) {
        return Ok(base.clone());
    }
    let (seed, count) = match &base.particles {
        ParticleSource::Generate { seed, count, .. } => (*seed, *count),
        ParticleSource::File { .. } => (1, 0),
    };
    base.derive(&format!("replica {replica}, sample x {sample}"), |k| {
        k.particles.seed = Some((seed + replica as u64) as i64);
        k.particles.count = Some(((count as f64) * sample).round() as i64);
    })
}

/// The preparation stages of replica `replica` at `sample` times the spheres, or `None` when the
/// scene starts with its shear (the generated packing is then the prepared one).
pub fn preparation(base: &Scene, replica: usize, sample: f64) -> Option<Result<Scene, InputError>> {
    let first = first_shear(base);
    (first > 0).then(|| {
        sampled(base, replica, sample).and_then(|s| s.derive("its preparation stages", |k| k.stages.truncate(first)))
    })
}

/// The file a preparation run in `dir` leaves its packing in.
pub fn prepared_packing(base: &Scene, dir: &Path) -> PathBuf {
    dir.join(format!("packing-stage{}.csv", first_shear(base)))
}

/// The shear stages of `base` on the packing `packing` (the preparation's; `None` when there
/// was no preparation, for replica `replica` at `sample`). A stress a shear stage took from
/// the last isotropic stage before it is written into it.
pub fn shear_scene(base: &Scene, packing: Option<&Path>, replica: usize, sample: f64) -> Result<Scene, InputError> {
    let first = first_shear(base);
    let inherited = base.keys.stages[..first].iter().rev().find_map(|s| s.isotropic_stress());
    let scene = match packing {
        Some(_) => base.clone(),
        None => sampled(base, replica, sample)?,
    };
    scene.derive("its shear stages", |k| {
        k.stages.drain(..first);
        if let Some(s) = inherited {
            for st in &mut k.stages {
                st.inherit_stress(s);
            }
        }
        if let Some(p) = packing {
            // absolute: a relative path would be read from the scene's directory
            let p = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
            k.particles = ParticleKeys { packing: Some(p.display().to_string()), ..ParticleKeys::default() };
        }
    })
}
