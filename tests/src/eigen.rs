//! A dense symmetric eigenvalue solver (cyclic Jacobi rotations) for the tests: small,
//! independent of the kernel, accurate to a few ulp of the largest eigenvalue; and a test of
//! positive definiteness by one LDLᵀ factorisation, for the checks that need only to know on
//! which side of a value the largest eigenvalue lies.

/// Eigenvalues of the symmetric `n×n` matrix `a` (row-major), in no particular order.
pub fn symmetric_eigenvalues(mut a: Vec<f64>, n: usize) -> Vec<f64> {
    assert_eq!(a.len(), n * n);
    for _sweep in 0..100 {
        let mut off = 0.0;
        for p in 0..n {
            for q in p + 1..n {
                off += a[p * n + q] * a[p * n + q];
            }
        }
        let scale: f64 = (0..n).map(|i| a[i * n + i] * a[i * n + i]).sum::<f64>().max(1e-300);
        if off <= 1e-30 * scale {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let (app, aqq) = (a[p * n + p], a[q * n + q]);
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n).map(|i| a[i * n + i]).collect()
}

/// Whether the symmetric `n×n` matrix `a` (row-major) is positive definite: every pivot of its
/// LDLᵀ factorisation without pivoting is positive (Sylvester's criterion, the leading minors
/// being the products of the pivots). Stable without pivoting for a positive definite matrix;
/// an indefinite one meets a non-positive pivot at the first leading minor that is.
pub fn positive_definite(mut a: Vec<f64>, n: usize) -> bool {
    assert_eq!(a.len(), n * n);
    for k in 0..n {
        let d = a[k * n + k];
        if d <= 0.0 || d.is_nan() {
            return false;
        }
        for i in k + 1..n {
            let l = a[i * n + k] / d;
            if l == 0.0 {
                continue;
            }
            for j in k + 1..=i {
                a[i * n + j] -= l * a[j * n + k];
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_spectrum() {
        // the path graph Laplacian of 3 nodes: eigenvalues 0, 1, 3
        let a = vec![1.0, -1.0, 0.0, -1.0, 2.0, -1.0, 0.0, -1.0, 1.0];
        let mut e = symmetric_eigenvalues(a, 3);
        e.sort_by(f64::total_cmp);
        for (x, y) in e.iter().zip([0.0, 1.0, 3.0]) {
            assert!((x - y).abs() < 1e-12, "{e:?}");
        }
    }

    #[test]
    fn definiteness_on_either_side_of_the_largest_eigenvalue() {
        // ω²·I − A for the same Laplacian: positive definite iff ω² > 3
        let shifted = |w2: f64| {
            let a = [1.0, -1.0, 0.0, -1.0, 2.0, -1.0, 0.0, -1.0, 1.0];
            (0..9).map(|k| if k % 4 == 0 { w2 - a[k] } else { -a[k] }).collect::<Vec<f64>>()
        };
        assert!(positive_definite(shifted(3.0 * (1.0 + 1e-12)), 3));
        assert!(!positive_definite(shifted(3.0 * (1.0 - 1e-12)), 3));
        assert!(!positive_definite(shifted(0.5), 3));
    }
}
