//! Rolling resistance of one contact: the elastic–plastic spring of Ai et al. (2011), model
//! type C without its viscous dashpot (LIGGGHTS `epsd2`), docs/PHYSICS.md §4.
//!
//! For spheres i, j with unit normal n (from i to j), R* = R_i·R_j/(R_i + R_j), normal force
//! F_n and normal stiffness k_n (all in units of L0 and E), and the rolling friction coefficient
//! μ_r of the material:
//! - the relative rolling rotation over a step is Δθ_r = P·(ω_i − ω_j)·Δt̃, P = I − nnᵀ: the
//!   part of the spins' difference in the tangent plane (twisting about n is not resisted);
//! - the rolling stiffness is k_r = 2.25·k_n·μ_r²·R*² (Iwashita & Oda 1998, as Ai et al.);
//! - the stored rolling torque M_r (the torque on i; −M_r on j) is rotated into the current
//!   tangent plane, its magnitude kept, then M_r ← M_r − k_r·Δθ_r;
//! - it is capped at |M_r| ≤ μ_r·R*·F_n: beyond it M_r is scaled back to the cap (the spheres
//!   roll on at a constant resisting torque) and the work μ_r·R*·F_n·(|M_trial| − cap)/k_r is
//!   dissipated;
//! - the spring stores |M_r|²/(2·k_r). Because k_r ∝ √δ changes with the overlap while M_r is
//!   carried over, the stored energy changes by U·Δk_r/k_r without work, as the Mindlin
//!   spring's does: the kernel books that term with the Mindlin term.
//!
//! The torque does no work on the relative translation, so forces, the stress and the servo are
//! unchanged; the rotational stiffness it adds enters the rigorous stability bound
//! ([`crate::stability`]). With μ_r = 0 (the default) nothing of this is computed or stored.

use crate::hertz_mindlin::{capped, turned_into_plane, ContactLaw, Normal};
use crate::{Backend, Real, Vec3};

/// 2.25·μ_r², the factor of k_r = 2.25·μ_r²·R*²·k_n (from the material's μ_r, in f64).
pub fn stiffness_factor(rolling_friction: f64) -> f64 {
    2.25 * rolling_friction * rolling_friction
}

/// k_r = (2.25·μ_r²)·R*²·k_n (units of E·L0³) from `factor` = [`stiffness_factor`], in any
/// precision (the kernel's for the torque, f64 for the energy measures): the one home of the
/// formula.
#[inline(always)]
pub fn rolling_stiffness<T: Real>(factor: T, r_star: T, k_n: T) -> T {
    factor * r_star * r_star * k_n
}

/// Elastic energy of the rolling spring, |M_r|²/(2·k_r) (units of E·L0³), in f64; 0 when k_r = 0.
#[inline(always)]
pub fn rolling_energy<R: Real>(law: &ContactLaw<R>, nc: &Normal<R>, r_star: R, m_r: Vec3<R>) -> f64 {
    let k_r = rolling_stiffness(law.rolling_factor.to_f64(), r_star.to_f64(), nc.k_n.to_f64());
    if k_r > 0.0 {
        m_r.norm2().to_f64() / (2.0 * k_r)
    } else {
        0.0
    }
}

/// Result of the rolling update of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rolling<R> {
    /// the new rolling torque on i (−it on j)
    pub m_r: Vec3<R>,
    /// k_r = 2.25·k_n·μ_r²·R*²
    pub k_r: R,
    /// work dissipated by rolling at the cap over the step (≥ 0)
    pub loss: R,
    /// `true` when the cap μ_r·R*·F_n was active
    pub capped: bool,
}

/// Rotates `m_old` into the plane normal to `n` (keeping its magnitude), adds −k_r·`dtheta`,
/// and caps the result at μ_r·R*·F_n. `dtheta` must already be tangential (P·(ω_i − ω_j)·Δt̃).
#[inline(always)]
pub fn rolling<R: Real, B: Backend<R>>(
    law: &ContactLaw<R>,
    nc: &Normal<R>,
    r_star: R,
    m_old: Vec3<R>,
    dtheta: Vec3<R>,
) -> Rolling<R> {
    let k_r = rolling_stiffness(law.rolling_factor, r_star, nc.k_n);
    let trial = turned_into_plane::<R, B>(m_old, nc.n) - dtheta * k_r;
    let (m_r, loss, capped) = capped::<R, B>(trial, law.rolling_friction * r_star * nc.f_n, k_r);
    Rolling { m_r, k_r, loss, capped }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hertz_mindlin::normal;
    use crate::{Libm, Material};

    fn law(mu_r: f64) -> ContactLaw<f64> {
        ContactLaw::new(&Material { rolling_friction: mu_r, ..Material::default() })
    }

    /// A pair held at a fixed overlap, sphere i turned step by step about an axis in the tangent
    /// plane: the torque is −k_r·θ while k_r·θ < μ_r·R*·F_n, then constant at the cap, and the
    /// loss is the work beyond the spring's (a rigid–plastic torque–rotation curve).
    #[test]
    fn torque_is_minus_k_r_theta_up_to_the_cap_then_constant() {
        // (μ_r, R_i, R_j, δ)
        for (mu_r, ri, rj, delta) in [(0.1, 0.5, 0.5, 1e-3), (0.05, 0.5, 0.75, 1e-2), (0.3, 1.0, 0.5, 2e-3)] {
            let l = law(mu_r);
            let d = Vec3::new(0.0, 0.0, ri + rj - delta);
            let nc = normal::<f64, Libm>(&l, d, d.norm2(), ri, rj).unwrap();
            let r_star = ri * rj / (ri + rj);
            let k_r = 2.25 * mu_r * mu_r * r_star * r_star * nc.k_n;
            let cap = mu_r * r_star * nc.f_n;
            let theta_y = cap / k_r; // the rotation at which the cap is reached
            let steps = 400;
            let dtheta = Vec3::new(0.0, 2.0 * theta_y / steps as f64, 0.0);
            let (mut m, mut theta, mut lost) = (Vec3::ZERO, 0.0, 0.0);
            let mut capped_at = None;
            for k in 0..steps {
                let r = rolling::<f64, Libm>(&l, &nc, r_star, m, dtheta);
                assert!(((r.k_r - k_r) / k_r).abs() < 1e-14);
                theta += dtheta.y;
                lost += r.loss;
                m = r.m_r;
                assert_eq!((m.x, m.z), (0.0, 0.0));
                if theta < theta_y * (1.0 - 1e-9) {
                    // elastic: −k_r·θ, to the round-off of θ summed over the steps
                    assert!(!r.capped, "{mu_r}: capped at θ/θ_y = {}", theta / theta_y);
                    assert!((m.y + k_r * theta).abs() < 1e-12 * k_r * theta_y, "{mu_r}: step {k}");
                } else if theta > theta_y * (1.0 + 1e-9) {
                    capped_at.get_or_insert(k);
                    assert!(r.capped);
                    assert!((m.y + cap).abs() < 4.0 * f64::EPSILON * cap, "at the cap, resisting");
                }
            }
            assert!(capped_at.is_some());
            // plastic work: the cap times the rotation beyond θ_y, exactly (each capped step's
            // trial exceeds the cap by k_r·Δθ, dissipating cap·Δθ)
            let expect = cap * (theta - theta_y);
            assert!((lost - expect).abs() < 1e-9 * expect, "{mu_r}: loss {lost} vs {expect}");
            // turning back unloads elastically from the cap
            let r = rolling::<f64, Libm>(&l, &nc, r_star, m, dtheta * -1.0);
            assert!(!r.capped && (r.m_r.y - (-cap + k_r * dtheta.y)).abs() < 1e-12 * cap);
        }
    }

    #[test]
    fn stored_torque_is_turned_into_the_tangent_plane_keeping_its_magnitude() {
        let l = law(0.1);
        let d = Vec3::new(0.9, 0.3, 0.1);
        let nc = normal::<f64, Libm>(&l, d, d.norm2(), 0.5, 0.5).unwrap();
        let old = Vec3::new(0.0, 1e-9, 2e-9);
        let r = rolling::<f64, Libm>(&l, &nc, 0.25, old, Vec3::ZERO);
        assert!(r.m_r.dot(nc.n).abs() < 1e-22);
        assert!((r.m_r.norm2().sqrt() - old.norm2().sqrt()).abs() < 1e-22);
        // and its energy is |M|²/(2 k_r)
        let e = rolling_energy(&l, &nc, 0.25, r.m_r);
        assert!((e - r.m_r.norm2() / (2.0 * r.k_r)).abs() <= 1e-15 * e);
    }

    #[test]
    fn no_rolling_friction_no_torque() {
        let l = law(0.0);
        let d = Vec3::new(0.99, 0.0, 0.0);
        let nc = normal::<f64, Libm>(&l, d, d.norm2(), 0.5, 0.5).unwrap();
        let r = rolling::<f64, Libm>(&l, &nc, 0.25, Vec3::ZERO, Vec3::new(0.0, 1e-3, 0.0));
        assert_eq!((r.m_r, r.k_r, r.loss), (Vec3::ZERO, 0.0, 0.0));
    }
}
