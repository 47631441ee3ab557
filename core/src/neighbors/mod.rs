//! Neighbour search in fixed memory: a hierarchical cell grid ([`grid`], counting sort, O(N))
//! builds a Verlet list of half pairs within R_i + R_j + skin, each pair in the row of the
//! particle of lower rank (size class, index: [`lists`]), in compressed rows sorted by (i, j),
//! each pair carrying its tangential-force history and, in a list with rolling-history capacity
//! (`PR` = `P`), its rolling torque.
//!
//! The list is rebuilt only when some pair not listed could have come into contact: when
//! 2·max_i(displacement since the rebuild) + (largest compressive strain since the rebuild)·
//! (2·R_max + skin) reaches the skin. The rebuild is decided and counted on the positions the
//! step is about to commit (so a capacity error leaves the world untouched) and carries the
//! history of every pair in contact into the new list **in place** (no second buffer):
//! histories are first compacted to the front, then spread right to their new rows, then each
//! row is merged from its end. The new list is the union of the pairs within the cut-off and
//! the old pairs that still carry a history, so no history is ever dropped. The rank of a pair's
//! two particles never changes (radii are fixed), so a pair stays in the same row for good.
//!
//! Size ratios up to [`MAX_SIZE_RATIO`] are supported at a cost per pair independent of the
//! ratio. A row holds only partners of the same size class or above, so [`MAX_NEIGHBOURS`]
//! bounds what a sphere has of its own size or larger, never its small partners: a sphere twenty
//! times larger than its neighbours has its thousands of pairs in their rows, within the pair
//! capacity `P`.

mod grid;

use crate::metric::Metric;
use crate::{Real, StepError};

use grid::Grid;
pub(crate) use grid::{lists, size_class};

/// The Verlet criterion (see the module docs): the list must be rebuilt before a step that
/// would bring two particles closer than their listing margin allows, i.e. when
/// 2·(largest displacement since the rebuild, plus the rounding of the stored reference) +
/// (largest compressive strain since the rebuild)·(largest cut-off 2·R_max + skin) ≥ skin.
#[inline(always)]
pub fn must_rebuild(max_displacement: f64, shrink: f64, cutoff_max: f64, skin: f64) -> bool {
    2.0 * max_displacement + shrink * cutoff_max >= skin
}

/// The largest number of listed partners of one particle, those that rank above it: of its own
/// size class (radius within a factor 2) or larger (the rebuild's fixed buffer). Spheres of
/// one size within the cut-off of a dense packing number ≈ 20; twice as large, ≈ 12.
pub const MAX_NEIGHBOURS: usize = 128;

/// The largest supported size ratio R_max/R_min: the paper's Δt̃_c uses R_min, so a wide
/// gradation costs steps (∝ R_max/R_min for the same strain at a fixed rate of the largest grains'
/// motion) as well as contacts.
pub const MAX_SIZE_RATIO: f64 = 20.0;

/// Read access to fractional positions and radii (current, or about to be committed).
pub(crate) trait PositionView<R> {
    fn s(&self, i: usize) -> [R; 3];
    fn r(&self, i: usize) -> R;
}

#[derive(Debug, Clone)]
pub(crate) struct Neighbours<R, const N: usize, const P: usize, const PR: usize> {
    /// exclusive end of row i (row i starts at `end[i − 1]`, or 0)
    pub end: [u32; N],
    new_end: [u32; N],
    pub j: [u32; P],
    pub hx: [R; P],
    pub hy: [R; P],
    pub hz: [R; P],
    /// the stored rolling torque of each pair (on the row's particle), when `PR` = `P`
    roll: [[R; 3]; PR],
    pub len: usize,
    grid: Grid<N>,
}

impl<R: Real, const N: usize, const P: usize, const PR: usize> Neighbours<R, N, P, PR> {
    #[cfg(test)]
    pub const fn new() -> Self {
        Self {
            end: [0; N],
            new_end: [0; N],
            j: [0; P],
            hx: [R::ZERO; P],
            hy: [R::ZERO; P],
            hz: [R::ZERO; P],
            roll: [[R::ZERO; 3]; PR],
            len: 0,
            grid: Grid::new(),
        }
    }

    /// The stored rolling torque of pair slot `q` (zero without rolling history).
    #[inline(always)]
    pub fn roll(&self, q: usize) -> [R; 3] {
        self.roll.get(q).copied().unwrap_or([R::ZERO; 3])
    }

    /// Stores the rolling torque of pair slot `q` (nothing without rolling history).
    #[inline(always)]
    pub fn set_roll(&mut self, q: usize, m: [R; 3]) {
        if let Some(x) = self.roll.get_mut(q) {
            *x = m;
        }
    }

    /// Writes an empty list (zeros, a grid of one cell) into `slot` element by element.
    ///
    /// # Safety
    /// As [`crate::particles::Particles::init_in_place`]: `slot` valid for writes and aligned;
    /// on return every field is initialised.
    #[allow(unsafe_code)]
    pub unsafe fn init_in_place(slot: *mut Self) {
        // SAFETY: as in `Particles::init_in_place`: field addresses by `addr_of_mut!` (no read,
        // no reference to uninitialised memory), each valid for writes of its whole field and
        // aligned, which is `in_place::fill`'s contract.
        unsafe {
            use crate::in_place::fill;
            fill(core::ptr::addr_of_mut!((*slot).end), 0u32);
            fill(core::ptr::addr_of_mut!((*slot).new_end), 0u32);
            fill(core::ptr::addr_of_mut!((*slot).j), 0u32);
            fill(core::ptr::addr_of_mut!((*slot).hx), R::ZERO);
            fill(core::ptr::addr_of_mut!((*slot).hy), R::ZERO);
            fill(core::ptr::addr_of_mut!((*slot).hz), R::ZERO);
            fill(core::ptr::addr_of_mut!((*slot).roll), [R::ZERO; 3]);
            core::ptr::addr_of_mut!((*slot).len).write(0);
            Grid::init_in_place(core::ptr::addr_of_mut!((*slot).grid));
        }
    }

    /// Never called: fails to compile when a field is added and not written by
    /// [`Self::init_in_place`].
    #[allow(dead_code)]
    fn every_field_is_written_by_init_in_place(&self) {
        let Self { end: _, new_end: _, j: _, hx: _, hy: _, hz: _, roll: _, len: _, grid: _ } = self;
    }

    /// Row i as a range of pair slots.
    #[inline(always)]
    pub fn row(&self, i: usize) -> (usize, usize) {
        let s = if i == 0 { 0 } else { self.end[i - 1] as usize };
        (s, self.end[i] as usize)
    }

    /// The pair carries a history (tangential force, or rolling torque).
    #[inline(always)]
    fn active(&self, p: usize) -> bool {
        let rolling = PR > 0 && self.roll(p).iter().any(|&x| x != R::ZERO);
        self.hx[p] != R::ZERO || self.hy[p] != R::ZERO || self.hz[p] != R::ZERO || rolling
    }

    #[inline(always)]
    fn copy_slot(&mut self, from: usize, to: usize) {
        self.j[to] = self.j[from];
        self.hx[to] = self.hx[from];
        self.hy[to] = self.hy[from];
        self.hz[to] = self.hz[from];
        if PR > 0 {
            self.set_roll(to, self.roll(from));
        }
    }

    /// Bins the particles for the search ([`Grid::build`]), cells at least 2·R_max(level) +
    /// `skin` wide for perpendicular widths `h`.
    #[inline(always)]
    pub fn build_grid<V: PositionView<R>>(&mut self, v: &V, n: usize, h: [f64; 3], skin: f64) {
        self.grid.build(v, n, h, skin);
    }

    /// Sorted partners j of particle i within R_i + R_j + skin that rank above it
    /// ([`lists`]), into `buf`: its own level, then every coarser one.
    #[inline(always)]
    fn candidates<V: PositionView<R>, const G: bool>(
        &self,
        v: &V,
        i: usize,
        h: &Metric<R, G>,
        skin: R,
        buf: &mut [u32; MAX_NEIGHBOURS],
    ) -> Result<usize, StepError> {
        if N < 2 {
            return Ok(0);
        }
        let grid = &self.grid;
        let si = v.s(i);
        let ri = v.r(i);
        let ci = size_class(ri.to_f64());
        let li = grid.level_of(ci);
        // how far from i a partner's surface can be: r_i + skin (and its own radius, which the
        // grid adds per level)
        let reach = ri.to_f64() + skin.to_f64();
        let mut m = 0usize;
        let mut full = false;
        for k in li..grid.levels {
            if grid.dims[k][0] == 0 {
                continue;
            }
            grid.near(k, si, reach, |j| {
                // coarser levels rank above i; its own level by (class, index)
                let above = if grid.uniform { j > i } else { k > li || lists(ci, i, size_class(v.r(j).to_f64()), j) };
                if !above {
                    return;
                }
                let cut = ri + v.r(j) + skin;
                if h.branch(si, v.s(j)).norm2() < cut * cut {
                    if m == MAX_NEIGHBOURS {
                        full = true;
                    } else {
                        buf[m] = j as u32;
                        m += 1;
                    }
                }
            });
            if full {
                return Err(StepError::NeighbourOverflow { particle: i, limit: MAX_NEIGHBOURS });
            }
        }
        // insertion sort: rows are short and nearly sorted (cells are visited in order)
        for a in 1..m {
            let x = buf[a];
            let mut b = a;
            while b > 0 && buf[b - 1] > x {
                buf[b] = buf[b - 1];
                b -= 1;
            }
            buf[b] = x;
        }
        Ok(m)
    }

    /// First half of a rebuild, read-only on the list: counts the new rows (the union of the
    /// candidates and the old pairs with history) into the scratch `new_end`. Fails, with
    /// nothing changed, when the list would not fit.
    #[inline(always)]
    pub fn count<V: PositionView<R>, const G: bool>(
        &mut self,
        v: &V,
        n: usize,
        h: &Metric<R, G>,
        skin: R,
        history: bool,
    ) -> Result<usize, StepError> {
        let mut buf = [0u32; MAX_NEIGHBOURS];
        let mut total = 0usize;
        for i in 0..n {
            let m = self.candidates(v, i, h, skin, &mut buf)?;
            let mut extra = 0usize;
            if history {
                let (a, b) = self.row(i);
                let mut q = 0usize;
                for p in a..b {
                    if !self.active(p) {
                        continue;
                    }
                    let jp = self.j[p];
                    while q < m && buf[q] < jp {
                        q += 1;
                    }
                    if q == m || buf[q] != jp {
                        extra += 1;
                    }
                }
            }
            total += m + extra;
            if total > P {
                return Err(StepError::PairCapacity {
                    needed: self.count_rest(v, i + 1, n, h, skin, total),
                    capacity: P,
                });
            }
            self.new_end[i] = total as u32;
        }
        Ok(total)
    }

    /// For the error message: the total the list would need (candidates only for the rest).
    fn count_rest<V: PositionView<R>, const G: bool>(
        &self,
        v: &V,
        from: usize,
        n: usize,
        h: &Metric<R, G>,
        skin: R,
        mut total: usize,
    ) -> usize {
        let mut buf = [0u32; MAX_NEIGHBOURS];
        for i in from..n {
            total += self.candidates(v, i, h, skin, &mut buf).unwrap_or(MAX_NEIGHBOURS);
        }
        total
    }

    /// Second half of a rebuild, after [`Self::count`] on the same positions: writes the new
    /// rows and carries every history over.
    #[inline(always)]
    pub fn commit<V: PositionView<R>, const G: bool>(
        &mut self,
        v: &V,
        n: usize,
        h: &Metric<R, G>,
        skin: R,
        history: bool,
    ) {
        if history {
            // compact the histories to the front (moves left only: safe in ascending order)
            let mut w = 0usize;
            let mut start = 0usize;
            for i in 0..n {
                let stop = self.end[i] as usize;
                for p in start..stop {
                    if self.active(p) {
                        self.copy_slot(p, w);
                        w += 1;
                    }
                }
                start = stop;
                self.end[i] = w as u32;
            }
            // spread them right to the heads of their new rows (every row grows or keeps
            // its count of histories, so all moves go right: safe in descending order)
            for i in (0..n).rev() {
                let cs = if i == 0 { 0 } else { self.end[i - 1] as usize };
                let ce = self.end[i] as usize;
                let ns = if i == 0 { 0 } else { self.new_end[i - 1] as usize };
                for r in (0..ce - cs).rev() {
                    self.copy_slot(cs + r, ns + r);
                }
            }
        }
        // fill each row from its end, merging the histories at its head
        let mut buf = [0u32; MAX_NEIGHBOURS];
        let mut prev_compact = 0usize;
        for i in 0..n {
            let ns = if i == 0 { 0 } else { self.new_end[i - 1] as usize };
            let ne = self.new_end[i] as usize;
            let a = if history { self.end[i] as usize - prev_compact } else { 0 };
            prev_compact = self.end[i] as usize;
            // the same call as in `count`, on the same bits: it cannot fail here
            let m = self.candidates(v, i, h, skin, &mut buf).unwrap_or(0);
            let (mut k, mut q, mut b) = (ne - ns, a, m);
            while k > 0 {
                k -= 1;
                let w = ns + k;
                let take_hist = q > 0 && (b == 0 || self.j[ns + q - 1] >= buf[b - 1]);
                if take_hist {
                    if b > 0 && self.j[ns + q - 1] == buf[b - 1] {
                        b -= 1;
                    }
                    self.copy_slot(ns + q - 1, w);
                    q -= 1;
                } else if b > 0 {
                    self.j[w] = buf[b - 1];
                    self.hx[w] = R::ZERO;
                    self.hy[w] = R::ZERO;
                    self.hz[w] = R::ZERO;
                    if PR > 0 {
                        self.set_roll(w, [R::ZERO; 3]);
                    }
                    b -= 1;
                }
            }
        }
        for i in 0..n {
            self.end[i] = self.new_end[i];
        }
        self.len = if n == 0 { 0 } else { self.end[n - 1] as usize };
        self.empty_rows_from(n);
    }

    /// Makes rows `from..N` empty (for particles just added).
    pub fn empty_rows_from(&mut self, from: usize) {
        for i in from..N {
            self.end[i] = self.len as u32;
        }
    }
}
