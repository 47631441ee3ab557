//! `dimdem scale`: what a scaling technique does in the dimensionless scale (PHYSICS §7).
//!
//! With the damping ratio ξ held, scaling a physical input changes T0 and so the
//! dimensionless inputs: density ρ → s·ρ gives T0 → √s·T0 and ε̇̃ → √s·ε̇̃; stiffness
//! E → E/s gives ε̇̃ → √s·ε̇̃ and σ̃ → s·σ̃; size (all radii ×s, L0 ×s) gives ε̇̃ → s·ε̇̃.
//! The scaled scene is computed here by that arithmetic, not by the table: the stage values
//! are taken back to physical units with the old scales and made dimensionless again with the
//! scaled ones (a dimensionless scene counts as ρ = E = L0 = 1).

use dimdem_core::{KgPerM3, Meters, Number, Pascals, Scales};

use crate::scene::{Scene, Units};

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

/// The scaled scene (same packing in units of the new L0, same ξ, ν, μ, Δt/Δt_c).
pub fn scale_scene(scene: &Scene, t: Technique) -> Result<Scene, String> {
    let s = t.factor();
    if !(s.is_finite() && s > 0.0) {
        return Err(format!("scaling factor {}: must be a finite number > 0", Number(s)));
    }
    let old = match scene.units {
        Units::Si(sc) => sc,
        Units::Dimensionless => Scales::new(KgPerM3(1.0), Pascals(1.0), Meters(1.0)).map_err(|e| e.to_string())?,
    };
    let (rho, e, l0) = (old.density().0, old.youngs_modulus().0, old.l0().0);
    let new = match t {
        Technique::Density(s) => Scales::new(KgPerM3(rho * s), Pascals(e), Meters(l0)),
        Technique::Stiffness(s) => Scales::new(KgPerM3(rho), Pascals(e / s), Meters(l0)),
        Technique::Size(s) => Scales::new(KgPerM3(rho), Pascals(e), Meters(l0 * s)),
    }
    .map_err(|e| e.to_string())?;
    let mut out = scene.clone();
    for st in &mut out.stages {
        st.stress = new.stress(old.stress_si(st.stress));
        st.lateral_stress = new.stress(old.stress_si(st.lateral_stress));
        st.strain_rate = new.rate(old.rate_si(st.strain_rate));
        st.servo_max_rate = new.rate(old.rate_si(st.servo_max_rate));
    }
    // lengths in units of L0: the physical radii scale with L0 for size scaling, so the
    // dimensionless packing is unchanged in every case
    if let Units::Si(_) = scene.units {
        out.units = Units::Si(new);
    }
    Ok(out)
}

/// The step-count speed-up of the scaled scene: the steps to reach a strain are
/// ε/(ε̇̃·Δt̃), Δt̃ being the same fraction of Δt̃_c = 2R̃_min in both.
pub fn speedup(original: &Scene, scaled: &Scene) -> f64 {
    let r = |s: &Scene| {
        s.stages.iter().find(|st| st.kind.is_shear()).or(s.stages.first()).map_or(1.0, |st| st.strain_rate.abs())
    };
    r(scaled) / r(original)
}

/// The report of what the technique does to each stage.
pub fn report(original: &Scene, scaled: &Scene, t: Technique) -> String {
    let mut s = format!("{}\n", t.describe());
    s.push_str("stage  kind             sigma~ -> sigma~'            rate~ -> rate~'\n");
    for (i, (a, b)) in original.stages.iter().zip(&scaled.stages).enumerate() {
        let (sa, sb) = match a.kind {
            crate::scene::StageKind::Triaxial => (a.lateral_stress, b.lateral_stress),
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

    #[test]
    fn table_of_paper_section_7() {
        let base = Scene::default_scene();
        let s = 100.0f64;
        let tol = 1e-12;
        for (t, rate_f, stress_f) in [
            (Technique::Density(s), s.sqrt(), 1.0),
            (Technique::Stiffness(s), s.sqrt(), s),
            (Technique::Size(s), s, 1.0),
        ] {
            let sc = scale_scene(&base, t).unwrap();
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
