//! Shared helpers of the integration tests: a deterministic random generator and a random
//! loose packing generator (random sequential addition in a periodic cell).

use dimdem_core::Particle;

/// SplitMix64: a small, fast, well-mixed deterministic generator (Steele et al. 2014).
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
}

/// A loose random packing: `n` spheres with radii uniform in [r_min, r_max], placed without
/// overlap by random sequential addition in a cubic periodic cell sized for solid fraction
/// `phi`. Returns the cell side and the particles (at rest). `phi` must be well below the
/// RSA jamming limit (≈ 0.38): 0.3 or less.
pub fn loose_packing(n: usize, r_min: f64, r_max: f64, phi: f64, seed: u64) -> (f64, Vec<Particle>) {
    let mut rng = SplitMix64(seed);
    let radii: Vec<f64> = (0..n).map(|_| rng.range(r_min, r_max)).collect();
    let vol: f64 = radii.iter().map(|&r| dimdem_core::sphere_mass(r)).sum();
    let side = (vol / phi).cbrt();
    let mut placed: Vec<Particle> = Vec::with_capacity(n);
    // place large first (easier), keep the draw order deterministic
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| radii[b].total_cmp(&radii[a]).then(a.cmp(&b)));
    for &k in &order {
        let r = radii[k];
        'attempt: for _ in 0..100_000 {
            let x = [rng.range(0.0, side), rng.range(0.0, side), rng.range(0.0, side)];
            for q in &placed {
                let mut d2 = 0.0;
                for (xa, qa) in x.iter().zip(q.position.iter()) {
                    let mut d = xa - qa;
                    d -= side * (d / side).round();
                    d2 += d * d;
                }
                let s = r + q.radius;
                if d2 < s * s {
                    continue 'attempt;
                }
            }
            placed.push(Particle { position: x, radius: r, ..Default::default() });
            break;
        }
    }
    assert_eq!(placed.len(), n, "could not place all spheres at phi = {phi}");
    (side, placed)
}
