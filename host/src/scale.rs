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
use crate::output::value_at;
use crate::resolve::Resolved;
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
        s.stages.iter().find(|st| st.kind.is_sheared()).or(s.stages.first()).map_or(1.0, |st| st.strain_rate.abs())
    };
    r(scaled) / r(original)
}

/// The report of what the technique does to each stage, in the dimensionless scale.
pub fn report(original: &Resolved, scaled: &Resolved, t: Technique) -> String {
    let mut s = format!("{}\n", t.describe());
    s.push_str("stage  kind             sigma~ -> sigma~'                           rate~ -> rate~'\n");
    for (i, (a, b)) in original.stages.iter().zip(&scaled.stages).enumerate() {
        let rate = match (a.controlled_rate(), b.controlled_rate()) {
            (Some((_, ra)), Some((_, rb))) => format!("{:<12.6e} -> {:<12.6e}", ra, rb),
            _ => "-".to_string(),
        };
        let (sa, sb) = (a.controlled_stresses(), b.controlled_stresses());
        // one row per stress the stage drives or holds; "-" where it holds none
        let stresses: Vec<String> = if sa.is_empty() {
            vec!["-".to_string()]
        } else {
            sa.iter().zip(&sb).map(|((k, x), (_, y))| format!("{k} {x:<12.6e} -> {y:<12.6e}")).collect()
        };
        for (r, st) in stresses.iter().enumerate() {
            let (n, kind, rate) =
                if r == 0 { ((i + 1).to_string(), a.kind.name(), rate.as_str()) } else { (String::new(), "", "") };
            s.push_str(format!("{n:<6} {kind:<16} {st:<42} {rate}").trim_end());
            s.push('\n');
        }
    }
    // six decimals, with an exponent for extreme factors
    s.push_str(&format!(
        "step-count speed-up: {:.6} (the steps to a strain fall as 1/rate~; dt/dt_c unchanged)\n",
        Number(speedup(original, scaled))
    ));
    s
}

/// How two q/p–ε_a curves differ, over the ε_a range they share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveDifference {
    /// max |Δ(q/p)| over the shared range (NaN when they share none)
    pub max_dq: f64,
    /// |Δ| of their peaks (the q/p of largest magnitude, with its sign; NaN when they share
    /// no range)
    pub d_peak: f64,
    /// |Δ ε_v| of their last points (NaN when they share no range)
    pub d_eps_v_end: f64,
    /// the ε_a (or γ) range compared: where both curves are (None when it is empty or a point)
    pub range: Option<(f64, f64)>,
    /// the shared range over the larger of the two curves' ranges (1 when they cover the same
    /// strains, 0 when they share none)
    pub overlap: f64,
}

impl CurveDifference {
    /// `"full"`, `"partial"` or `"none"`: a difference over part of the curves, or over none of
    /// them, does not say that the curves agree.
    pub fn coverage(&self) -> &'static str {
        if self.range.is_none() {
            "none"
        } else if self.overlap >= 0.99 {
            "full"
        } else {
            "partial"
        }
    }
}

/// How `b` differs from `a`: max |Δ(q/p)| over the ε_a range both cover (linear interpolation
/// of `b` at the points of `a` inside it), the difference of their peaks and of their last ε_v,
/// and the range compared.
pub fn curve_difference(a: &[(f64, f64, f64)], b: &[(f64, f64, f64)]) -> CurveDifference {
    let span = |c: &[(f64, f64, f64)]| {
        c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.0), hi.max(p.0)))
    };
    let ((a0, a1), (b0, b1)) = (span(a), span(b));
    let (lo, hi) = (a0.max(b0), a1.min(b1));
    let range = (hi > lo).then_some((lo, hi));
    let widest = (a1 - a0).max(b1 - b0);
    let overlap = if range.is_some() && widest > 0.0 { (hi - lo) / widest } else { 0.0 };
    let interp = |x: f64| value_at(b, x);
    let mut max = if range.is_some() { 0.0f64 } else { f64::NAN };
    for p in a.iter().filter(|p| range.is_some_and(|(lo, hi)| p.0 >= lo && p.0 <= hi)) {
        if let Some((q, _)) = interp(p.0) {
            max = max.max((p.1 - q).abs());
        }
    }
    let peak = |c: &[(f64, f64, f64)]| c.iter().map(|p| p.1).fold(0.0f64, |m, q| if q.abs() > m.abs() { q } else { m });
    let last_ev = |c: &[(f64, f64, f64)]| c.last().map_or(0.0, |p| p.2);
    // (curves that share no range are not compared at all: their peaks and ends are not of
    // the same loading)
    let unless_apart = |x: f64| if range.is_some() { x } else { f64::NAN };
    CurveDifference {
        max_dq: max,
        d_peak: unless_apart((peak(a) - peak(b)).abs()),
        d_eps_v_end: unless_apart((last_ev(a) - last_ev(b)).abs()),
        range,
        overlap,
    }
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
        // (9: at Δt = Δt_c the isotropic servo's 1e-3 per T0 size-scaled by 9 is 9e-3 per step,
        // just within the kernel's limit of 0.01 strain per step; beyond it the scaled scene
        // is refused)
        let s = 9.0f64;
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
    fn the_report_shows_the_stress_each_kind_controls_scaled() {
        // a stiffness factor of 4 scales every held stress by 4: the normal stress of a drained
        // simple shear, the mean stress of a true triaxial, the components a deformation holds
        let text = crate::scene::DEFAULT_SCENE.split("[[stage]]").next().unwrap().to_string()
            + "[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n"
            + "[[stage]]\nkind = \"true_triaxial\"\nb = 0.5\nmean_stress = 1e-4\nstrain_rate = 1e-5\nuntil_axial_strain = 0.001\n"
            + "[[stage]]\nkind = \"simple_shear\"\nnormal_stress = 1e-4\nshear_rate = 1e-5\nuntil_shear_strain = 0.001\n"
            + "[[stage]]\nkind = \"deformation\"\nvelocity_gradient = [[0, 1e-4, 0], [0, 0, 0], [0, 0, 0]]\n"
            + "duration = 1\nstress = { yy = 1e-4, zz = 2e-4 }\n"
            + "[[stage]]\nkind = \"oedometric\"\nstrain_rate = 1e-5\nuntil_axial_strain = 0.001\n";
        let base = Scene::parse(&text, "s.toml", std::path::PathBuf::from(".")).unwrap();
        let t = Technique::Stiffness(4.0);
        let r = report(&resolved(&base), &resolved(&scale_scene(&base, t).unwrap()), t);
        // the rows with their padding collapsed
        let r: String = r.lines().map(|l| l.split_whitespace().collect::<Vec<_>>().join(" ") + "\n").collect();
        for key in ["stress", "mean_stress", "normal_stress", "stress.yy"] {
            let row =
                r.lines().find(|l| l.contains(&format!(" {key} 1.000000e-4"))).unwrap_or_else(|| panic!("{key}:\n{r}"));
            assert!(row.contains("-> 4.000000e-4"), "{row}");
        }
        assert!(r.lines().any(|l| l.contains("stress.zz 2.000000e-4 -> 8.000000e-4")), "{r}");
        let oed = r.lines().find(|l| l.contains("oedometric")).unwrap();
        assert!(oed.split_whitespace().nth(2) == Some("-"), "oedometric holds no stress: {oed}");
        assert!(!r.contains("0.000000e0 -> 0.000000e0"), "{r}");
    }

    #[test]
    fn curve_difference_of_shifted_curves() {
        let a: Vec<_> = (0..11).map(|k| (k as f64 * 0.01, 0.5, 0.0)).collect();
        let b: Vec<_> = (0..11).map(|k| (k as f64 * 0.01, 0.6, 0.01)).collect();
        let c = curve_difference(&a, &b);
        assert!(
            (c.max_dq - 0.1).abs() < 1e-12 && (c.d_peak - 0.1).abs() < 1e-12 && (c.d_eps_v_end - 0.01).abs() < 1e-12
        );
        assert_eq!((c.range, c.coverage()), (Some((0.0, 0.1)), "full"));
    }

    #[test]
    fn curves_that_do_not_overlap_are_not_called_equal() {
        // compression to +0.1 against extension to -0.1: they share only ε_a = 0
        let up: Vec<_> = (0..11).map(|k| (k as f64 * 0.01, 1.2 * k as f64 / 10.0, 0.0)).collect();
        let down: Vec<_> = (0..11).map(|k| (-(k as f64) * 0.01, -1.1 * k as f64 / 10.0, 0.0)).collect();
        let c = curve_difference(&up, &down);
        assert_eq!((c.range, c.coverage(), c.overlap), (None, "none", 0.0));
        assert!(c.max_dq.is_nan(), "no difference is reported over no range: {}", c.max_dq);
        // (peaks +1.2 and -1.1 of two other loadings: no difference is reported either)
        assert!(c.d_peak.is_nan() && c.d_eps_v_end.is_nan(), "{c:?}");
        // half the strain range: partial
        let half: Vec<_> = up.iter().copied().take(6).collect();
        let c = curve_difference(&up, &half);
        assert_eq!((c.range, c.coverage()), (Some((0.0, 0.05)), "partial"));
        assert!((c.overlap - 0.5).abs() < 1e-12);
        assert!(c.max_dq < 1e-12);
    }
}
