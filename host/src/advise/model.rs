//! Predicting a combination of knobs from the sweep's single-knob errors.
//!
//! With e_s the error of the scene's own setting and e_k that of knob k alone (both against
//! the reference, signed), the step, the precision and the damping of the spins add:
//! e = e_s + Σ_k (e_k − e_s). The strain rate (factor f) and the shear stages' damping ratio ξ
//! do not: the mass-damping force −α·m·v against the contact forces scales with α·v ∝ ξ·f,
//! so that without damping the rate matters little and with it a great deal. With E_ξ(x) the
//! error against ξ = x at the scene's rate (linear between the sweep's values and beyond the
//! last two) and E_f(f) against the rate at the scene's ξ_s:
//! e(f, ξ) = E_ξ(ξ·f) + E_f(f) − E_ξ(ξ_s·f). At f = 1 it is E_ξ(ξ), at ξ = ξ_s it is E_f(f).
//! The cost is the scene's wall time times each knob's ratio to it. A prediction only orders
//! the candidates: the advice is what the replicas measure.

use super::Setting;
use crate::scene::Scene;
use crate::sweep::ensemble::{largest, stat, Stat};
use crate::sweep::{shear_xi, CurveMeasures, Outcome, RunResult, Step};

/// A predicted combination.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// its setting
    pub setting: Setting,
    /// the predicted largest |error| + 2·SE of the three measures
    pub worst: f64,
    /// the predicted wall seconds of one replica
    pub wall_s: f64,
}

/// The raw measures a run is compared by: q/p at the three small strains, q/p over the window,
/// ε_v at the end.
type Raw = [f64; 5];

pub(super) fn raw(m: &CurveMeasures) -> Raw {
    [m.qp_at[0], m.qp_at[1], m.qp_at[2], m.qp_window, m.ev_end]
}

/// One knob's measured effect: its setting, its differences from the reference replica by
/// replica (NaN where either failed), its wall time and the largest Δt̃/Δt̃_crit any replica
/// took.
#[derive(Debug, Clone)]
struct Effect {
    setting: Setting,
    d: Vec<Raw>,
    wall_s: f64,
    worst_dt_over_dt_crit: f64,
}

/// Whether a step may be advised, given the largest Δt̃/Δt̃_crit its replicas took: an
/// adaptive step always (it is never refused), a fixed one only when it kept the margin the
/// adaptive step keeps, Δt̃ ≤ [`dimdem_core::ADAPTIVE_SAFETY`]·Δt̃_crit at every step of every
/// replica (a fixed step that came closer may be refused on another packing of the scene: a
/// 300-sphere packing at Δt = Δt_c was, at 1.00015 of its bound). NaN (unknown) does not pass.
pub fn safe_step(step: Step, worst_dt_over_dt_crit: f64) -> bool {
    match step {
        Step::Adaptive(_) => true,
        Step::Fixed(..) => worst_dt_over_dt_crit <= dimdem_core::ADAPTIVE_SAFETY,
    }
}

/// The largest Δt̃/Δt̃_crit of `runs` (NaN when any is unknown).
pub fn worst_ratio<'a>(runs: impl IntoIterator<Item = &'a RunResult>) -> f64 {
    runs.into_iter().map(|r| r.worst_dt_over_dt_crit).fold(0.0, |a, b| {
        if a.is_nan() || b.is_nan() {
            f64::NAN
        } else {
            a.max(b)
        }
    })
}

fn effects(outcomes: &[Outcome], reference: &[Raw], knob: &str) -> Vec<Effect> {
    outcomes
        .iter()
        .filter(|o| o.knob == knob && o.failed() == 0)
        .filter_map(|o| {
            let d = o.runs.iter().zip(reference).map(|(r, x)| {
                let a = raw(&r.measures);
                [0, 1, 2, 3, 4].map(|m| a[m] - x[m])
            });
            let worst_dt_over_dt_crit = worst_ratio(&o.runs);
            Some(Effect { setting: o.setting?, d: d.collect(), wall_s: o.wall_s(), worst_dt_over_dt_crit })
        })
        .collect()
}

/// The three errors (the largest of the small strains, the window, the end) of per-replica
/// differences.
fn errors_of(d: &[Raw]) -> [Stat; 3] {
    let col = |m: usize| stat(&d.iter().map(|x| x[m]).collect::<Vec<_>>());
    [largest(&[col(0), col(1), col(2)]), col(3), col(4)]
}

/// The largest |mean| + 2·SE (∞ when one is unknown).
pub fn worst(errors: &[Stat; 3]) -> f64 {
    errors
        .iter()
        .map(|e| {
            if e.mean.is_finite() {
                e.mean.abs() + 2.0 * if e.se.is_finite() { e.se } else { 0.0 }
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max)
}

/// y at x on the polyline through `pts` (sorted by x), extended by its end segments.
fn polyline(pts: &[(f64, f64)], x: f64) -> f64 {
    match pts.len() {
        0 => f64::NAN,
        1 => pts[0].1,
        n => {
            let k = pts.windows(2).position(|w| x <= w[1].0).unwrap_or(n - 2);
            let (a, b) = (pts[k], pts[k + 1]);
            a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
        }
    }
}

/// The predicted combinations of the knobs the sweep of `swept` measured, whose predicted
/// largest |error| + 2·SE is within `tolerance`, cheapest first. The prediction is made replica
/// by replica (each replica's differences from the reference combine), so that its standard
/// error is that of the combination, not a sum of the knobs' own.
pub fn candidates(swept: &Scene, outcomes: &[Outcome], tolerance: f64) -> Vec<Candidate> {
    let Some(reference) = outcomes.first() else { return Vec::new() };
    let reference: Vec<Raw> = reference.runs.iter().map(|r| raw(&r.measures)).collect();
    let Some(scene) = effects(outcomes, &reference, "scene").first().cloned() else { return Vec::new() };
    let k = reference.len();
    let xi_s = shear_xi(swept);
    let xis: Vec<Effect> = effects(outcomes, &reference, "damping_ratio");
    // E_ξ(x), replica by replica: the ξ sweep at the scene's rate, with the scene at ξ_s
    let mut e_xi: Vec<(f64, &Effect)> = xis.iter().map(|e| (e.setting.damping_ratio.unwrap_or(xi_s), e)).collect();
    if !e_xi.iter().any(|p| p.0 == xi_s) {
        e_xi.push((xi_s, &scene));
    }
    e_xi.sort_by(|a, b| a.0.total_cmp(&b.0));
    let exi = |r: usize, m: usize, x: f64| polyline(&e_xi.iter().map(|p| (p.0, p.1.d[r][m])).collect::<Vec<_>>(), x);
    let with = |knobs: &[&str]| {
        let mut v = vec![scene.clone()];
        for knob in knobs {
            v.extend(effects(outcomes, &reference, knob));
        }
        v
    };
    let rates = with(&["strain_rate"]);
    // (only the steps that kept their margin: see `safe_step`)
    let mut steps = with(&["dt_over_dt_c", "rigorous_policy", "adaptive"]);
    steps.retain(|e| safe_step(e.setting.step, e.worst_dt_over_dt_crit));
    let kernels = with(&["precision_f32", "math_micromath"]);
    let spins = with(&["damp_rotations"]);
    let mut xi_list: Vec<Option<f64>> = vec![None];
    xi_list.extend(xis.iter().map(|e| e.setting.damping_ratio));
    let mut out = Vec::new();
    for rt in &rates {
        for &xi in &xi_list {
            for st in &steps {
                for kn in &kernels {
                    for sp in &spins {
                        let f = rt.setting.rates;
                        let x = xi.unwrap_or(xi_s);
                        let d: Vec<Raw> = (0..k)
                            .map(|r| {
                                [0, 1, 2, 3, 4].map(|m| {
                                    let add = |e: &Effect| e.d[r][m] - scene.d[r][m];
                                    exi(r, m, x * f) + rt.d[r][m] - exi(r, m, xi_s * f) + add(st) + add(kn) + add(sp)
                                })
                            })
                            .collect();
                        let w = worst(&errors_of(&d));
                        let ratio = |e: &Effect| e.wall_s / scene.wall_s;
                        let wall = scene.wall_s * ratio(rt) * ratio(st) * ratio(kn) * ratio(sp);
                        let setting = Setting {
                            step: st.setting.step,
                            precision: kn.setting.precision,
                            math: kn.setting.math,
                            rates: f,
                            damping_ratio: xi,
                            damp_rotations: sp.setting.damp_rotations,
                            // (the advice does not combine local damping or ramps yet)
                            local_damping: None,
                            ramp_strain: None,
                            restitution: None,
                            sample: 1.0,
                        };
                        if w <= tolerance && wall.is_finite() {
                            out.push(Candidate { setting, worst: w, wall_s: wall });
                        }
                    }
                }
            }
        }
    }
    out.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s).then(a.worst.total_cmp(&b.worst)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::RunResult;

    /// A run whose every q/p measure is `qp` (ε_v 0), taking `wall` seconds.
    fn run(qp: f64, wall: f64) -> RunResult {
        let measures = CurveMeasures { qp_at: [qp; 3], qp_window: qp, ev_end: 0.0 };
        RunResult { status: "ok".into(), wall_s: wall, measures, worst_dt_over_dt_crit: 0.5, ..RunResult::not_run("") }
    }

    #[test]
    fn a_fixed_step_that_came_near_its_bound_is_never_a_candidate() {
        // the scene's fixed step (Δt = Δt_c) is the cheapest and exact, but one replica took
        // 0.85 of its bound; the adaptive step costs twice as much and is within the tolerance
        let base = Scene::default_scene();
        let fixed = Setting { step: Step::Fixed(1.0, crate::scene::Stability::Paper), ..Setting::of_scene(&base) };
        let outcome = |knob: &'static str, setting: Setting, err: f64, wall: f64, near: f64| Outcome {
            knob,
            value: 1.0,
            map: false,
            setting: Some(setting),
            runs: (0..4)
                .map(|r| RunResult { worst_dt_over_dt_crit: if r == 2 { near } else { 0.5 }, ..run(0.5 + err, wall) })
                .collect(),
            errors: [Stat::ZERO; 3],
            significant: None,
        };
        let adaptive = Setting { step: Step::Adaptive(0.8), ..fixed };
        for (near, advised) in [(0.85, adaptive.step), (0.8, fixed.step), (f64::NAN, adaptive.step)] {
            let all = vec![
                outcome("reference", fixed, 0.0, 10.0, 0.5),
                outcome("scene", fixed, 0.0, 1.0, near),
                outcome("adaptive", adaptive, 0.005, 2.0, 0.8),
            ];
            let c = candidates(&base, &all, 0.01);
            assert!(
                !c.is_empty()
                    && c.iter()
                        .all(|x| safe_step(x.setting.step, if x.setting.step == fixed.step { near } else { 0.8 })),
                "{near}: {c:?}"
            );
            assert_eq!(c[0].setting.step, advised, "{near}: {c:?}");
        }
    }

    #[test]
    fn rate_and_damping_combine_through_their_product() {
        // a synthetic sweep in which the only error is the damping's, c·ξ·f (c = 1), and the
        // cost is 1/f: the undamped shear at 8 times the rate is exact and the cheapest
        let base = Scene::default_scene();
        let s = Setting::of_scene(&base);
        let xi_s = shear_xi(&base);
        let reference: Vec<f64> = (0..4).map(|r| 0.5 + 0.01 * r as f64).collect();
        let outcome = |knob: &'static str, value: f64, setting: Setting, err: f64, wall: f64| Outcome {
            knob,
            value,
            map: false,
            setting: Some(setting),
            runs: reference.iter().map(|q| run(q + err, wall)).collect(),
            errors: [Stat::ZERO; 3],
            significant: None,
        };
        let mut all = vec![outcome("reference", 0.125, s, 0.0, 10.0), outcome("scene", 1.0, s, xi_s, 1.0)];
        for f in [0.25, 0.5, 2.0, 4.0, 8.0] {
            all.push(outcome("strain_rate", f, Setting { rates: f, ..s }, xi_s * f, 1.0 / f));
        }
        for xi in [0.0, 0.01, 0.02, 0.05, 0.2] {
            all.push(outcome("damping_ratio", xi, Setting { damping_ratio: Some(xi), ..s }, xi, 1.0));
        }
        let c = candidates(&base, &all, 0.01);
        let best = &c[0];
        assert_eq!((best.setting.rates, best.setting.damping_ratio), (8.0, Some(0.0)), "{c:?}");
        assert!(best.worst < 1e-12 && (best.wall_s - 0.125).abs() < 1e-12, "{best:?}");
        // every candidate is within the tolerance, cheapest first
        assert!(c.iter().all(|x| x.worst <= 0.01));
        assert!(c.windows(2).all(|w| w[0].wall_s <= w[1].wall_s));
        // the additive model alone would have predicted 0.8 − 0.1 for it and missed it
        assert!(!c.iter().any(|x| x.setting.rates == 8.0 && x.setting.damping_ratio.is_none()));
    }

    #[test]
    fn polyline_interpolates_and_extends() {
        let pts = [(0.0, 0.0), (0.1, 0.2), (0.2, 0.3)];
        // (x, y)
        for (x, y) in [(0.05, 0.1), (0.1, 0.2), (0.15, 0.25), (0.4, 0.5), (-0.1, -0.2)] {
            assert!((polyline(&pts, x) - y).abs() < 1e-12, "{x}: {}", polyline(&pts, x));
        }
        assert_eq!(polyline(&[(1.0, 3.0)], 5.0), 3.0);
        assert!(polyline(&[], 1.0).is_nan());
    }
}
