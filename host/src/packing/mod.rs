//! Packings: generated (random loose placement in a periodic cell) or read from files
//! (dimdem CSV, Yade text export).

mod bins;
mod csv;
mod distribution;
mod generate;
mod gradation;
mod order;
mod yade;

pub use csv::{read_csv, write_csv};
pub use distribution::{Distribution, DistributionError, DistributionKeys};
pub use generate::{generate, place, GenerateError, SplitMix64, DENSEST_SOLID_FRACTION, RADIUS_RANGE};
pub use gradation::{Characteristic, Gradation, COARSE_END_SPHERES};
pub use order::{morton_key, sort_spatially, Order};
pub use yade::{read_yade, write_yade};

use dimdem_core::Particle;

/// Spheres with the periodic cell they live in (lengths in the file's units).
#[derive(Debug, Clone, PartialEq)]
pub struct Packing {
    /// cell sides, when known
    pub cell: Option<[f64; 3]>,
    /// the cell matrix h (rows; columns the cell vectors) of a cell that is not a box, when
    /// known (`cell` is then its diagonal)
    pub matrix: Option<dimdem_core::Mat3>,
    /// the spheres
    pub particles: Vec<Particle>,
}

impl Packing {
    /// Smallest radius.
    pub fn r_min(&self) -> f64 {
        self.particles.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min)
    }
    /// Largest radius.
    pub fn r_max(&self) -> f64 {
        self.particles.iter().map(|p| p.radius).fold(0.0, f64::max)
    }
    /// Every length (and velocity) times `s`.
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            cell: self.cell.map(|c| c.map(|x| x * s)),
            matrix: self.matrix.map(|m| m.map(|r| r.map(|x| x * s))),
            particles: self
                .particles
                .iter()
                .map(|p| Particle {
                    position: p.position.map(|x| x * s),
                    radius: p.radius * s,
                    velocity: p.velocity,
                    spin: p.spin,
                })
                .collect(),
        }
    }
    /// Reads a packing: `.csv` as dimdem CSV, anything else as Yade text.
    pub fn read(path: &std::path::Path) -> Result<Self, crate::error::InputError> {
        let text = crate::error::read_input(path)?;
        let name = path.display().to_string();
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
            read_csv(&text, &name)
        } else {
            read_yade(&text, &name)
        }
    }

    /// The largest overlap δ/min(R_i, R_j) between any two spheres (minimum image), with a
    /// cell list: O(N). `None` without a cell.
    pub fn max_overlap_ratio(&self) -> Option<(f64, usize, usize)> {
        use dimdem_core::mat3;
        let h = match (self.matrix, self.cell) {
            (Some(m), _) => m,
            (None, Some(c)) => mat3::diag(c),
            (None, None) => return None,
        };
        let inv = mat3::inverse(&h)?;
        let widths = dimdem_core::Cell::from_matrix(h).ok()?.widths();
        let frac: Vec<[f64; 3]> =
            self.particles.iter().map(|p| mat3::apply(&inv, p.position).map(|x| x.rem_euclid(1.0))).collect();
        let mut bins = bins::SizeBins::new(widths, self.particles.len());
        for (i, (s, p)) in frac.iter().zip(&self.particles).enumerate() {
            bins.insert(i, *s, p.radius);
        }
        let mut worst: Option<(f64, usize, usize)> = None;
        for (i, p) in self.particles.iter().enumerate() {
            // each pair once: from the sphere of lower (class, index)
            let ci = bins::size_class(p.radius);
            bins.near(frac[i], ci, |j| {
                let q = &self.particles[j];
                if (bins::size_class(q.radius), j) <= (ci, i) {
                    return;
                }
                // the minimum image in the lattice, then its length
                let ds = [0, 1, 2].map(|k| {
                    let d = frac[j][k] - frac[i][k];
                    d - d.round()
                });
                let d = mat3::apply(&h, ds);
                let delta = p.radius + q.radius - mat3::dot(d, d).sqrt();
                if delta > 0.0 {
                    let r = delta / p.radius.min(q.radius);
                    if worst.is_none_or(|w| r > w.0) {
                        worst = Some((r, i.min(j), i.max(j)));
                    }
                }
            });
        }
        Some(worst.unwrap_or((0.0, 0, 0)))
    }
}
