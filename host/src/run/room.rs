//! Whether a scene's stages leave its cell room for the minimum image, checked before the run.
//!
//! The kernel refuses any step that would make a perpendicular width of the cell w_k smaller
//! than 2·(2·R̃_max + skin) (the minimum image); a scene whose spheres are too few for the
//! strains it asks for would otherwise fail mid-run. Before the run, the narrowest width is
//! estimated as
//!
//! w_min ≈ A · (V_s/φ_d)^(1/3) · Π_stages n_s,
//!
//! with V_s the spheres' volume, φ_d = [`DENSEST_SOLID_FRACTION`] (a file packing denser than
//! φ_d keeps its own widths), A = [`ANISOTROPY`] the narrowing of one axis the stress servo
//! lets through while it compresses (the axes of a small sample do not strain alike), and n_s
//! the most stage s narrows a width:
//! - an axial stage to ε_a (or a strain-cyclic one of amplitude ε_a): e^(−|ε_a|) (log strain;
//!   in extension the lateral axes shorten, by less);
//! - a simple shear to γ: 1/√(1 + min(|γ|, t_f)²), t_f = [`FLIP_TILT`] (the cell is flipped
//!   back at that tilt);
//! - a deformation: e^(min(0, min_k L̃_kk)·t̃), times the sheared cell's 1/√(1 + t_f²) when L̃
//!   has a shear component;
//! - a stress-cyclic stage, whose strain is not known before it runs: the sheared cell's
//!   1/√(1 + t_f²) (simple shear) or e^(−0.05) (axial);
//! - isotropic compression and relaxation: 1 (the compression is φ_d's).
//!
//! The estimate errs on the side of refusing: the strains of successive stages are multiplied
//! as if none were ever recovered, and φ_d is denser than a frictional sample gets.

use crate::packing::{Packing, DENSEST_SOLID_FRACTION};
use crate::resolve::{Resolved, Stage};
use crate::scene::StageKind;
use dimdem_core::{Cell, FLIP_TILT};

/// The narrowing of one axis against the cube root of the volume that the isotropic servo
/// lets through: measured at the end of the isotropic stage of the default scene at 20–28
/// spheres (h_z/V^(1/3) = 0.90–0.99) and of a 1,500-sphere gradation of size ratio 20 (0.946).
pub const ANISOTROPY: f64 = 0.9;

/// The axial strain assumed for a stress-controlled cyclic axial stage.
const STRESS_CYCLIC_STRAIN: f64 = 0.05;

/// The most `st` may narrow a perpendicular width of the cell (a factor ≤ 1).
pub fn narrowing(st: &Stage) -> f64 {
    let sheared = 1.0 / (1.0 + FLIP_TILT * FLIP_TILT).sqrt();
    let by_strain = st.cyclic.map_or(Some(st.until_axial_strain), |c| (!c.by_stress).then_some(c.amplitude));
    match st.kind {
        StageKind::Isotropic | StageKind::Relax => 1.0,
        StageKind::SimpleShear => by_strain.map_or(sheared, |g| 1.0 / (1.0 + g.abs().min(FLIP_TILT).powi(2)).sqrt()),
        StageKind::Deformation => {
            let l = &st.velocity_gradient;
            let shortest = (0..3).map(|k| l[k][k]).fold(0.0, f64::min);
            let shear = (0..3).any(|i| (0..3).any(|j| i != j && l[i][j] != 0.0));
            (shortest * st.duration).exp() * if shear { sheared } else { 1.0 }
        }
        _ => (-by_strain.unwrap_or(STRESS_CYCLIC_STRAIN).abs()).exp(),
    }
}

/// The narrowest width (L0) the run of `r` on `packing` (dimensionless) is estimated to reach,
/// and the stage (from 0) it is reached in: see the module's formula.
pub fn narrowest(r: &Resolved, packing: &Packing) -> (f64, Option<usize>) {
    let solid: f64 = packing.particles.iter().map(|p| dimdem_core::sphere_mass(p.radius)).sum();
    let cell = match (packing.matrix, packing.cell) {
        (Some(h), _) => Cell::from_matrix(h),
        (None, Some(c)) => Cell::new(c),
        (None, None) => Cell::new([(solid / DENSEST_SOLID_FRACTION).cbrt(); 3]),
    };
    let Ok(cell) = cell else { return (f64::NAN, None) };
    // compressed to φ_d, unless it is denser already
    let dense = (solid / DENSEST_SOLID_FRACTION / cell.volume()).cbrt().min(1.0);
    let mut w = ANISOTROPY * dense * cell.widths().into_iter().fold(f64::INFINITY, f64::min);
    let mut at = None;
    for (i, st) in r.stages.iter().enumerate() {
        let n = narrowing(st);
        if n < 1.0 {
            w *= n;
            at = Some(i);
        }
    }
    (w, at)
}

/// `Err(message)` (beginning "too few spheres for this scene") when the estimated narrowest width of the run is below the minimum-image
/// limit 2·(2·R̃_max + skin): which stage gets there, and how many spheres of these radii
/// would do (the width grows as N^(1/3)).
pub fn check(r: &Resolved, packing: &Packing) -> Result<(), String> {
    let limit = 2.0 * (2.0 * packing.r_max() + r.params.skin);
    let (w, at) = narrowest(r, packing);
    if w >= limit || w.is_nan() {
        return Ok(());
    }
    let n = packing.particles.len();
    let need = (n as f64 * (limit / w).powi(3)).ceil();
    let by = match at {
        Some(i) => format!(", by the end of stage {} ({})", i + 1, r.stages[i].kind.name()),
        None => String::new(),
    };
    Err(format!(
        "too few spheres for this scene: compressed to a solid fraction of {DENSEST_SOLID_FRACTION}, with the servo's anisotropy {ANISOTROPY} and the stages' strains, the cell's narrowest width would come to {w:.3}{by}, below the minimum-image limit 2·(2·R_max + skin) = {limit:.3} the kernel refuses to step under; at least {need} spheres of these radii are needed (or smaller strains)"
    ))
}
