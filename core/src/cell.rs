//! The periodic cell (docs/PHYSICS.md §5), kept in `f64` whatever the precision.
//!
//! The cell is a 3×3 matrix h whose columns are the cell vectors (L0); particle positions are
//! fractional, x = h·s with s ∈ [0, 1)³, so the cell carries the affine motion and the
//! particles only their fluctuation. Under the velocity gradient L (extension positive,
//! v = L·x) one step of Δt̃ maps h to exp(L·Δt̃)·h, and the deformation gradient F since the
//! strain reference the same way. An orthorhombic cell under a diagonal L keeps the exact
//! per-axis form h_k ← h_k·exp(L_kk·Δt̃) (the same bits as a diagonal-only kernel).
//!
//! Reported strains are compression positive: ε_k = −ln F_kk (the log strain of axis k for any
//! deformation that does not turn the axes, F diagonal or, in simple shear, triangular),
//! ε_v = −ln(V/V₀), and γ_ij = F_ij the shear strain of the plane (i, j) (engineering,
//! v_i = γ̇·x_j). On an orthorhombic cell ε_k = −ln(h_k/h_k,0) exactly.
//!
//! When a cell vector leans over another by more than [`FLIP_TILT`] of it, the cell is
//! re-mapped to the equivalent, less skewed cell of the same lattice ([`Cell::reduced`],
//! LAMMPS's `flip`): a_i ← a_i − n·a_j with n = round(a_i·a_j/|a_j|²), and fractional
//! positions s_j ← s_j + n·s_i. Positions, images and contacts are unchanged (to round-off).

use crate::mat3::{self, Mat3};
use crate::ConfigError;

/// The largest log strain one step may apply on an axis (1 %): beyond it the step is refused
/// as a configuration error (no DEM scene needs it; it keeps every contact update bounded).
/// It bounds every component of L·Δt̃ (shear rates and spin included).
pub const MAX_STRAIN_PER_STEP: f64 = 0.01;

/// The largest cell side accepted (L0): 1e15 diameters keeps the volume finite in `f64`.
pub const MAX_CELL_SIDE: f64 = 1e15;

/// A cell vector is re-mapped when it leans over another by more than this fraction of the
/// other's length (½ plus a margin, so that a shear reversed right after a flip does not flip
/// back at once). At 0.51 the cell's perpendicular widths are still ≥ 0.89 of its sides.
pub const FLIP_TILT: f64 = 0.51;

/// The integer re-mapping of fractional positions by a flip: s' = T·s, then wrapped.
pub type FlipMap = [[i32; 3]; 3];

/// Cell state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// the cell matrix (L0): column k is cell vector k
    pub h: Mat3,
    /// h at the strain reference (L0)
    pub h0: Mat3,
    /// deformation gradient since the strain reference (h = F·h0 up to flips)
    pub f: Mat3,
    /// flips since the world was built
    pub flips: u64,
    /// the product of every flip's map since the world was built: fractional positions now are
    /// `basis`·(those in the cell the world was built with), modulo 1
    pub basis: FlipMap,
}

impl Cell {
    /// An orthorhombic cell of sides `h` (L0), each finite and > 0; the strain reference is `h`.
    pub fn new(h: [f64; 3]) -> Result<Self, ConfigError> {
        Self::from_matrix(mat3::diag(h))
    }

    /// A cell of matrix `h` (columns the cell vectors, L0): finite, right-handed (det h > 0),
    /// every entry at most [`MAX_CELL_SIDE`]; the strain reference is `h`.
    pub fn from_matrix(h: Mat3) -> Result<Self, ConfigError> {
        for row in h {
            for v in row {
                if !v.is_finite() {
                    return Err(ConfigError::NonFinite("cell"));
                }
                if v.abs() > MAX_CELL_SIDE {
                    return Err(ConfigError::OutOfRange { name: "cell", value: v, min: 0.0, max: MAX_CELL_SIDE });
                }
            }
        }
        for k in 0..3 {
            if mat3::is_diagonal(&h) && h[k][k] <= 0.0 {
                return Err(ConfigError::NonPositive("cell"));
            }
        }
        let v = mat3::det(&h);
        if !(v > 0.0 && v.is_finite()) {
            return Err(ConfigError::NonPositive("cell volume"));
        }
        Ok(Self { h, h0: h, f: mat3::IDENTITY, flips: 0, basis: [[1, 0, 0], [0, 1, 0], [0, 0, 1]] })
    }

    /// `true` when the cell and its strain reference are boxes (diagonal h and h₀).
    pub fn is_orthorhombic(&self) -> bool {
        mat3::is_diagonal(&self.h) && mat3::is_diagonal(&self.h0)
    }

    /// The diagonal of h: the sides of an orthorhombic cell (L0).
    pub fn sides(&self) -> [f64; 3] {
        [self.h[0][0], self.h[1][1], self.h[2][2]]
    }

    /// The length of the cell's longest edge, max_k |h_k| (L0), h_k the columns of h: the
    /// span over which the flow's velocity is bounded ([`crate::MAX_SPEED`]).
    pub fn extent(&self) -> f64 {
        let edge = |k: usize| {
            crate::math::sqrt64(self.h[0][k] * self.h[0][k] + self.h[1][k] * self.h[1][k] + self.h[2][k] * self.h[2][k])
        };
        edge(0).max(edge(1)).max(edge(2))
    }

    /// V = det h (h_1·h_2·h_3 for a box).
    pub fn volume(&self) -> f64 {
        volume_of(&self.h)
    }

    /// The perpendicular widths w_k = V/|a_i × a_j| (L0): the distance between the faces
    /// spanned by the other two cell vectors (the sides of a box). The minimum image is the
    /// nearest integer shift of s_j − s_i whenever every pair cut-off is below w_k/2.
    pub fn widths(&self) -> [f64; 3] {
        widths_of(&self.h)
    }

    /// Log strains ε_k = −ln F_kk, compression positive (−ln(h_k/h_k,0) for a box).
    pub fn strain(&self) -> [f64; 3] {
        let mut e = [0.0; 3];
        let ortho = self.is_orthorhombic();
        for (k, ek) in e.iter_mut().enumerate() {
            let stretch = if ortho { self.h[k][k] / self.h0[k][k] } else { self.f[k][k] };
            // + 0.0 turns −0 (from −ln 1) into +0
            *ek = -crate::math::ln(stretch) + 0.0;
        }
        e
    }

    /// The shear strains γ_yz, γ_xz, γ_xy since the reference: F_yz, F_xz, F_xy (engineering:
    /// v_x = γ̇·y gives γ_xy = γ̇·t).
    pub fn shear_strain(&self) -> [f64; 3] {
        [self.f[1][2], self.f[0][2], self.f[0][1]]
    }

    /// Volumetric strain ε_v = −ln(V/V_0), compression positive.
    pub fn volumetric_strain(&self) -> f64 {
        -crate::math::ln(self.volume() / volume_of(&self.h0)) + 0.0
    }

    /// The cell after one step of `dt` under the velocity gradient `l` (extension positive):
    /// exp(L·Δt̃)·h and exp(L·Δt̃)·F; per axis and exact in log strain for a box under a
    /// diagonal L.
    pub fn advanced(&self, l: &Mat3, dt: f64) -> Self {
        let mut c = *self;
        if mat3::is_diagonal(&self.h) && mat3::is_diagonal(l) && mat3::is_diagonal(&self.f) {
            for k in 0..3 {
                let g = crate::math::exp(l[k][k] * dt);
                c.h[k][k] *= g;
                c.f[k][k] *= g;
            }
        } else {
            let mut x = *l;
            for row in x.iter_mut() {
                for v in row.iter_mut() {
                    *v *= dt;
                }
            }
            let a = mat3::exp_small(&x);
            c.h = mat3::mul(&a, &self.h);
            c.f = mat3::mul(&a, &self.f);
        }
        c
    }

    /// The equivalent less skewed cell when some cell vector leans over another by more than
    /// `tilt` of it ([`FLIP_TILT`] by default), with the map of fractional positions; `None`
    /// when no flip is due.
    pub fn reduced(&self, tilt: f64) -> Option<(Self, FlipMap)> {
        let mut h = self.h;
        let mut t: FlipMap = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
        let mut any = false;
        for i in 0..3 {
            for j in 0..3 {
                if i == j {
                    continue;
                }
                let (ai, aj) = (mat3::column(&h, i), mat3::column(&h, j));
                let ratio = mat3::dot(ai, aj) / mat3::dot(aj, aj);
                // (NaN compares false: no flip)
                let due = ratio.abs() > tilt;
                let n = libm::round(ratio);
                if !due || n.is_nan() || n.abs() > 1e6 {
                    continue;
                }
                for r in 0..3 {
                    h[r][i] -= n * h[r][j];
                }
                // s_j ← s_j + n·s_i: row j of T gains n × row i
                let ni = n as i32;
                for c in 0..3 {
                    t[j][c] += ni * t[i][c];
                }
                any = true;
            }
        }
        let mut basis = [[0i32; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                basis[r][c] = (0..3).map(|k| t[r][k].wrapping_mul(self.basis[k][c])).fold(0i32, i32::wrapping_add);
            }
        }
        any.then(|| (Self { h, h0: self.h0, f: self.f, flips: self.flips + 1, basis }, t))
    }
}

/// det h, as h_1·h_2·h_3 for a box (the order a diagonal-only kernel used).
fn volume_of(h: &Mat3) -> f64 {
    if mat3::is_diagonal(h) {
        h[0][0] * h[1][1] * h[2][2]
    } else {
        mat3::det(h)
    }
}

/// See [`Cell::widths`].
fn widths_of(h: &Mat3) -> [f64; 3] {
    if mat3::is_diagonal(h) {
        return [h[0][0], h[1][1], h[2][2]];
    }
    let v = mat3::det(h);
    let a = [mat3::column(h, 0), mat3::column(h, 1), mat3::column(h, 2)];
    let mut w = [0.0; 3];
    for k in 0..3 {
        let c = mat3::cross(a[(k + 1) % 3], a[(k + 2) % 3]);
        w[k] = v / crate::math::sqrt64(mat3::dot(c, c));
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rate(r: [f64; 3]) -> Mat3 {
        mat3::diag(r.map(|x| -x))
    }

    #[test]
    fn log_strain_is_exact_and_compression_positive() {
        let mut c = Cell::new([10.0, 10.0, 10.0]).unwrap();
        // 1000 steps at 1e-3 per T0 with dt = 0.5 on z: ε_a = 0.5 (each step's exp is correctly
        // rounded to 1 ulp; 1000 roundings: ≤ 1000·ε relative in h)
        for _ in 0..1000 {
            c = c.advanced(&rate([0.0, 0.0, 1e-3]), 0.5);
        }
        let e = c.strain();
        assert!((e[2] - 0.5).abs() < 2e3 * f64::EPSILON);
        assert!(e[0] == 0.0 && e[1] == 0.0);
        assert!((c.volumetric_strain() - 0.5).abs() < 2e3 * f64::EPSILON);
        assert!(c.h[2][2] < 10.0);
        assert!(c.is_orthorhombic());
    }

    #[test]
    fn constant_volume_keeps_volume() {
        let mut c = Cell::new([8.0, 9.0, 10.0]).unwrap();
        let ctl = crate::CellControl::constant_volume(1e-3);
        let rates = ctl.axes.map(|a| match a {
            crate::AxisControl::Rate(r) => r,
            _ => unreachable!(),
        });
        for _ in 0..1000 {
            c = c.advanced(&rate(rates), 0.5);
        }
        assert!(c.volumetric_strain().abs() < 1e4 * f64::EPSILON);
        assert!((c.strain()[2] - 0.5).abs() < 2e3 * f64::EPSILON);
    }

    #[test]
    fn simple_shear_flips_and_keeps_the_lattice() {
        // v_x = γ̇·y: γ_xy grows by exactly γ̇·Δt̃ a step; the cell flips past 0.51 of a side
        let mut c = Cell::new([10.0, 10.0, 10.0]).unwrap();
        let l = [[0.0, 1e-3, 0.0], [0.0; 3], [0.0; 3]];
        let mut flips = 0;
        for _ in 0..2000 {
            c = c.advanced(&l, 1.0);
            if let Some((r, t)) = c.reduced(FLIP_TILT) {
                // the same lattice: h·s = h'·(T·s) for any s
                let s = [0.3, 0.7, 0.2];
                let ts = [0, 1, 2].map(|k| (0..3).map(|m| f64::from(t[k][m]) * s[m]).sum::<f64>());
                let (x, y) = (mat3::apply(&c.h, s), mat3::apply(&r.h, ts));
                for k in 0..3 {
                    assert!((x[k] - y[k]).abs() < 1e-13, "{x:?} {y:?}");
                }
                assert!(mat3::column(&r.h, 1)[0].abs() <= 0.5 * 10.0);
                c = r;
                flips += 1;
            }
        }
        // γ = 2 over a side of 10: the tilt passes 0.51 at γ = 0.51, 1.51; each flip takes
        // b ← b − a, so s_x ← s_x + s_y, twice
        assert_eq!(flips, 2);
        assert_eq!(c.basis, [[1, 2, 0], [0, 1, 0], [0, 0, 1]]);
        assert!((c.shear_strain()[2] - 2.0).abs() < 1e-12);
        assert!(c.strain().iter().all(|e| e.abs() < 1e-15));
        assert!(c.volumetric_strain().abs() < 1e-14);
        let w = c.widths();
        assert!(w[0] > 0.89 * 10.0 && (w[1] - 10.0).abs() < 1e-12, "{w:?}");
    }

    #[test]
    fn rejects_bad_sides() {
        assert_eq!(Cell::new([1.0, 0.0, 1.0]), Err(ConfigError::NonPositive("cell")));
        assert_eq!(Cell::new([1.0, f64::INFINITY, 1.0]), Err(ConfigError::NonFinite("cell")));
        let left = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        assert_eq!(Cell::from_matrix(left), Err(ConfigError::NonPositive("cell")));
    }
}
