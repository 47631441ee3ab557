//! `dimdem scale`: what a scaling technique does in the dimensionless scale (docs/PHYSICS.md §7).
//!
//! With the damping ratio ξ held, scaling a physical input changes T0 and so the
//! dimensionless inputs: density ρ → s·ρ gives T0 → √s·T0 and ε̇̃ → √s·ε̇̃; stiffness
//! E → E/s gives ε̇̃ → √s·ε̇̃ and σ̃ → s·σ̃; size (all radii ×s, L0 ×s) gives ε̇̃ → s·ε̇̃.
//! The scaled scene is computed here by that arithmetic, not by the table: the stage values
//! are taken back to physical units with the old scales and made dimensionless again with the
//! scaled ones (a dimensionless scene counts as ρ = E = L0 = 1).

use dimdem_core::{KgPerM3, Meters, Number, Pascals, Scales};

use crate::error::InputError;
use crate::resolve::Resolved;
use crate::scene::{Scene, StageKind, Units};

/// A scaling technique and its factor s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Technique {
    /// ρ → s·ρ
    Density(f64),
    /// E → E/s
    Stiffness(f64),
    /// radii → s·radii
    Size(f64),
}

impl Technique {
    /// Name and factor.
    pub fn describe(&self) -> String {
        match self {
            Self::Density(s) => format!("density scaling rho -> {} rho", Number(*s)),
            Self::Stiffness(s) => format!("stiffness scaling E -> E/{}", Number(*s)),
            Self::Size(s) => format!("size scaling R -> {} R", Number(*s)),
        }
    }
    /// The factor s.
    pub fn factor(&self) -> f64 {
        match *self {
            Self::Density(s) | Self::Stiffness(s) | Self::Size(s) => s,
        }
    }
}

/// The scaled scene, as a scene file would give it (same packing in units of the new L0, same
/// ξ, ν, μ, Δt/Δt_c). An SI scene scales its material (ρ ×s, E ÷s) or every length of its
/// particles (×s): its physical stresses and rates stay, and [`crate::resolve`] makes them
/// dimensionless with the new scales. A dimensionless scene counts as ρ = E = L0 = 1: its
/// stresses and rates are taken to physical units with those scales and made dimensionless
/// again with the scaled ones.
pub fn scale_scene(scene: &Scene, t: Technique) -> Result<Scene, InputError> {
    let s = t.factor();
    if !(s.is_finite() && s > 0.0) {
        return Err(InputError::new(format!("scaling factor {}: must be a finite number > 0", Number(s))));
    }
    let unit = Scales::new(KgPerM3(1.0), Pascals(1.0), Meters(1.0)).map_err(InputError::new)?;
    let scaled = match t {
        Technique::Density(s) => Scales::new(KgPerM3(s), Pascals(1.0), Meters(1.0)),
        Technique::Stiffness(s) => Scales::new(KgPerM3(1.0), Pascals(1.0 / s), Meters(1.0)),
        Technique::Size(s) => Scales::new(KgPerM3(1.0), Pascals(1.0), Meters(s)),
    }
    .map_err(|e| InputError::new(format!("--{}: {e}", t.describe())))?;
    scene.derive(&t.describe(), |k| match (k.units, t) {
        (Units::Dimensionless, _) => {
            for st in &mut k.stages {
                st.map_stresses(|x| scaled.stress(unit.stress_si(x)));
                st.map_rates(|r| scaled.rate(unit.rate_si(r)));
            }
        }
        (Units::Si, Technique::Density(s)) => k.material.density = k.material.density.map(|d| d * s),
        (Units::Si, Technique::Stiffness(s)) => k.material.youngs_modulus = k.material.youngs_modulus.map(|e| e / s),
        (Units::Si, Technique::Size(s)) => {
            let p = &mut k.particles;
            for x in [&mut p.radius_min, &mut p.radius_max, &mut p.radius_median].into_iter().flatten() {
                *x *= s;
            }
            for v in [&mut p.radii, &mut p.cell].into_iter().flatten() {
                v.iter_mut().for_each(|x| *x *= s);
            }
            if p.packing.is_some() {
                p.packing_scale = Some(p.packing_scale.unwrap_or(1.0) * s);
            }
        }
    })
}

/// The step-count speed-up of the scaled scene: the steps to reach a strain are
/// ε/(ε̇̃·Δt̃), Δt̃ being the same fraction of Δt̃_c = 2R̃_min in both.
pub fn speedup(original: &Resolved, scaled: &Resolved) -> f64 {
    let r = |s: &Resolved| {
        s.stages.iter().find(|st| st.kind.is_shear()).or(s.stages.first()).map_or(1.0, |st| st.strain_rate.abs())
    };
    r(scaled) / r(original)
}

/// The report of what the technique does to each stage, in the dimensionless scale.
pub fn report(original: &Resolved, scaled: &Resolved, t: Technique) -> String {
    let mut s = format!("{}\n", t.describe());
    s.push_str("stage  kind             sigma~ -> sigma~'            rate~ -> rate~'\n");
    for (i, (a, b)) in original.stages.iter().zip(&scaled.stages).enumerate() {
        let (sa, sb) = match a.kind {
            StageKind::Triaxial => (a.lateral_stress, b.lateral_stress),
            _ => (a.stress, b.stress),
        };
        s.push_str(&format!(
            "{:<6} {:<16} {:<12.6e} -> {:<12.6e}  {:<12.6e} -> {:<12.6e}\n",
            i + 1,
            a.kind.name(),
            sa,
            sb,
            a.strain_rate,
            b.strain_rate
        ));
    }
    // six decimals, with an exponent for extreme factors
    s.push_str(&format!(
        "step-count speed-up: {:.6} (the steps to a strain fall as 1/rate~; dt/dt_c unchanged)\n",
        Number(speedup(original, scaled))
    ));
    s
}

/// Maximum |Δ(q/p)| between two curves over the ε_a range they share (linear interpolation
/// of `b` at the points of `a`), the difference of their peaks and of their last ε_v.
pub fn curve_difference(a: &[(f64, f64, f64)], b: &[(f64, f64, f64)]) -> (f64, f64, f64) {
    let interp = |x: f64| -> Option<(f64, f64)> {
        for w in b.windows(2) {
            let (x0, x1) = (w[0].0, w[1].0);
            if (x0 <= x && x <= x1) || (x1 <= x && x <= x0) {
                let t = if x1 != x0 { (x - x0) / (x1 - x0) } else { 0.0 };
                return Some((w[0].1 + t * (w[1].1 - w[0].1), w[0].2 + t * (w[1].2 - w[0].2)));
            }
        }
        None
    };
    let mut max = 0.0f64;
    for p in a {
        if let Some((q, _)) = interp(p.0) {
            max = max.max((p.1 - q).abs());
        }
    }
    let peak = |c: &[(f64, f64, f64)]| c.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let last_ev = |c: &[(f64, f64, f64)]| c.last().map_or(0.0, |p| p.2);
    (max, (peak(a) - peak(b)).abs(), (last_ev(a) - last_ev(b)).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resolved(s: &Scene) -> Resolved {
        crate::run::prepare(s.clone()).unwrap().resolved
    }

    #[test]
    fn table_of_paper_section_7() {
        // the default scene and the same in SI units (glass beads, L0 = 1 mm)
        let dimensionless = Scene::default_scene();
        let si = Scene::from_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenes/glass_beads_si.toml"
        )))
        .unwrap();
        // (25: at a size factor of 100 the isotropic servo's 1e-3 per T0 becomes 0.1, beyond
        // the kernel's limit of 0.01 strain per step, and the scaled scene is refused)
        let s = 25.0f64;
        let tol = 1e-12;
        for (base, (t, rate_f, stress_f)) in [&dimensionless, &si].into_iter().flat_map(|b| {
            [
                (Technique::Density(s), s.sqrt(), 1.0),
                (Technique::Stiffness(s), s.sqrt(), s),
                (Technique::Size(s), s, 1.0),
            ]
            .map(|c| (b, c))
        }) {
            let (base, sc) = (resolved(base), resolved(&scale_scene(base, t).unwrap()));
            for (a, b) in base.stages.iter().zip(&sc.stages) {
                assert!((b.strain_rate / a.strain_rate - rate_f).abs() < tol * rate_f, "{t:?}");
                if a.stress > 0.0 {
                    assert!((b.stress / a.stress - stress_f).abs() < tol * stress_f, "{t:?}");
                }
            }
            assert!((speedup(&base, &sc) - rate_f).abs() < tol * rate_f);
        }
    }

    #[test]
    fn curve_difference_of_shifted_curves() {
        let a: Vec<_> = (0..11).map(|k| (k as f64 * 0.01, 0.5, 0.0)).collect();
        let b: Vec<_> = (0..11).map(|k| (k as f64 * 0.01, 0.6, 0.01)).collect();
        let (m, p, e) = curve_difference(&a, &b);
        assert!((m - 0.1).abs() < 1e-12 && (p - 0.1).abs() < 1e-12 && (e - 0.01).abs() < 1e-12);
    }
}
