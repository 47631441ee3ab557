//! The order of a packing's spheres in memory: along a Z-order (Morton) curve through the
//! cell, so that spheres close in space are close in the particle arrays.
//!
//! The kernel's results do not depend on memory layout in any other way than through the order
//! of its sums (the order is part of the input, so a run stays bit-identical to itself), but its
//! speed does: the neighbour search and the force pass read the positions and velocities of each
//! sphere's partners, and when the order is random (as a packing placed at random is) those reads
//! miss the caches once the arrays outgrow them. A Z-order curve keeps the partners of most
//! spheres within a few hundred slots at any N, which is what keeps the cost per particle-step
//! independent of N (LAMMPS sorts its atoms for the same reason, `atom_modify sort`).

use dimdem_core::Particle;

/// The order of a generated packing's spheres in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Order {
    /// as drawn: largest first, each size at random places (random in space)
    Drawn,
    /// along the Z-order curve ([`sort_spatially`])
    #[default]
    Spatial,
}

impl Order {
    /// The name used on the command line and in scenes: `drawn` or `spatial`.
    pub fn name(self) -> &'static str {
        match self {
            Order::Drawn => "drawn",
            Order::Spatial => "spatial",
        }
    }

    /// Parses [`Self::name`].
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "drawn" => Some(Order::Drawn),
            "spatial" => Some(Order::Spatial),
            _ => None,
        }
    }
}

/// Bits per axis of the curve's key: 2¹⁰ = 1024 boxes along each side of the cell.
const BITS: u32 = 10;

/// Spreads the low [`BITS`] bits of `x` to every third bit (bit k goes to bit 3k).
fn spread(x: u32) -> u64 {
    (0..BITS).fold(0u64, |out, k| out | (((u64::from(x) >> k) & 1) << (3 * k)))
}

/// The Z-order key of fractional coordinates `s` ∈ [0, 1)³ (values outside are wrapped).
pub fn morton_key(s: [f64; 3]) -> u64 {
    let boxes = f64::from(1u32 << BITS);
    let c = s.map(|x| {
        let w = x.rem_euclid(1.0);
        // `as` saturates; rem_euclid may round up to exactly 1.0
        ((w * boxes) as u32).min((1 << BITS) - 1)
    });
    spread(c[0]) | (spread(c[1]) << 1) | (spread(c[2]) << 2)
}

/// Reorders `parts` along the Z-order curve of a box cell of sides `side` (ties keep their
/// order: the result depends on the spheres only, never on the sort's internals).
pub fn sort_spatially(parts: &mut [Particle], side: [f64; 3]) {
    parts.sort_by_cached_key(|q| morton_key([0, 1, 2].map(|k| q.position[k] / side[k])));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_interleaves_the_axes_bit_by_bit() {
        let step = 1.0 / f64::from(1u32 << BITS);
        // (case, fractional coordinates, key)
        let cases: [(&str, [f64; 3], u64); 6] = [
            ("origin", [0.0, 0.0, 0.0], 0),
            ("first box on x", [step, 0.0, 0.0], 0b001),
            ("first box on y", [0.0, step, 0.0], 0b010),
            ("first box on z", [0.0, 0.0, step], 0b100),
            ("second box on x", [2.0 * step, 0.0, 0.0], 0b001_000),
            ("last box on every axis", [1.0 - step / 2.0; 3], (1u64 << (3 * BITS)) - 1),
        ];
        for (case, s, key) in cases {
            assert_eq!(morton_key(s), key, "{case}");
        }
        assert_eq!(morton_key([1.0 + step, -1.0, 2.0]), morton_key([step, 0.0, 0.0]), "wrapped");
    }

    #[test]
    fn sorting_keeps_the_spheres_and_brings_neighbours_together() {
        let mut rng = crate::packing::SplitMix64(7);
        let side = [10.0, 10.0, 10.0];
        let mut parts: Vec<Particle> = (0..4096)
            .map(|k| Particle {
                position: [rng.range(0.0, 10.0), rng.range(0.0, 10.0), rng.range(0.0, 10.0)],
                radius: 0.1 + 1e-6 * k as f64,
                ..Default::default()
            })
            .collect();
        let mut before: Vec<u64> = parts.iter().map(|q| q.radius.to_bits()).collect();
        // mean index distance between spheres closer than 0.5: random order gives ≈ N/3
        let index_gap = |p: &[Particle]| {
            let (mut sum, mut count) = (0.0, 0.0);
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    let d2: f64 = (0..3).map(|k| (p[i].position[k] - p[j].position[k]).powi(2)).sum();
                    if d2 < 0.25 {
                        sum += (j - i) as f64;
                        count += 1.0;
                    }
                }
            }
            sum / count
        };
        let random = index_gap(&parts);
        sort_spatially(&mut parts, side);
        let sorted = index_gap(&parts);
        let mut after: Vec<u64> = parts.iter().map(|q| q.radius.to_bits()).collect();
        before.sort_unstable();
        after.sort_unstable();
        assert_eq!(before, after, "the same spheres");
        assert!(random > 4096.0 / 4.0, "random order: {random}");
        assert!(sorted < random / 4.0, "sorted {sorted} against random {random}");
    }
}
