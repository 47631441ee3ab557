//! Sieve curves: a gradation given as sieve sizes and percent passing by mass, interpolated
//! log-linearly (percent passing linear in log d between sieves, as laboratory curves are
//! drawn), sampled as spheres; and the characteristic sizes of a set of spheres (D10, D30,
//! D50, D60, Cu = D60/D10, Cc = D30²/(D10·D60)).
//!
//! Between two sieves a < b the mass is spread uniformly in ln d, so the number of spheres per
//! ln d goes as d⁻³ (a sphere's mass ∝ d³). An interval k of mass fraction M_k holds the number
//! fraction w_k/Σw, w_k = M_k·(a⁻³ − b⁻³)/(3·ln(b/a)), and within it the cumulative number
//! fraction is (a⁻³ − d⁻³)/(a⁻³ − b⁻³): a sphere is drawn by choosing an interval by w_k and
//! inverting that, d = (a⁻³ − u·(a⁻³ − b⁻³))^(−1/3).

use crate::packing::SplitMix64;

/// A sieve curve: sizes (diameters, increasing) and percent passing by mass (non-decreasing,
/// from 0 at the first size to 100 at the last).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Gradation {
    /// sieve sizes (diameters, in the units of whoever holds the curve)
    pub sizes: Vec<f64>,
    /// percent passing by mass at each size
    pub passing: Vec<f64>,
}

/// The fewest spheres expected coarser than D90 for the coarse end to count as represented.
pub const COARSE_END_SPHERES: f64 = 10.0;

impl Gradation {
    /// Checks a curve; `Err((key, message))` names the key at fault ("sizes" or "passing").
    pub fn new(sizes: &[f64], passing: &[f64]) -> Result<Self, (&'static str, String)> {
        if sizes.len() < 2 || sizes.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(("sizes", "must list at least two finite sieve sizes > 0".into()));
        }
        if sizes.windows(2).any(|w| w[1] <= w[0]) {
            return Err(("sizes", "must be strictly increasing".into()));
        }
        if passing.len() != sizes.len() {
            return Err((
                "passing",
                format!("must give one percentage per size ({} sizes, {} values)", sizes.len(), passing.len()),
            ));
        }
        if passing.iter().any(|p| !(p.is_finite() && (0.0..=100.0).contains(p)))
            || passing.windows(2).any(|w| w[1] < w[0])
        {
            return Err(("passing", "must be percentages in [0, 100], non-decreasing".into()));
        }
        if passing[0] != 0.0 || passing[passing.len() - 1] != 100.0 {
            return Err((
                "passing",
                "must start at 0 (the first size is the smallest grain: Δt_c needs R_min) and end at 100".into(),
            ));
        }
        Ok(Self { sizes: sizes.to_vec(), passing: passing.to_vec() })
    }

    /// The smallest size a sphere can have: the last sieve still passing 0 %.
    pub fn d_min(&self) -> f64 {
        let k = self.passing.iter().rposition(|&p| p == 0.0).unwrap_or(0);
        self.sizes[k]
    }

    /// The largest size a sphere can have: the first sieve passing 100 %.
    pub fn d_max(&self) -> f64 {
        let k = self.passing.iter().position(|&p| p == 100.0).unwrap_or(self.sizes.len() - 1);
        self.sizes[k]
    }

    /// Every size times `s`.
    pub fn scaled(&self, s: f64) -> Self {
        Self { sizes: self.sizes.iter().map(|d| d * s).collect(), passing: self.passing.clone() }
    }

    /// Percent passing at size `d`, log-linear between the sieves.
    pub fn passing_at(&self, d: f64) -> f64 {
        let (s, p) = (&self.sizes, &self.passing);
        if d <= s[0] {
            return p[0];
        }
        for k in 0..s.len() - 1 {
            if d <= s[k + 1] {
                let t = (d / s[k]).ln() / (s[k + 1] / s[k]).ln();
                return p[k] + t * (p[k + 1] - p[k]);
            }
        }
        100.0
    }

    /// The size at which the curve passes `percent` (log-linear inverse).
    pub fn size_at(&self, percent: f64) -> f64 {
        let (s, p) = (&self.sizes, &self.passing);
        for k in 0..s.len() - 1 {
            if p[k + 1] >= percent && p[k + 1] > p[k] {
                let t = ((percent - p[k]) / (p[k + 1] - p[k])).clamp(0.0, 1.0);
                return s[k] * (s[k + 1] / s[k]).powf(t);
            }
        }
        self.d_max()
    }

    /// Number weight of the spheres of interval k between sizes `lo` ≤ c ≤ `hi` within it:
    /// M_k/ln(b/a) · (lo⁻³ − hi⁻³)/3 (unnormalised).
    fn number_between(&self, k: usize, lo: f64, hi: f64) -> f64 {
        let (a, b) = (self.sizes[k], self.sizes[k + 1]);
        let m = (self.passing[k + 1] - self.passing[k]) / 100.0;
        m / (b / a).ln() * (lo.powi(-3) - hi.powi(-3)) / 3.0
    }

    fn weights(&self) -> Vec<f64> {
        (0..self.sizes.len() - 1).map(|k| self.number_between(k, self.sizes[k], self.sizes[k + 1])).collect()
    }

    /// The number fraction of spheres coarser than `d`.
    pub fn number_fraction_above(&self, d: f64) -> f64 {
        let w = self.weights();
        let total: f64 = w.iter().sum();
        let mut above = 0.0;
        for k in 0..w.len() {
            let (a, b) = (self.sizes[k], self.sizes[k + 1]);
            if d <= a {
                above += w[k];
            } else if d < b {
                above += self.number_between(k, d, b);
            }
        }
        above / total
    }

    /// A sphere diameter drawn from the curve (two uniform draws).
    pub fn draw(&self, rng: &mut SplitMix64) -> f64 {
        let w = self.weights();
        let total: f64 = w.iter().sum();
        let mut u = rng.uniform() * total;
        let mut k = w.len() - 1;
        for (i, wi) in w.iter().enumerate() {
            if u < *wi {
                k = i;
                break;
            }
            u -= wi;
        }
        // an interval without mass is never chosen: the last with mass takes the round-off
        while w[k] == 0.0 && k > 0 {
            k -= 1;
        }
        let (a, b) = (self.sizes[k], self.sizes[k + 1]);
        let (ia, ib) = (a.powi(-3), b.powi(-3));
        let d = (ia - rng.uniform() * (ia - ib)).powf(-1.0 / 3.0);
        d.clamp(a, b)
    }

    /// When `count` spheres leave the coarse end under-represented: fewer than
    /// [`COARSE_END_SPHERES`] expected coarser than D90 (the coarsest tenth of the mass), the
    /// expected number and the count that would give that many.
    pub fn coarse_end_shortfall(&self, count: usize) -> Option<(f64, f64, usize)> {
        let d90 = self.size_at(90.0);
        let f = self.number_fraction_above(d90);
        let expected = count as f64 * f;
        (expected < COARSE_END_SPHERES).then(|| (d90, expected, (COARSE_END_SPHERES / f).ceil() as usize))
    }
}

/// The characteristic sizes of a set of spheres by mass: D_x is the smallest diameter of the
/// set at which the mass of the spheres no larger reaches x % of the whole.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Characteristic {
    /// D10
    pub d10: f64,
    /// D30
    pub d30: f64,
    /// D50
    pub d50: f64,
    /// D60
    pub d60: f64,
    /// coefficient of uniformity Cu = D60/D10
    pub cu: f64,
    /// coefficient of curvature Cc = D30²/(D10·D60)
    pub cc: f64,
}

impl Characteristic {
    /// Of spheres of these diameters (`None` when empty).
    pub fn of(diameters: &[f64]) -> Option<Self> {
        let mut d: Vec<f64> = diameters.iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
        if d.is_empty() {
            return None;
        }
        d.sort_by(f64::total_cmp);
        let mass: Vec<f64> = d.iter().map(|x| x * x * x).collect();
        let total: f64 = mass.iter().sum();
        let at = |x: f64| {
            let mut acc = 0.0;
            for (di, mi) in d.iter().zip(&mass) {
                acc += mi;
                if acc >= x / 100.0 * total {
                    return *di;
                }
            }
            d[d.len() - 1]
        };
        let (d10, d30, d50, d60) = (at(10.0), at(30.0), at(50.0), at(60.0));
        Some(Self { d10, d30, d50, d60, cu: d60 / d10, cc: d30 * d30 / (d10 * d60) })
    }

    /// One line, four significant digits: `D10=… D30=… D50=… D60=… Cu=… Cc=…`.
    pub fn line(&self) -> String {
        format!(
            "D10={} D30={} D50={} D60={} Cu={} Cc={}",
            sig4(self.d10),
            sig4(self.d30),
            sig4(self.d50),
            sig4(self.d60),
            sig4(self.cu),
            sig4(self.cc)
        )
    }
}

/// `x` to four significant digits.
pub fn sig4(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    if digits > 8 {
        format!("{x:.3e}")
    } else {
        format!("{x:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A well-graded curve over a size ratio of 20, a gap-graded one (nothing between 0.5 and
    /// 2) and a narrow one.
    fn curves() -> Vec<Gradation> {
        vec![
            Gradation::new(&[0.1, 0.2, 0.5, 1.0, 2.0], &[0.0, 10.0, 40.0, 75.0, 100.0]).unwrap(),
            Gradation::new(&[0.25, 0.5, 2.0, 4.0], &[0.0, 30.0, 30.0, 100.0]).unwrap(),
            Gradation::new(&[1.0, 1.2, 1.5], &[0.0, 50.0, 100.0]).unwrap(),
        ]
    }

    #[test]
    fn bad_curves_are_refused_naming_the_key() {
        let table: [(&[f64], &[f64], &str, &str); 7] = [
            (&[1.0], &[100.0], "sizes", "at least two"),
            (&[1.0, -2.0], &[0.0, 100.0], "sizes", "finite sieve sizes > 0"),
            (&[2.0, 1.0], &[0.0, 100.0], "sizes", "strictly increasing"),
            (&[1.0, 2.0], &[0.0], "passing", "one percentage per size"),
            (&[1.0, 2.0, 3.0], &[0.0, 60.0, 50.0], "passing", "non-decreasing"),
            (&[1.0, 2.0], &[5.0, 100.0], "passing", "must start at 0"),
            (&[1.0, 2.0], &[0.0, 90.0], "passing", "end at 100"),
        ];
        for (sizes, passing, key, fragment) in table {
            let (k, msg) = Gradation::new(sizes, passing).unwrap_err();
            assert_eq!(k, key, "{sizes:?} {passing:?}");
            assert!(msg.contains(fragment), "{msg}");
        }
    }

    #[test]
    fn the_curve_is_log_linear_between_sieves_and_inverts() {
        let g = &curves()[0];
        // halfway in log between 0.2 and 0.5: halfway between 10 and 40
        assert!((g.passing_at((0.2f64 * 0.5).sqrt()) - 25.0).abs() < 1e-12);
        for p in [5.0, 10.0, 33.0, 60.0, 90.0, 99.0] {
            assert!((g.passing_at(g.size_at(p)) - p).abs() < 1e-9, "{p}");
        }
        assert_eq!((g.d_min(), g.d_max()), (0.1, 2.0));
        // a flat stretch: nothing is drawn in it, D30 is its lower end
        let gap = &curves()[1];
        assert_eq!(gap.size_at(30.0), 0.5);
    }

    /// The mass passing each sieve in a large sample equals the curve within 4 standard
    /// errors of the ratio estimator P̂ = Σ m_i·1[d_i ≤ s]/Σ m_i (var ≈ Σ m_i²(1[d_i ≤ s] − P̂)²
    /// /(Σ m_i)²), and D_x of the sample lies where the curve passes x within the same error.
    #[test]
    fn a_large_sample_reproduces_the_sieve_curve_within_its_sampling_error() {
        for g in curves() {
            let mut rng = SplitMix64(11);
            let d: Vec<f64> = (0..200_000).map(|_| g.draw(&mut rng)).collect();
            assert!(d.iter().all(|&x| x >= g.d_min() && x <= g.d_max()));
            for (&s, &want) in g.sizes.iter().zip(&g.passing) {
                let (ps, se) = passing_and_se(&d, s);
                assert!((ps - want).abs() <= 4.0 * se + 1e-9, "{g:?} at {s}: {ps} vs {want} (SE {se})");
            }
            let c = Characteristic::of(&d).unwrap();
            for (x, dx) in [(10.0, c.d10), (30.0, c.d30), (50.0, c.d50), (60.0, c.d60)] {
                // the curve at the sample's D_x passes x, within the sampling error there
                let (_, se) = passing_and_se(&d, dx);
                let p = g.passing_at(dx);
                assert!((p - x).abs() <= 4.0 * se + 1e-9, "{g:?}: D{x} = {dx} passes {p} (SE {se})");
            }
        }
    }

    /// Percent of the mass of spheres `d` no larger than `s`, and its standard error as a
    /// ratio estimator: P̂ = Σ m_i·1[d_i ≤ s]/Σ m_i, var ≈ Σ m_i²·(1[d_i ≤ s] − P̂)²/(Σ m_i)².
    fn passing_and_se(d: &[f64], s: f64) -> (f64, f64) {
        let m: Vec<f64> = d.iter().map(|x| x * x * x).collect();
        let total: f64 = m.iter().sum();
        let p = d.iter().zip(&m).filter(|(di, _)| **di <= s).map(|(_, mi)| mi).sum::<f64>() / total;
        let var: f64 = d
            .iter()
            .zip(&m)
            .map(|(di, mi)| {
                let e = f64::from(u8::from(*di <= s)) - p;
                mi * mi * e * e
            })
            .sum::<f64>()
            / (total * total);
        (100.0 * p, 100.0 * var.sqrt())
    }

    #[test]
    fn characteristic_sizes_of_a_known_set() {
        // masses 1, 8, 27, 64 (d = 1..4): cumulative 1, 9, 36, 100 %
        let c = Characteristic::of(&[4.0, 2.0, 1.0, 3.0]).unwrap();
        assert_eq!((c.d10, c.d30, c.d50, c.d60), (3.0, 3.0, 4.0, 4.0));
        assert_eq!((c.cu, c.cc), (4.0 / 3.0, 0.75));
        assert!(Characteristic::of(&[]).is_none());
    }

    #[test]
    fn the_coarse_end_warning_names_the_count_that_represents_it() {
        let g = &curves()[0];
        let (_, expected, need) = g.coarse_end_shortfall(1000).unwrap();
        assert!(expected < COARSE_END_SPHERES);
        // at the count it names, the coarse end is represented
        assert!(g.coarse_end_shortfall(need).is_none());
        assert!(g.coarse_end_shortfall(need - 1).is_some());
        // a narrow curve is represented by a few hundred spheres
        assert!(curves()[2].coarse_end_shortfall(500).is_none());
    }
}
