//! The cell in the working precision: the minimum image of a pair ([`Metric::branch`], the one
//! formula of the rebuild, the force pass's walk and the contact sums) and the affine flow
//! across it ([`Affine`]) (docs/PHYSICS.md §5).
//!
//! `G` selects the general (triclinic) form at compile time: `false` reads only the diagonal
//! of h and of the stretching D (a box under axial loading: three products per branch, the
//! same bits as a box-only kernel), `true` the full matrices. The world picks `G = false`
//! exactly when the cell is a box and the loading neither shears nor spins it.
//!
//! Spins are stored relative to the cell's spin w, so the relative velocity of two contact
//! points is u_j − u_i + D·d − (a_i·ω_i + a_j·ω_j) × n: W·d = w × d cancels the cell spin's
//! share of the particles' rotation exactly (a_i + a_j = |d|), and only D enters. The stored
//! tangential forces turn with the cell, f_t ← exp(W·Δt̃)·f_t ([`Affine::turn`]), before
//! Hertz–Mindlin's projection onto the new tangent plane handles the rest of the contact's
//! rotation: a rigid rotation of the whole cell changes no force.

use crate::{Real, Vec3};

/// Minimum image of a fractional difference in (−1, 1): the result is in [−½, ½].
#[inline(always)]
pub(crate) fn wrap<R: Real>(d: R) -> R {
    // two selects of a constant, not branches: which pairs cross the boundary is not
    // predictable. Exact: d − 1 for d ∈ (½, 1) and d + 1 for d ∈ (−1, −½) are exact
    // (Sterbenz), and adding or subtracting zero changes nothing but the sign of a zero.
    let up = if d > R::HALF { R::ONE } else { R::ZERO };
    let down = if d < -R::HALF { R::ONE } else { R::ZERO };
    d - up + down
}

/// The cell matrix h (L0) in precision `R`, general when `G`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Metric<R, const G: bool> {
    pub h: [[R; 3]; 3],
}

impl<R: Real, const G: bool> Metric<R, G> {
    /// From the `f64` cell matrix.
    #[inline(always)]
    pub fn new(h: &crate::Mat3) -> Self {
        Self { h: h.map(|r| r.map(R::from_f64)) }
    }

    /// h·ds: the real vector of a fractional difference.
    #[inline(always)]
    pub fn image(&self, ds: [R; 3]) -> Vec3<R> {
        let h = &self.h;
        if G {
            Vec3::new(
                h[0][0] * ds[0] + h[0][1] * ds[1] + h[0][2] * ds[2],
                h[1][0] * ds[0] + h[1][1] * ds[1] + h[1][2] * ds[2],
                h[2][0] * ds[0] + h[2][1] * ds[1] + h[2][2] * ds[2],
            )
        } else {
            Vec3::new(ds[0] * h[0][0], ds[1] * h[1][1], ds[2] * h[2][2])
        }
    }

    /// Branch vector d = h·wrap(s_j − s_i) (L0, minimum image) from the fractional centres of
    /// i and j. It is the nearest image whenever the pair's distance is below half of every
    /// perpendicular width of the cell, which the world checks after every change of the cell.
    #[inline(always)]
    pub fn branch(&self, si: [R; 3], sj: [R; 3]) -> Vec3<R> {
        self.image([wrap(sj[0] - si[0]), wrap(sj[1] - si[1]), wrap(sj[2] - si[2])])
    }
}

/// The affine flow of one force pass: the stretching D (extension positive) and the turn of
/// the stored tangential forces exp(W·Δt̃), general when `G`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Affine<R, const G: bool> {
    pub d: [[R; 3]; 3],
    pub turn: [[R; 3]; 3],
}

impl<R: Real, const G: bool> Affine<R, G> {
    /// From the step's flow and the step over which the histories turn.
    pub fn new(flow: &crate::Flow, dt: f64) -> Self {
        let d = flow.stretching().map(|r| r.map(R::from_f64));
        let turn = if G && flow.spin != [0.0; 3] {
            let mut w = flow.gradient();
            let s = flow.stretching();
            for r in 0..3 {
                for c in 0..3 {
                    w[r][c] = (w[r][c] - s[r][c]) * dt;
                }
            }
            crate::mat3::exp_small(&w)
        } else {
            crate::mat3::IDENTITY
        };
        Self { d, turn: turn.map(|r| r.map(R::from_f64)) }
    }

    /// D·d: the affine part of the relative velocity of two centres a branch d apart.
    #[inline(always)]
    pub fn relative(&self, v: Vec3<R>) -> Vec3<R> {
        let d = &self.d;
        if G {
            Vec3::new(
                d[0][0] * v.x + d[0][1] * v.y + d[0][2] * v.z,
                d[1][0] * v.x + d[1][1] * v.y + d[1][2] * v.z,
                d[2][0] * v.x + d[2][1] * v.y + d[2][2] * v.z,
            )
        } else {
            v.hadamard(Vec3::new(d[0][0], d[1][1], d[2][2]))
        }
    }

    /// exp(W·Δt̃)·f: a stored tangential force turned with the cell (itself without spin).
    #[inline(always)]
    pub fn turn(&self, f: [R; 3]) -> [R; 3] {
        if G {
            let t = &self.turn;
            [
                t[0][0] * f[0] + t[0][1] * f[1] + t[0][2] * f[2],
                t[1][0] * f[0] + t[1][1] * f[1] + t[1][2] * f[2],
                t[2][0] * f[0] + t[2][1] * f[1] + t[2][2] * f[2],
            ]
        } else {
            f
        }
    }
}
