//! The statistics of an ensemble of replicas: what one shear curve is measured by
//! ([`CurveMeasures`]), a configuration's error against the reference with its standard error
//! ([`paired`] on the same prepared packings, [`unpaired`] on different ones), when an error is
//! [`significant`], and the [`pareto_front`] of cost against error.
//!
//! A single curve of a 1,000-sphere packing is chaotic past ε_a ≈ 0.01: a numerical
//! perturbation moves q/p by up to 0.1. An error is therefore a difference of ensemble means,
//! and it means something only beside its standard error: with K replicas and the paired
//! differences d_k = x_k − x_ref,k, the error is d̄ and its standard error s_d/√K (s_d the
//! sample standard deviation, K − 1 in the denominator); it is significant when |d̄| > 2·SE
//! (about 95 % for a normal d̄; with few replicas, a lenient test).

use crate::output::value_at;

/// The strains (|ε_a|) at which q/p is compared: the early, deterministic part of a curve.
pub const SMALL_STRAINS: [f64; 3] = [0.005, 0.01, 0.02];

/// The fraction of the shear strain, at its end, over which q/p is averaged.
pub const WINDOW: f64 = 0.2;

/// What one shear curve (ε_a, q/p, ε_v) is measured by.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurveMeasures {
    /// q/p at |ε_a| = each of [`SMALL_STRAINS`] (linear between rows; NaN when the curve does
    /// not reach it)
    pub qp_at: [f64; 3],
    /// the mean q/p of the rows in the last [`WINDOW`] of the curve's |ε_a| range
    pub qp_window: f64,
    /// ε_v of the last row
    pub ev_end: f64,
}

impl CurveMeasures {
    /// Every measure NaN (a run that failed).
    pub const NONE: Self = Self { qp_at: [f64::NAN; 3], qp_window: f64::NAN, ev_end: f64::NAN };

    /// The measures of a curve; [`Self::NONE`] for one with no rows.
    pub fn of(points: &[(f64, f64, f64)]) -> Self {
        let Some(&(a_end, _, ev_end)) = points.last() else { return Self::NONE };
        // in |ε_a|, so that extension is measured as compression is
        let magnitude: Vec<(f64, f64, f64)> = points.iter().map(|&(a, q, v)| (a.abs(), q, v)).collect();
        let at = |e: f64| value_at(&magnitude, e).map_or(f64::NAN, |(q, _)| q);
        let from = (1.0 - WINDOW) * a_end.abs();
        let window: Vec<f64> = points.iter().filter(|p| p.0.abs() >= from).map(|p| p.1).collect();
        Self { qp_at: SMALL_STRAINS.map(at), qp_window: mean(&window), ev_end }
    }
}

/// A mean over replicas with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    /// the mean (NaN with no value)
    pub mean: f64,
    /// its standard error s/√n (NaN with fewer than two values)
    pub se: f64,
    /// how many values
    pub n: usize,
}

impl Stat {
    /// No value.
    pub const NONE: Self = Self { mean: f64::NAN, se: f64::NAN, n: 0 };
    /// An exact zero (the reference against itself).
    pub const ZERO: Self = Self { mean: 0.0, se: 0.0, n: 0 };
}

fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        f64::NAN
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// The mean and standard error of the finite values of `xs`.
pub fn stat(xs: &[f64]) -> Stat {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    let m = mean(&v);
    let se = if n < 2 {
        f64::NAN
    } else {
        let ss: f64 = v.iter().map(|x| (x - m) * (x - m)).sum();
        (ss / (n - 1) as f64).sqrt() / (n as f64).sqrt()
    };
    Stat { mean: m, se, n }
}

/// The error of `a` against `b` measured on the same replicas: the statistics of the
/// differences a_k − b_k over the replicas where both are finite.
pub fn paired(a: &[f64], b: &[f64]) -> Stat {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).filter(|d| d.is_finite()).collect();
    stat(&d)
}

/// The error of `a` against `b` measured on different replicas (another sample size): the
/// difference of the means, with the standard errors added in quadrature.
pub fn unpaired(a: &[f64], b: &[f64]) -> Stat {
    let (sa, sb) = (stat(a), stat(b));
    Stat { mean: sa.mean - sb.mean, se: sa.se.hypot(sb.se), n: sa.n.min(sb.n) }
}

/// |mean| > 2·SE; `None` when the standard error is unknown (fewer than two replicas).
pub fn significant(s: Stat) -> Option<bool> {
    if s.se.is_finite() && s.mean.is_finite() {
        Some(s.mean.abs() > 2.0 * s.se)
    } else if s.mean == 0.0 && s.se == 0.0 {
        Some(false)
    } else {
        None
    }
}

/// Of the errors at the [`SMALL_STRAINS`], the one with the largest |mean| (the others are
/// NaN-free smaller ones); [`Stat::NONE`] when none is known.
pub fn largest(errors: &[Stat]) -> Stat {
    errors
        .iter()
        .copied()
        .filter(|s| s.mean.is_finite())
        .max_by(|a, b| a.mean.abs().total_cmp(&b.mean.abs()))
        .unwrap_or(Stat::NONE)
}

/// The indices of the points (cost, error) on the Pareto front: no other point is at most as
/// costly and at most as wrong, and strictly better in one. Points with a non-finite
/// coordinate are never on it. In order of increasing cost.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let a = points[i];
            ok(&a) && !points.iter().any(|b| ok(b) && b.0 <= a.0 && b.1 <= a.1 && (b.0 < a.0 || b.1 < a.1))
        })
        .collect();
    front.sort_by(|&i, &j| points[i].0.total_cmp(&points[j].0).then(points[i].1.total_cmp(&points[j].1)));
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_standard_error() {
        // (values, mean, standard error s/√n)
        let cases: [(&[f64], f64, f64); 5] = [
            (&[1.0, 3.0], 2.0, 1.0),                                              // s = √2, /√2
            (&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0], 5.0, 0.7559289460184544), // s = √(32/7)
            (&[0.5], 0.5, f64::NAN),                                              // one value: no spread
            (&[1.0, f64::NAN, 3.0], 2.0, 1.0),                                    // a failed replica is left out
            (&[], f64::NAN, f64::NAN),
        ];
        for (xs, m, se) in cases {
            let s = stat(xs);
            let same = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || (a - b).abs() < 1e-15;
            assert!(same(s.mean, m) && same(s.se, se), "{xs:?}: {s:?}");
        }
    }

    #[test]
    fn pairing_removes_what_the_replicas_share() {
        // a knob that shifts every replica by 0.01 on top of a sample scatter of ±0.1: paired,
        // the shift is exact with no spread; unpaired it drowns in the scatter
        let reference = [0.6, 0.8, 0.7, 0.5];
        let shifted = reference.map(|x| x + 0.01);
        let p = paired(&shifted, &reference);
        assert!((p.mean - 0.01).abs() < 1e-12 && p.se < 1e-12 && p.n == 4);
        assert_eq!(significant(p), Some(true));
        let u = unpaired(&shifted, &reference);
        assert!((u.mean - 0.01).abs() < 1e-12);
        assert!(u.se > 0.07 && significant(u) == Some(false), "{u:?}");
        // replicas that failed in either are left out of the pairs
        let q = paired(&[1.0, f64::NAN, 3.0], &[0.0, 1.0, f64::NAN]);
        assert_eq!((q.mean, q.n), (1.0, 1));
        assert_eq!(significant(q), None, "one pair: no standard error");
    }

    #[test]
    fn significance_is_twice_the_standard_error() {
        // (mean, se, significant)
        let cases = [
            (0.03, 0.01, Some(true)),
            (0.02, 0.01, Some(false)), // exactly 2 SE: not beyond it
            (-0.05, 0.02, Some(true)),
            (0.0, 0.0, Some(false)),
            (0.1, f64::NAN, None),
        ];
        for (mean, se, want) in cases {
            assert_eq!(significant(Stat { mean, se, n: 4 }), want, "{mean} ± {se}");
        }
    }

    #[test]
    fn the_largest_error_of_the_small_strains() {
        let s = |mean| Stat { mean, se: 0.01, n: 4 };
        assert_eq!(largest(&[s(0.01), s(-0.05), s(0.03)]).mean, -0.05);
        assert_eq!(largest(&[Stat::NONE, s(0.02), Stat::NONE]).mean, 0.02);
        assert!(largest(&[Stat::NONE; 3]).mean.is_nan());
    }

    #[test]
    fn pareto_front_keeps_the_undominated() {
        // (cost, error)
        let pts = [(1.0, 0.5), (2.0, 0.2), (3.0, 0.3), (0.5, 0.9), (2.0, 0.2), (4.0, 0.05), (1.0, f64::NAN)];
        // (3, 0.3) is beaten by (2, 0.2); the two equal points both stay (neither is strictly
        // better); NaN is never on the front
        assert_eq!(pareto_front(&pts), vec![3, 0, 1, 4, 5]);
        assert!(pareto_front(&[]).is_empty());
    }

    #[test]
    fn curve_measures_interpolate_and_average_the_window() {
        // q/p = 10·ε_a up to 0.02, then 0.2 flat to 0.1; ε_v = −ε_a/2
        let pts: Vec<(f64, f64, f64)> = (0..=100)
            .map(|k| {
                let e = 0.001 * k as f64;
                (e, if e < 0.02 { 10.0 * e } else { 0.2 }, -0.5 * e)
            })
            .collect();
        let m = CurveMeasures::of(&pts);
        for (k, e) in SMALL_STRAINS.iter().enumerate() {
            assert!((m.qp_at[k] - 10.0 * e.min(0.02)).abs() < 1e-12, "{k}: {}", m.qp_at[k]);
        }
        assert!((m.qp_window - 0.2).abs() < 1e-12);
        assert!((m.ev_end + 0.05).abs() < 1e-12);
        // extension: the same curve mirrored in ε_a; a curve short of 0.02 has no value there
        let ext: Vec<(f64, f64, f64)> = pts.iter().take(16).map(|&(e, q, v)| (-e, q, v)).collect();
        let m = CurveMeasures::of(&ext);
        assert!((m.qp_at[0] - 0.05).abs() < 1e-12 && (m.qp_at[1] - 0.1).abs() < 1e-12 && m.qp_at[2].is_nan());
        let none = CurveMeasures::of(&[]);
        assert!(none.qp_at.iter().all(|x| x.is_nan()) && none.qp_window.is_nan() && none.ev_end.is_nan());
    }
}
