//! Packings: generated (random loose placement in a periodic cell) or read from files
//! (dimdem CSV, Yade text export).

mod csv;
mod distribution;
mod generate;
mod yade;

pub use csv::{read_csv, write_csv};
pub use distribution::{Distribution, DistributionError, DistributionKeys};
pub use generate::{generate, SplitMix64, DENSEST_SOLID_FRACTION};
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
        let r_max = self.r_max();
        // grid cells of the fractional lattice at least 2·R_max across, and not many more of
        // them than spheres (a huge cell must not ask for a huge grid)
        let most = (2 * (self.particles.len() as f64).cbrt().ceil() as usize + 1).min(256);
        let g: Vec<usize> = widths.iter().map(|&w| ((w / (2.0 * r_max)).floor() as usize).clamp(1, most)).collect();
        let frac: Vec<[f64; 3]> =
            self.particles.iter().map(|p| mat3::apply(&inv, p.position).map(|x| x.rem_euclid(1.0))).collect();
        let idx = |s: &[f64; 3]| -> [usize; 3] {
            let mut c = [0; 3];
            for k in 0..3 {
                c[k] = ((s[k] * g[k] as f64) as usize).min(g[k] - 1);
            }
            c
        };
        let mut bins: Vec<Vec<usize>> = vec![Vec::new(); g[0] * g[1] * g[2]];
        for (i, s) in frac.iter().enumerate() {
            let c = idx(s);
            bins[(c[2] * g[1] + c[1]) * g[0] + c[0]].push(i);
        }
        let mut worst: Option<(f64, usize, usize)> = None;
        for (i, p) in self.particles.iter().enumerate() {
            let c = idx(&frac[i]);
            let mut seen = Vec::new();
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let n = [dx, dy, dz];
                        let mut cc = [0usize; 3];
                        for k in 0..3 {
                            cc[k] = (c[k] as i64 + n[k]).rem_euclid(g[k] as i64) as usize;
                        }
                        let b = (cc[2] * g[1] + cc[1]) * g[0] + cc[0];
                        if seen.contains(&b) {
                            continue;
                        }
                        seen.push(b);
                        for &j in &bins[b] {
                            if j <= i {
                                continue;
                            }
                            let q = &self.particles[j];
                            // the minimum image in the lattice, then its length
                            let ds = [0, 1, 2].map(|k| {
                                let d = frac[j][k] - frac[i][k];
                                d - d.round()
                            });
                            let d = mat3::apply(&h, ds);
                            let d2 = mat3::dot(d, d);
                            let delta = p.radius + q.radius - d2.sqrt();
                            if delta > 0.0 {
                                let r = delta / p.radius.min(q.radius);
                                if worst.is_none_or(|w| r > w.0) {
                                    worst = Some((r, i, j));
                                }
                            }
                        }
                    }
                }
            }
        }
        Some(worst.unwrap_or((0.0, 0, 0)))
    }
}
