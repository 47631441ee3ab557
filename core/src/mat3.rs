//! 3×3 matrices in `f64` for the cell (docs/PHYSICS.md §5): rows of columns, `m[r][c]`, so
//! that `m·x` is `Σ_c m[r][c]·x[c]`. The cell matrix h has the cell vectors as its columns.

/// A 3×3 matrix, `m[row][column]`.
pub type Mat3 = [[f64; 3]; 3];

/// The identity.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The diagonal matrix of `d`.
pub const fn diag(d: [f64; 3]) -> Mat3 {
    [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]
}

/// `true` when every off-diagonal entry is zero.
pub fn is_diagonal(m: &Mat3) -> bool {
    m[0][1] == 0.0 && m[0][2] == 0.0 && m[1][0] == 0.0 && m[1][2] == 0.0 && m[2][0] == 0.0 && m[2][1] == 0.0
}

/// a·b
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    m
}

/// m·x
pub fn apply(m: &Mat3, x: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * x[0] + m[0][1] * x[1] + m[0][2] * x[2],
        m[1][0] * x[0] + m[1][1] * x[1] + m[1][2] * x[2],
        m[2][0] * x[0] + m[2][1] * x[1] + m[2][2] * x[2],
    ]
}

/// mᵀ
pub fn transpose(m: &Mat3) -> Mat3 {
    [[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]]
}

/// Column c (a cell vector).
pub fn column(m: &Mat3, c: usize) -> [f64; 3] {
    [m[0][c], m[1][c], m[2][c]]
}

/// a × b
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// a·b
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// det m (the triple product of the columns).
pub fn det(m: &Mat3) -> f64 {
    dot(column(m, 0), cross(column(m, 1), column(m, 2)))
}

/// m⁻¹ by the adjugate (`None` when det m is 0 or not finite).
pub fn inverse(m: &Mat3) -> Option<Mat3> {
    let d = det(m);
    if !(d.is_finite() && d != 0.0) {
        return None;
    }
    let (a, b, c) = (column(m, 0), column(m, 1), column(m, 2));
    // the rows of the inverse are (b×c, c×a, a×b)/det
    let rows = [cross(b, c), cross(c, a), cross(a, b)];
    Some(rows.map(|r| r.map(|x| x / d)))
}

/// Frobenius norm √Σ m_rc².
pub fn frobenius(m: &Mat3) -> f64 {
    let mut s = 0.0;
    for row in m {
        for x in row {
            s += x * x;
        }
    }
    crate::math::sqrt64(s)
}

/// a − b
pub fn sub(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = *a;
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] -= b[r][c];
        }
    }
    m
}

/// exp(x) for a small x (‖x‖_F ≤ 0.03, which the cell's per-step strain limit guarantees):
/// the Taylor series to the 10th power, summed by Horner's rule. The remainder is below
/// ‖x‖¹¹/11! < 1e-23, far under the round-off of the sum (a few ulps). For an antisymmetric x
/// (a rotation) the result is orthogonal to the same round-off.
pub fn exp_small(x: &Mat3) -> Mat3 {
    let mut m = IDENTITY;
    for k in (1..=10).rev() {
        // m ← I + x·m/k
        let xm = mul(x, &m);
        let inv = 1.0 / k as f64;
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] = IDENTITY[r][c] + xm[r][c] * inv;
            }
        }
    }
    m
}

/// The eigenvalues of a symmetric matrix, largest first, with the unit eigenvector of the
/// largest (cyclic Jacobi rotations to round-off; `s` is read as symmetric from its upper
/// triangle).
pub fn symmetric_eigen(s: &Mat3) -> ([f64; 3], [f64; 3]) {
    let mut a = *s;
    for r in 0..3 {
        for c in 0..r {
            a[r][c] = a[c][r];
        }
    }
    let mut v = IDENTITY;
    for _sweep in 0..32 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        let scale = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2] + off;
        if off <= 1e-32 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // the rotation that zeroes a[p][q] (Numerical Recipes' stable form)
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
            let t = sign / (theta.abs() + crate::math::sqrt64(theta * theta + 1.0));
            let c = 1.0 / crate::math::sqrt64(t * t + 1.0);
            let sn = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - sn * akq;
                a[k][q] = sn * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - sn * aqk;
                a[q][k] = sn * apk + c * aqk;
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - sn * vq;
                row[q] = sn * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    let e = [a[0][0], a[1][1], a[2][2]];
    order.sort_unstable_by(|&i, &j| e[j].partial_cmp(&e[i]).unwrap_or(core::cmp::Ordering::Equal));
    let major = [v[0][order[0]], v[1][order[0]], v[2][order[0]]];
    ([e[order[0]], e[order[1]], e[order[2]]], major)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat3, b: &Mat3, tol: f64) -> bool {
        (0..3).all(|r| (0..3).all(|c| (a[r][c] - b[r][c]).abs() <= tol))
    }

    #[test]
    fn inverse_and_det() {
        let m = [[2.0, 0.3, -0.1], [0.0, 1.5, 0.2], [0.1, 0.0, 3.0]];
        let inv = inverse(&m).unwrap();
        assert!(close(&mul(&m, &inv), &IDENTITY, 1e-15));
        assert!((det(&m) * det(&inv) - 1.0).abs() < 1e-15);
        assert_eq!(inverse(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]), None);
    }

    #[test]
    fn exp_of_a_spin_is_a_rotation() {
        // W for a spin w about z: exp(W) is the rotation by |w| (Rodrigues), orthogonal
        let w = 0.02;
        let x = [[0.0, -w, 0.0], [w, 0.0, 0.0], [0.0, 0.0, 0.0]];
        let r = exp_small(&x);
        let expect = [[libm::cos(w), -libm::sin(w), 0.0], [libm::sin(w), libm::cos(w), 0.0], [0.0, 0.0, 1.0]];
        assert!(close(&r, &expect, 2.0 * f64::EPSILON));
        assert!(close(&mul(&r, &transpose(&r)), &IDENTITY, 2.0 * f64::EPSILON));
        // a diagonal rate: exp of each entry
        let e = exp_small(&diag([0.01, -0.02, 0.0]));
        assert!(close(&e, &diag([libm::exp(0.01), libm::exp(-0.02), 1.0]), 2.0 * f64::EPSILON));
        // simple shear: I + x exactly (x² = 0)
        let s = exp_small(&[[0.0, 0.01, 0.0], [0.0; 3], [0.0; 3]]);
        assert_eq!(s, [[1.0, 0.01, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    }

    #[test]
    fn eigen_of_a_rotated_diagonal() {
        let a = 0.3f64;
        let r = [[libm::cos(a), -libm::sin(a), 0.0], [libm::sin(a), libm::cos(a), 0.0], [0.0, 0.0, 1.0]];
        let s = mul(&mul(&r, &diag([1.0, 3.0, 2.0])), &transpose(&r));
        let (e, v) = symmetric_eigen(&s);
        for (x, y) in e.iter().zip([3.0, 2.0, 1.0]) {
            assert!((x - y).abs() < 1e-14, "{e:?}");
        }
        // the major direction is r·e_y, up to sign
        let ey = column(&r, 1);
        assert!((dot(v, ey).abs() - 1.0).abs() < 1e-14);
    }
}
