//! The homogenised contact stiffness of a packing (docs/PHYSICS.md §5, "The cell's tangent"):
//! the stress increment of an affine strain increment, every contact's springs following the
//! mean deformation.
//!
//! A contact with branch d = |d|·n (from i to j), normal stiffness k_n and tangential stiffness
//! k_t, displaced affinely by Δu = Δε·d, changes its force by
//! Δf = k_n·(n·Δu)·n + k_t·(Δu − (n·Δu)·n); with σ = (1/V)·Σ f ⊗ d and both σ and ε
//! symmetric,
//!
//! ```text
//! C_ijkl = (1/V)·Σ_c |d|²·[(k_n − k_t)·n_i·n_j·n_k·n_l
//!                          + k_t/4·(δ_ik·n_j·n_l + δ_il·n_j·n_k + δ_jk·n_i·n_l + δ_jl·n_i·n_k)],
//! ```
//!
//! with the major and both minor symmetries. In Voigt form (xx, yy, zz, yz, xz, xy; engineering
//! shear strains γ_ij = 2ε_ij) σ_I = Σ_J C_IJ·ε_J with C_IJ = C_ijkl. Its diagonal terms are the
//! servo's affine moduli ([`crate::affine_modulus_term`], [`crate::affine_shear_modulus_term`]).
//! For an FCC lattice of cube side a with equal springs, C_11 = 2·(k_n + k_t)/a,
//! C_12 = (k_n − k_t)/a, C_44 = (k_n + k_t)/a. The affine stiffness is an upper bound of the
//! relaxed one (the particles do not follow the mean field), and sliding contacts are counted
//! with their elastic k_t: it is the elastic tangent of the contacts as they are (Yade's
//! `getStressAndTangent`), not the consistent tangent of the packing.

/// The Voigt pairs (i, j) of components 0–5: xx, yy, zz, yz, xz, xy.
pub const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// Adds one contact's part of V·C (Voigt) to `c`: branch `d` (L0), stiffnesses `k_n`, `k_t`
/// (E·L0). Units of E·L0³; divide the sum by the cell volume.
pub fn add_contact(c: &mut [[f64; 6]; 6], d: [f64; 3], k_n: f64, k_t: f64) {
    let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if d2 <= 0.0 {
        return;
    }
    let len = libm::sqrt(d2);
    let n = [d[0] / len, d[1] / len, d[2] / len];
    let delta = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
    for (row, &(i, j)) in c.iter_mut().zip(VOIGT.iter()) {
        for (slot, &(k, l)) in row.iter_mut().zip(VOIGT.iter()) {
            let nnnn = n[i] * n[j] * n[k] * n[l];
            let sym = delta(i, k) * n[j] * n[l]
                + delta(i, l) * n[j] * n[k]
                + delta(j, k) * n[i] * n[l]
                + delta(j, l) * n[i] * n[k];
            *slot += d2 * ((k_n - k_t) * nnnn + 0.25 * k_t * sym);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The twelve FCC neighbour directions of a cube of side `a` (half the face diagonals).
    fn fcc_branches(a: f64) -> [[f64; 3]; 12] {
        let h = 0.5 * a;
        let mut out = [[0.0; 3]; 12];
        let mut k = 0;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            for (sp, sq) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                out[k][p] = sp * h;
                out[k][q] = sq * h;
                k += 1;
            }
        }
        out
    }

    #[test]
    fn an_fcc_lattice_has_the_analytic_cubic_stiffness() {
        // 4 spheres per cube, 12 contacts each, each contact shared: 24 contacts per cube
        let (a, k_n, k_t) = (2.0_f64.sqrt() * 1.0, 3.0, 1.7);
        let mut c = [[0.0; 6]; 6];
        for _sphere in 0..4 {
            for d in fcc_branches(a) {
                add_contact(&mut c, d, 0.5 * k_n, 0.5 * k_t); // each contact seen from both ends
            }
        }
        let v = a * a * a;
        let c = c.map(|r| r.map(|x| x / v));
        let (c11, c12, c44) = (2.0 * (k_n + k_t) / a, (k_n - k_t) / a, (k_n + k_t) / a);
        let tol = 1e-14 * c11;
        for i in 0..3 {
            assert!((c[i][i] - c11).abs() < tol, "C{i}{i} = {}", c[i][i]);
            assert!((c[i + 3][i + 3] - c44).abs() < tol, "C44 = {}", c[i + 3][i + 3]);
            for j in 0..3 {
                if i != j {
                    assert!((c[i][j] - c12).abs() < tol, "C12 = {}", c[i][j]);
                }
                assert!(c[i][j + 3].abs() < tol && c[i + 3][j].abs() < tol, "normal-shear coupling");
            }
        }
        for i in 0..6 {
            for j in 0..6 {
                assert!((c[i][j] - c[j][i]).abs() < tol, "major symmetry");
            }
        }
    }

    #[test]
    fn its_diagonal_is_the_servos_affine_moduli() {
        let d = [0.3, -0.7, 1.1];
        let (k_n, k_t) = (2.5, 0.9);
        let mut c = [[0.0; 6]; 6];
        add_contact(&mut c, d, k_n, k_t);
        let d2 = d.iter().map(|x| x * x).sum::<f64>();
        let n = d.map(|x| x / libm::sqrt(d2));
        for k in 0..3 {
            let want = crate::affine_modulus_term(d2, n[k], k_n, k_t);
            assert!((c[k][k] - want).abs() < 1e-14 * want.abs().max(1.0));
        }
        for (s, &(i, j)) in VOIGT.iter().enumerate().skip(3) {
            // σ_ij per tensor strain ε_ij = ε_ji = e is 2·C_ijij (the Voigt γ is 2e)
            let want = crate::affine_shear_modulus_term(d2, n[i], n[j], k_n, k_t);
            assert!((2.0 * c[s][s] - want).abs() < 1e-14 * want.abs().max(1.0));
        }
    }
}
