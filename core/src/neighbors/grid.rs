//! The hierarchical cell grid of the neighbour search (Ogarko & Luding 2012, *Comput. Phys.
//! Commun.* 183, 931): one grid level per binary size class of the radii, each level's cells at
//! least 2·R_max(level) + skin wide.
//!
//! A pair is listed once, in the row of the particle of lower **rank** (size class, index)
//! ([`lists`]): the smaller sphere finds the larger one by searching its own level and the
//! coarser ones, in each the cells that the box of half-width R_i + R_max(level) + skin around
//! it overlaps (two or three per axis, since a level's cells are at least 2·R_max(level) + skin
//! wide; mostly two on a coarser level, where R_i ≪ R_max: 8 cells in place of 27). A large
//! sphere therefore lists only its few partners of its own class or above, however many small
//! spheres touch it, and the search costs the same per pair at any size ratio. With one size
//! class (R_max/R_min < 2 and no power of two between them) the rank is the index and the grid is
//! the single grid of a monodisperse search.
//!
//! Memory is fixed: `N` cell starts shared by all levels (a level gets cells in proportion to
//! its particles, in all at most `N − 1`) and `N` sorted indices.

use crate::Real;

use super::PositionView;

/// The most grid levels: one per size class from the smallest up; larger classes share the
/// top level (still exact, only slower). Seven classes cover any ratio below 2⁶ = 64.
pub(crate) const MAX_LEVELS: usize = 7;

/// The size class of a radius r > 0: its binary exponent ⌊log₂ r⌋ (as the biased exponent of
/// its f64 bits: exact, the same on every machine, and non-decreasing in r).
#[inline(always)]
pub(crate) fn size_class(r: f64) -> u32 {
    ((r.to_bits() >> 52) & 0x7ff) as u32
}

/// `true` when the pair of i (class `ci`) and j (class `cj`) is listed in the row of i: j ranks
/// above i by (size class, index).
#[inline(always)]
pub(crate) fn lists(ci: u32, i: usize, cj: u32, j: usize) -> bool {
    cj > ci || (cj == ci && j > i)
}

#[derive(Debug, Clone)]
pub(crate) struct Grid<const N: usize> {
    /// first sorted slot of each global cell (levels one after the other), then the end
    pub start: [u32; N],
    /// particle indices sorted by (level, cell, index)
    pub sorted: [u32; N],
    /// levels in use (1 ≤ levels ≤ [`MAX_LEVELS`])
    pub levels: usize,
    /// the size class of level 0 (the smallest present)
    pub class0: u32,
    /// all particles are of one size class: the rank is the index
    pub uniform: bool,
    /// cells along each axis of each level (0 for a level without particles)
    pub dims: [[usize; 3]; MAX_LEVELS],
    /// first global cell of each level
    pub base: [usize; MAX_LEVELS],
    /// the largest radius of each level
    pub r_max: [f64; MAX_LEVELS],
    /// 1/(perpendicular width) of the cell along each axis, at the build
    pub inv_width: [f64; 3],
}

/// Padding of a search box, relative and in fractional units: far above the rounding of
/// fractional coordinates and of the pair test in f32 (≈ 1e-7), far below a cell.
const PAD_REL: f64 = 1e-5;
const PAD_ABS: f64 = 1e-6;

/// The cells along an axis of `g` cells that the interval [s − half, s + half] overlaps
/// (fractional units, `s` ∈ [0, 1), 0 ≤ `half` ≤ 1/g plus padding, periodic): the first and
/// how many, each cell at most once (all `g` when the interval covers the axis). Without a
/// division or a floor (an integer division per visited cell was 10 % of a rebuild; `floor` is
/// not in `core`): shifted by 2 so that truncation is the floor.
#[inline(always)]
pub(crate) fn span(s: f64, half: f64, g: usize) -> (usize, usize) {
    let half = half * (1.0 + PAD_REL) + PAD_ABS;
    let gf = g as f64;
    // `as` saturates (NaN to 0): any non-finite or out-of-range input ends in `all`
    let lo = ((s - half) * gf + 2.0 * gf) as usize;
    let hi = ((s + half) * gf + 2.0 * gf) as usize;
    let all = (0, g);
    if hi < lo || hi - lo + 1 >= g || lo + 1 < 2 * g || lo >= 3 * g {
        return all;
    }
    // lo ∈ [2g − 1, 3g): the first cell is lo − 2g, or g − 1 for lo = 2g − 1
    let first = if lo < 2 * g { g - 1 } else { lo - 2 * g };
    (first, hi - lo + 1)
}

#[inline(always)]
pub(crate) fn cell_coord<R: Real>(s: R, g: usize) -> usize {
    let c = (s.to_f64() * g as f64) as usize; // s ∈ [0, 1): floor; `as` saturates
    if c >= g {
        g - 1
    } else {
        c
    }
}

/// Cells per axis for perpendicular widths `h`, cells at least `cutoff` wide, at most `cap`
/// cells in all.
fn dims_for(h: [f64; 3], cutoff: f64, cap: usize) -> [usize; 3] {
    let mut g = [1usize; 3];
    for k in 0..3 {
        let c = h[k] / cutoff;
        // each axis at most `cap` cells, so that the product cannot overflow
        g[k] = if c >= 1.0 { (c as usize).clamp(1, cap) } else { 1 };
    }
    while g[0].saturating_mul(g[1]).saturating_mul(g[2]) > cap {
        let k = if g[0] >= g[1] && g[0] >= g[2] {
            0
        } else if g[1] >= g[2] {
            1
        } else {
            2
        };
        g[k] -= 1;
    }
    g
}

impl<const N: usize> Grid<N> {
    #[cfg(test)]
    pub const fn new() -> Self {
        Self {
            start: [0; N],
            sorted: [0; N],
            levels: 1,
            class0: 0,
            uniform: true,
            dims: [[1, 1, 1]; MAX_LEVELS],
            base: [0; MAX_LEVELS],
            r_max: [0.0; MAX_LEVELS],
            inv_width: [0.0; 3],
        }
    }

    /// Writes an empty grid into `slot` element by element.
    ///
    /// # Safety
    /// As [`crate::particles::Particles::init_in_place`]: `slot` valid for writes and aligned;
    /// on return every field is initialised.
    #[allow(unsafe_code)]
    pub unsafe fn init_in_place(slot: *mut Self) {
        // SAFETY: field addresses by `addr_of_mut!` (no read, no reference to uninitialised
        // memory), each valid for writes of its whole field and aligned, which is
        // `in_place::fill`'s contract; the small fields are written whole.
        unsafe {
            use crate::in_place::fill;
            use core::ptr::addr_of_mut;
            fill(addr_of_mut!((*slot).start), 0u32);
            fill(addr_of_mut!((*slot).sorted), 0u32);
            addr_of_mut!((*slot).levels).write(1);
            addr_of_mut!((*slot).class0).write(0);
            addr_of_mut!((*slot).uniform).write(true);
            addr_of_mut!((*slot).dims).write([[1, 1, 1]; MAX_LEVELS]);
            addr_of_mut!((*slot).base).write([0; MAX_LEVELS]);
            addr_of_mut!((*slot).r_max).write([0.0; MAX_LEVELS]);
            addr_of_mut!((*slot).inv_width).write([0.0; 3]);
        }
    }

    /// Never called: fails to compile when a field is added and not written by
    /// [`Self::init_in_place`].
    #[allow(dead_code)]
    fn every_field_is_written_by_init_in_place(&self) {
        let Self { start: _, sorted: _, levels: _, class0: _, uniform: _, dims: _, base: _, r_max: _, inv_width: _ } =
            self;
    }

    /// The level of a particle of size class `c` (≥ `class0`).
    #[inline(always)]
    pub fn level_of(&self, c: u32) -> usize {
        (c.saturating_sub(self.class0) as usize).min(self.levels - 1)
    }

    /// The global cell of fractional position `s` in level `k`.
    #[inline(always)]
    fn cell_of<R: Real>(&self, k: usize, s: [R; 3]) -> usize {
        let g = self.dims[k];
        let cx = cell_coord(s[0], g[0]);
        let cy = cell_coord(s[1], g[1]);
        let cz = cell_coord(s[2], g[2]);
        self.base[k] + (cz * g[1] + cy) * g[0] + cx
    }

    #[inline(always)]
    fn global_cell<R: Real, V: PositionView<R>>(&self, v: &V, i: usize) -> usize {
        let k = self.level_of(size_class(v.r(i).to_f64()));
        self.cell_of(k, v.s(i))
    }

    /// Bins the `n` particles of `v` by level, each level a grid of the fractional lattice
    /// whose cells are at least 2·R_max(level) + `skin` wide across, for a cell of
    /// perpendicular widths `h` (a pair within its cut-off is then at most one cell apart on
    /// every axis of the level searched, however tilted the cell).
    pub fn build<R: Real, V: PositionView<R>>(&mut self, v: &V, n: usize, h: [f64; 3], skin: f64) {
        let (mut cmin, mut cmax) = (u32::MAX, 0u32);
        for i in 0..n {
            let c = size_class(v.r(i).to_f64());
            cmin = cmin.min(c);
            cmax = cmax.max(c);
        }
        self.class0 = if n == 0 { 0 } else { cmin };
        self.uniform = cmin >= cmax;
        self.levels = if n == 0 { 1 } else { ((cmax - cmin) as usize + 1).min(MAX_LEVELS) };
        let mut count = [0usize; MAX_LEVELS];
        let mut r_max = [0.0f64; MAX_LEVELS];
        for i in 0..n {
            let r = v.r(i).to_f64();
            let k = self.level_of(size_class(r));
            count[k] += 1;
            r_max[k] = r_max[k].max(r);
        }
        let cap = N.saturating_sub(1).max(1);
        let nonempty = count[..self.levels].iter().filter(|&&c| c > 0).count();
        if nonempty > cap {
            // too few cells for a level each: one level, ranked as before
            self.levels = 1;
            count[0] = n;
            r_max[0] = r_max.iter().fold(0.0, |a: f64, &b| a.max(b));
        }
        let nonempty = count[..self.levels].iter().filter(|&&c| c > 0).count();
        self.r_max = r_max;
        self.inv_width = h.map(|w| if w > 0.0 { 1.0 / w } else { f64::INFINITY });
        // cells in proportion to particles: Σ max(1, ⌊(cap − nonempty + 1)·n_k/n⌋) ≤ cap
        let share = cap + 1 - nonempty.max(1);
        let mut next = 0usize;
        for k in 0..self.levels {
            self.base[k] = next;
            if count[k] == 0 {
                self.dims[k] = [0, 0, 0];
                continue;
            }
            let cap_k = (share * count[k] / n.max(1)).max(1);
            self.dims[k] = dims_for(h, 2.0 * r_max[k] + skin, cap_k);
            next += self.dims[k][0] * self.dims[k][1] * self.dims[k][2];
        }
        if N < 2 {
            return;
        }
        let ncell = next;
        for c in 0..=ncell {
            self.start[c] = 0;
        }
        for i in 0..n {
            let c = self.global_cell(v, i);
            self.start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        // place (stable: ascending i within a cell), using start[c] as a cursor
        for i in 0..n {
            let c = self.global_cell(v, i);
            let at = self.start[c] as usize;
            self.sorted[at] = i as u32;
            self.start[c] += 1;
        }
        for c in (1..=ncell).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    /// Calls `f(j)` for every particle j of level `k` in the cells that the box of half-width
    /// `reach` + R_max(level) around the fractional position `s` overlaps (each particle once):
    /// every j of the level within `reach` + r_j of `s`, since a distance d moves the fractional
    /// coordinate along an axis by at most d/(perpendicular width). A cell is at least
    /// 2·R_max(level) + skin wide, so the box spans two or three cells on an axis; a small
    /// sphere searching a coarse level (`reach` = r_i + skin ≪ R_max) mostly two, 8 cells in
    /// place of the 27 of ±1 cell (Ogarko & Luding's cross-level search).
    #[inline(always)]
    pub fn near<R: Real>(&self, k: usize, s: [R; 3], reach: f64, mut f: impl FnMut(usize)) {
        let g = self.dims[k];
        let base = self.base[k];
        let half = reach + self.r_max[k];
        let (x0, nx) = span(s[0].to_f64(), half * self.inv_width[0], g[0]);
        let (y0, ny) = span(s[1].to_f64(), half * self.inv_width[1], g[1]);
        let (z0, nz) = span(s[2].to_f64(), half * self.inv_width[2], g[2]);
        let mut z = z0;
        for _ in 0..nz {
            let mut y = y0;
            for _ in 0..ny {
                let row = base + (z * g[1] + y) * g[0];
                let mut x = x0;
                for _ in 0..nx {
                    let cell = row + x;
                    let (a, b) = (self.start[cell] as usize, self.start[cell + 1] as usize);
                    for q in a..b {
                        f(self.sorted[q] as usize);
                    }
                    x = if x + 1 == g[0] { 0 } else { x + 1 };
                }
                y = if y + 1 == g[1] { 0 } else { y + 1 };
            }
            z = if z + 1 == g[2] { 0 } else { z + 1 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_of_a_search_box() {
        // (case, s, half, g, (first, count))
        type Case = (&'static str, f64, f64, usize, (usize, usize));
        let cases: [Case; 10] = [
            ("one cell", 0.3, 0.9, 1, (0, 1)),
            ("inside one cell", 0.55, 0.04, 10, (5, 1)),
            ("over both neighbours", 0.55, 0.06, 10, (4, 3)),
            ("wraps below 0", 0.01, 0.05, 10, (9, 2)),
            ("wraps above 1", 0.98, 0.05, 10, (9, 2)),
            ("covers the axis", 0.5, 0.4, 2, (0, 2)),
            ("one of three", 0.5, 0.1, 3, (1, 1)),
            ("on a boundary: padded to both sides", 0.5, 0.0, 10, (4, 2)),
            ("last cell", 0.999_999_9, 0.0, 10, (9, 2)),
            ("not a number", f64::NAN, 0.1, 10, (0, 10)),
        ];
        for (case, s, half, g, want) in cases {
            assert_eq!(span(s, half, g), want, "{case}");
        }
    }

    #[test]
    fn span_holds_every_cell_of_the_interval() {
        // every point of [s − half, s + half], wrapped, lies in a listed cell
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20_000 {
            let g = 1 + (uniform() * 40.0) as usize;
            let s = uniform();
            let half = uniform() / g as f64;
            let (first, count) = span(s, half, g);
            assert!(count >= 1 && count <= g && first < g, "{s} {half} {g}");
            for t in 0..=16 {
                let mut x = s - half + 2.0 * half * t as f64 / 16.0;
                if x < 0.0 {
                    x += 1.0;
                } else if x >= 1.0 {
                    x -= 1.0;
                }
                let c = cell_coord(x, g);
                let off = (c + g - first) % g;
                assert!(off < count, "s {s} half {half} g {g}: point {x} in cell {c}, span {first}+{count}");
            }
        }
    }
}
