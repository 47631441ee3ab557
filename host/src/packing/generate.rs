//! Random loose packings: random sequential addition (largest spheres first) of
//! non-overlapping spheres in a cubic periodic cell sized for a target solid fraction.

use dimdem_core::Particle;

use super::Distribution;
use super::Packing;

/// SplitMix64 (Steele, Lea & Flood 2014): a small deterministic generator; the same seed gives
/// the same packing on every machine.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Standard normal deviate (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn draw(d: &Distribution, rng: &mut SplitMix64) -> f64 {
    match d {
        Distribution::Uniform { min, max } => rng.range(*min, *max),
        Distribution::Discrete { radii, fractions } => {
            let u = rng.uniform();
            let mut acc = 0.0;
            for (r, f) in radii.iter().zip(fractions) {
                acc += f;
                if u < acc {
                    return *r;
                }
            }
            radii[radii.len() - 1]
        }
        Distribution::Gradation(g) => g.draw(rng) / 2.0,
        Distribution::Lognormal { median, log_sigma, min, max } => loop {
            let r = median * (log_sigma * rng.normal()).exp();
            if r >= *min && r <= *max {
                return r;
            }
        },
    }
}

/// The solid fraction a sample is taken to reach at its densest (random close packing of
/// spheres is ≈ 0.64): its cell must still hold the minimum image there.
pub const DENSEST_SOLID_FRACTION: f64 = 0.65;

/// The radii (L0) a packing may be generated with: their volumes, and the sums over a sample's
/// spheres, are normal f64 numbers far from underflow and overflow.
pub const RADIUS_RANGE: [f64; 2] = [1e-30, 1e30];

/// Why spheres could not be placed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    /// Too few spheres for a periodic cell: compressed to [`DENSEST_SOLID_FRACTION`] their cell
    /// would be narrower than the kernel's minimum-image limit.
    #[error("= {count}: too few spheres for a periodic cell: compressed to a solid fraction of {DENSEST_SOLID_FRACTION} their cell is {dense_side:.3} wide, below the minimum-image limit 2·(2·R_max + skin) = {limit:.3}; at least {need} spheres of these radii are needed")]
    TooFew {
        /// spheres asked for
        count: usize,
        /// the side of their cell at the densest solid fraction (L0)
        dense_side: f64,
        /// the minimum-image limit 2·(2·R_max + skin) (L0)
        limit: f64,
        /// spheres of these radii that would do
        need: f64,
    },
    /// Radii whose volumes f64 cannot hold (they underflow to zero or overflow), or that are
    /// not positive numbers: no cell can be sized for them.
    #[error("= {count}: spheres of radii {r_min:e} to {r_max:e} (L0) have volumes that f64 cannot hold; radii from {:e} to {:e} L0 are allowed", RADIUS_RANGE[0], RADIUS_RANGE[1])]
    Unrepresentable {
        /// spheres asked for
        count: usize,
        /// the smallest radius drawn (L0)
        r_min: f64,
        /// the largest radius drawn (L0)
        r_max: f64,
    },
    /// A sphere found no free place in a million draws.
    #[error("could not place sphere {sphere} of {count} without overlap at solid fraction {phi}")]
    NoRoom {
        /// the sphere (from 1, largest first)
        sphere: usize,
        /// spheres asked for
        count: usize,
        /// the solid fraction asked for
        phi: f64,
    },
}

/// `count` spheres drawn from `dist`, placed without overlap in a cubic periodic cell of solid
/// fraction `phi` (≤ 0.35, well below the RSA jamming limit ≈ 0.38), with seed `seed`.
///
/// Refused, before any placement, when the spheres are too few for a periodic cell: compressed
/// to [`DENSEST_SOLID_FRACTION`] their cell must stay at least 2·(2·R_max + `skin`) wide (the
/// kernel's minimum-image limit); the message says how many spheres of these radii would do.
pub fn generate(count: usize, dist: &Distribution, phi: f64, seed: u64, skin: f64) -> Result<Packing, GenerateError> {
    let (r_min, r_max) = (dist.r_min(), dist.r_max());
    if !(r_min >= RADIUS_RANGE[0] && r_max <= RADIUS_RANGE[1]) {
        return Err(GenerateError::Unrepresentable { count, r_min, r_max });
    }
    let mut rng = SplitMix64(seed);
    let radii: Vec<f64> = (0..count).map(|_| draw(dist, &mut rng)).collect();
    place(radii, phi, &mut rng, skin)
}

/// [`generate`] for given radii (any order: they are placed largest first), drawing the
/// positions from `rng`.
pub fn place(mut radii: Vec<f64>, phi: f64, rng: &mut SplitMix64, skin: f64) -> Result<Packing, GenerateError> {
    let count = radii.len();
    radii.sort_by(|a, b| b.total_cmp(a));
    let vol: f64 = radii.iter().map(|&r| dimdem_core::sphere_mass(r)).sum();
    let side = (vol / phi).cbrt();
    let r_max = radii.first().copied().unwrap_or(0.0);
    let r_min = radii.last().copied().unwrap_or(0.0);
    // (negated, so that a NaN radius is refused too)
    if !(r_min >= RADIUS_RANGE[0] && r_max <= RADIUS_RANGE[1]) {
        return Err(GenerateError::Unrepresentable { count, r_min, r_max });
    }
    let limit = 2.0 * (2.0 * r_max + skin);
    let dense_side = (vol / DENSEST_SOLID_FRACTION).cbrt();
    if dense_side < limit || dense_side.is_nan() {
        let mean = vol / count.max(1) as f64;
        let need = (limit.powi(3) * DENSEST_SOLID_FRACTION / mean).ceil();
        return Err(GenerateError::TooFew { count, dense_side, limit, need });
    }
    // largest first, so every placed sphere is of the new one's size class or above
    let mut bins = super::bins::SizeBins::new([side; 3], count);
    let mut placed: Vec<Particle> = Vec::with_capacity(count);
    for &r in &radii {
        let class = super::bins::size_class(r);
        let mut ok = false;
        for _ in 0..1_000_000 {
            let x = [rng.range(0.0, side), rng.range(0.0, side), rng.range(0.0, side)];
            let s = x.map(|c| c / side);
            let mut free = true;
            bins.near(s, class, |j| {
                let q: &Particle = &placed[j];
                let mut d2 = 0.0;
                for k in 0..3 {
                    let mut d = x[k] - q.position[k];
                    d -= side * (d / side).round();
                    d2 += d * d;
                }
                let sum = r + q.radius;
                free &= d2 >= sum * sum;
            });
            if free {
                bins.insert(placed.len(), s, r);
                placed.push(Particle { position: x, radius: r, ..Default::default() });
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(GenerateError::NoRoom { sphere: placed.len() + 1, count, phi });
        }
    }
    Ok(Packing { cell: Some([side; 3]), matrix: None, particles: placed })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_packing_has_no_overlap_and_the_requested_fraction() {
        for dist in [
            Distribution::Uniform { min: 0.5, max: 0.75 },
            Distribution::Discrete { radii: vec![0.5, 0.65], fractions: vec![0.5, 0.5] },
            Distribution::Lognormal { median: 0.6, log_sigma: 0.15, min: 0.5, max: 1.0 },
        ] {
            let p = generate(500, &dist, 0.3, 3, 0.1).unwrap();
            let cell = p.cell.unwrap();
            let v: f64 = p.particles.iter().map(|q| dimdem_core::sphere_mass(q.radius)).sum();
            assert!((v / (cell[0] * cell[1] * cell[2]) - 0.3).abs() < 1e-12);
            assert_eq!(p.max_overlap_ratio().unwrap().0, 0.0);
            assert!(p.r_min() >= dist.r_min() && p.r_max() <= dist.r_max());
        }
        // same seed, same packing
        let d = Distribution::Uniform { min: 0.5, max: 0.75 };
        assert_eq!(generate(50, &d, 0.3, 9, 0.1).unwrap(), generate(50, &d, 0.3, 9, 0.1).unwrap());
    }

    #[test]
    fn too_few_spheres_are_refused_with_how_many_would_do() {
        let d = Distribution::Uniform { min: 0.5, max: 0.75 };
        let e = generate(10, &d, 0.3, 1, 0.1).unwrap_err();
        let GenerateError::TooFew { count, limit, need, .. } = e else { panic!("{e:?}") };
        assert_eq!(count, 10);
        assert!(limit > 0.0 && need > 10.0, "{limit} {need}");
        assert!(e.to_string().starts_with("= 10: too few spheres for a periodic cell"), "{e}");
        // a sample whose spheres cannot all be placed at the fraction asked for
        // (12 spheres: just enough for the cell at the densest fraction without a skin)
        let e = place(vec![0.5; 12], 0.9, &mut SplitMix64(1), 0.0).unwrap_err();
        assert!(matches!(e, GenerateError::NoRoom { count: 12, .. }), "{e:?}");
    }

    #[test]
    fn radii_whose_volumes_f64_cannot_hold_are_refused_by_name_without_nan() {
        let sieve = Distribution::Gradation(super::super::Gradation::new(&[1e-300, 2e-300], &[0.0, 100.0]).unwrap());
        for d in [
            Distribution::Uniform { min: 1e-300, max: 2e-300 },
            sieve,
            Distribution::Uniform { min: 1e200, max: 2e200 },
        ] {
            let e = generate(1000, &d, 0.3, 1, 0.1).unwrap_err();
            assert!(matches!(e, GenerateError::Unrepresentable { count: 1000, .. }), "{d:?}: {e:?}");
            let m = e.to_string();
            assert!(!m.contains("NaN") && !m.contains("inf") && m.contains("radii from 1e-30 to 1e30 L0"), "{m}");
        }
        let e = place(vec![0.5, f64::NAN, 0.5], 0.3, &mut SplitMix64(1), 0.1).unwrap_err();
        assert!(matches!(e, GenerateError::Unrepresentable { .. }), "{e:?}");
    }
}
