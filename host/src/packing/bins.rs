//! Spheres binned by size class for the host's overlap queries (random sequential addition,
//! the overlap check of a packing file): the host's side of the kernel's hierarchical search
//! (core/src/neighbors/grid.rs), so that a gradation up to a size ratio of 20 costs what a
//! monodisperse packing does per sphere.
//!
//! A sphere of radius r has the class c = ⌊log₂ r⌋ (r < 2^(c+1)); the cells of class c are at
//! least 2^(c+2) wide, so a query sphere of class ≤ c finds every overlapping sphere of class c
//! in the 27 cells around it (r_q + r_j < 2·2^(c+1)). Fractional coordinates of a periodic cell.

/// The size class ⌊log₂ r⌋ of a radius r > 0.
pub fn size_class(r: f64) -> i32 {
    r.log2().floor() as i32
}

#[derive(Debug, Clone)]
struct Level {
    class: i32,
    g: [usize; 3],
    bins: Vec<Vec<usize>>,
}

/// The bins: one grid per size class present.
#[derive(Debug, Clone)]
pub struct SizeBins {
    widths: [f64; 3],
    most: usize,
    levels: Vec<Level>,
}

impl SizeBins {
    /// Empty bins for a cell of perpendicular widths `widths`, expecting about `count` spheres
    /// (no level has more than ≈ 2·∛count + 1 cells per axis).
    pub fn new(widths: [f64; 3], count: usize) -> Self {
        Self { widths, most: 2 * (count as f64).cbrt().ceil() as usize + 1, levels: Vec::new() }
    }

    fn cell(g: [usize; 3], s: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|k| ((s[k].rem_euclid(1.0) * g[k] as f64) as usize).min(g[k] - 1))
    }

    /// Adds sphere `i` of radius `r` at fractional position `s`.
    pub fn insert(&mut self, i: usize, s: [f64; 3], r: f64) {
        let class = size_class(r);
        let at = match self.levels.iter().position(|l| l.class == class) {
            Some(at) => at,
            None => {
                let w = 2f64.powi(class + 2);
                let g = self.widths.map(|x| ((x / w).floor() as usize).clamp(1, self.most));
                self.levels.push(Level { class, g, bins: vec![Vec::new(); g[0] * g[1] * g[2]] });
                self.levels.len() - 1
            }
        };
        let l = &mut self.levels[at];
        let c = Self::cell(l.g, s);
        l.bins[(c[2] * l.g[1] + c[1]) * l.g[0] + c[0]].push(i);
    }

    /// Calls `f(j)` for every sphere j of class ≥ `min_class` in the cells around `s` (each
    /// once): every sphere of those classes that a sphere of class ≤ `min_class` at `s` can
    /// overlap, among others.
    pub fn near(&self, s: [f64; 3], min_class: i32, mut f: impl FnMut(usize)) {
        for l in self.levels.iter().filter(|l| l.class >= min_class) {
            let c = Self::cell(l.g, s);
            let span = |k: usize| -> ([usize; 3], usize) {
                let g = l.g[k];
                match g {
                    1 => ([0, 0, 0], 1),
                    2 => ([0, 1, 0], 2),
                    _ => ([(c[k] + g - 1) % g, c[k], (c[k] + 1) % g], 3),
                }
            };
            let ((xs, nx), (ys, ny), (zs, nz)) = (span(0), span(1), span(2));
            let (xs, ys, zs) = (&xs[..nx], &ys[..ny], &zs[..nz]);
            for &z in zs {
                for &y in ys {
                    for &x in xs {
                        for &j in &l.bins[(z * l.g[1] + y) * l.g[0] + x] {
                            f(j);
                        }
                    }
                }
            }
        }
    }
}
