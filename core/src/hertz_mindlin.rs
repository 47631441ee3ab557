//! The simplified Hertz–Mindlin contact law for one pair (docs/PHYSICS.md §4, paper ref. \[9\]).
//!
//! For spheres i, j with radii R_i, R_j, branch vector d from i to j (minimum image) and unit
//! normal n = d/|d|, all in units of L0 and E:
//! - R* = R_i·R_j/(R_i + R_j), overlap δ = R_i + R_j − |d| (contact when δ > 0);
//! - normal force F_n = 4/3·E*·√R*·δ^{3/2}, tangent stiffness k_n = 2·E*·√(R*·δ);
//! - tangential stiffness k_t = 8·G*·√(R*·δ); the stored tangential force F_t (the force on i)
//!   is rotated into the current tangent plane (magnitude kept), then incremented by
//!   k_t·Δu_t where Δu_t is the tangential displacement of j's surface relative to i's at the
//!   contact point over the step (translation, spin and the affine flow across images);
//! - Coulomb: |F_t| ≤ μ·F_n; beyond it F_t is scaled back (sliding) and the work
//!   μF_n·(|F_trial| − μF_n)/k_t is dissipated by friction;
//! - torque on i: (R_i − δ/2)·n × F_t, on j: (R_j − δ/2)·n × F_t;
//! - elastic energy 8/15·E*·√R*·δ^{5/2} = 2/5·F_n·δ (normal) + |F_t|²/(2k_t) (tangential).
//!
//! Coincident centres (|d|² = 0) take the fixed normal n = +x (never NaN).
//!
//! The centre distance |d| always uses the correctly rounded square root, whatever the
//! backend: an approximate |d| would move the overlap by ≈ 5 % of a diameter, 10–100 times
//! the overlaps of a stressed packing. The backend's root serves √(R*·δ) and |F_t|.

use crate::{Backend, Real, Vec3};

/// The per-pair constants of the law, in the kernel's precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw<R> {
    /// E* (units of E)
    pub e_star: R,
    /// G* (units of E)
    pub g_star: R,
    /// μ
    pub friction: R,
    /// μ_r, the rolling friction coefficient ([`crate::rolling`])
    pub rolling_friction: R,
    /// 2.25·μ_r², the factor of the rolling stiffness ([`crate::rolling::stiffness_factor`])
    pub rolling_factor: R,
    /// η, the dashpots' factor of √(k·m*) from the restitution ([`crate::dashpot`]; 0: none)
    pub damping: R,
    /// √(k_t/k_n) = √(4G*/E*): c_t = c_n·√(k_t/k_n)
    pub tangential_damping: R,
}

impl<R: Real> ContactLaw<R> {
    /// From a validated material.
    pub fn new(m: &crate::Material) -> Self {
        Self {
            e_star: R::from_f64(m.e_star()),
            g_star: R::from_f64(m.g_star()),
            friction: R::from_f64(m.friction),
            rolling_friction: R::from_f64(m.rolling_friction),
            rolling_factor: R::from_f64(crate::rolling::stiffness_factor(m.rolling_friction)),
            damping: R::from_f64(crate::dashpot::damping_factor(m.restitution)),
            tangential_damping: R::from_f64(crate::math::sqrt64(m.stiffness_ratio())),
        }
    }

    /// Normal stiffness k_n = dF_n/dδ = 2·E*·√(R*·δ) (units of E·L0), from `sr` = √(R*·δ).
    #[inline(always)]
    pub fn k_n(&self, sr: R) -> R {
        R::TWO * self.e_star * sr
    }

    /// `true` when the contacts have dashpots (η > 0).
    #[inline(always)]
    pub fn damped(&self) -> bool {
        self.damping > R::ZERO
    }

    /// Tangential (Mindlin) stiffness k_t = 8·G*·√(R*·δ) (units of E·L0), from `sr` = √(R*·δ).
    #[inline(always)]
    pub fn k_t(&self, sr: R) -> R {
        mindlin_stiffness(self.g_star, sr)
    }
}

/// k_t = 8·G*·√(R*·δ) in any precision `T` (the kernel's for the force, f64 for the energy
/// measures): the one home of the formula.
#[inline(always)]
pub fn mindlin_stiffness<T: Real>(g_star: T, sr: T) -> T {
    T::from_f64(8.0) * g_star * sr
}

/// Elastic energy stored in one contact (units of E·L0³), in f64, as its normal and
/// tangential parts: 2/5·F_n·δ (= 8/15·E*·√R*·δ^{5/2}) and |F_t|²/(2·k_t) (0 when k_t = 0).
/// Two parts, so that a sum over contacts adds them one after the other.
#[inline(always)]
pub fn elastic_energy<R: Real>(law: &ContactLaw<R>, nc: &Normal<R>, f_t: Vec3<R>) -> [f64; 2] {
    let k_t = mindlin_stiffness(law.g_star.to_f64(), nc.sr.to_f64());
    let normal = 0.4 * nc.f_n.to_f64() * nc.delta.to_f64();
    let tangential = if k_t > 0.0 { f_t.norm2().to_f64() / (2.0 * k_t) } else { 0.0 };
    [normal, tangential]
}

/// The normal part of a contact: geometry, force and stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normal<R> {
    /// unit normal from i to j
    pub n: Vec3<R>,
    /// centre distance |d|
    pub dist: R,
    /// overlap δ > 0
    pub delta: R,
    /// √(R*·δ)
    pub sr: R,
    /// F_n ≥ 0 (repulsive magnitude)
    pub f_n: R,
    /// k_n = 2·E*·√(R*·δ)
    pub k_n: R,
}

/// Normal contact between spheres of radii `ri`, `rj` at branch `d` (|d|² = `dist2`), or `None`
/// when they do not overlap.
#[inline(always)]
pub fn normal<R: Real, B: Backend<R>>(law: &ContactLaw<R>, d: Vec3<R>, dist2: R, ri: R, rj: R) -> Option<Normal<R>> {
    let rsum = ri + rj;
    if dist2 >= rsum * rsum {
        return None;
    }
    let (n, dist) = if dist2 > R::ZERO {
        let dist = dist2.sqrt_exact();
        (d * (R::ONE / dist), dist)
    } else {
        (Vec3::new(R::ONE, R::ZERO, R::ZERO), R::ZERO)
    };
    let delta = rsum - dist;
    if delta <= R::ZERO {
        return None;
    }
    let r_star = ri * rj / rsum;
    let sr = B::sqrt(r_star * delta);
    let k_n = law.k_n(sr);
    // F_n = 4/3 E* √R* δ^{3/2} = (2/3) k_n δ
    let f_n = k_n * delta * R::from_f64(2.0 / 3.0);
    Some(Normal { n, dist, delta, sr, f_n, k_n })
}

/// Result of the tangential update of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tangential<R> {
    /// new tangential force on i
    pub f_t: Vec3<R>,
    /// k_t = 8·G*·√(R*·δ)
    pub k_t: R,
    /// work dissipated by sliding over the step (≥ 0)
    pub friction_loss: R,
    /// `true` when the Coulomb cap was active
    pub sliding: bool,
}

/// Rotates `f_old` into the plane normal to `n` (keeping its magnitude), adds `k_t·du_t`,
/// and caps the result at μ·F_n. `du_t` must already be tangential.
#[inline(always)]
pub fn tangential<R: Real, B: Backend<R>>(
    law: &ContactLaw<R>,
    nc: &Normal<R>,
    f_old: Vec3<R>,
    du_t: Vec3<R>,
) -> Tangential<R> {
    let k_t = law.k_t(nc.sr);
    let trial = turned_into_plane::<R, B>(f_old, nc.n) + du_t * k_t;
    let (f_t, friction_loss, sliding) = capped::<R, B>(trial, law.friction * nc.f_n, k_t);
    Tangential { f_t, k_t, friction_loss, sliding }
}

/// A stored spring vector (a tangential force, a rolling torque) turned into the plane normal
/// to `n`, its magnitude kept: `v − (v·n)·n` scaled back to |v| (zero when v is along n; `v`
/// itself when zero). The one home of the rotation of a contact's history.
#[inline(always)]
pub fn turned_into_plane<R: Real, B: Backend<R>>(v: Vec3<R>, n: Vec3<R>) -> Vec3<R> {
    let old2 = v.norm2();
    if old2 > R::ZERO {
        let proj = v - n * v.dot(n);
        let p2 = proj.norm2();
        if p2 > R::ZERO {
            proj * B::sqrt(old2 / p2)
        } else {
            Vec3::ZERO
        }
    } else {
        v
    }
}

/// The plastic cap of an incremental spring of stiffness `k`: a `trial` longer than `cap` is
/// scaled back to it and the work cap·(|trial| − cap)/k is dissipated. Returns the capped
/// vector, that work (0 below the cap) and whether the cap was active.
#[inline(always)]
pub fn capped<R: Real, B: Backend<R>>(trial: Vec3<R>, cap: R, k: R) -> (Vec3<R>, R, bool) {
    let t2 = trial.norm2();
    if t2 > cap * cap {
        let mag = B::sqrt(t2);
        let scale = if mag > R::ZERO { cap / mag } else { R::ZERO };
        let loss = if k > R::ZERO { cap * (mag - cap).max(R::ZERO) / k } else { R::ZERO };
        (trial * scale, loss, true)
    } else {
        (trial, R::ZERO, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Libm, Material};

    fn law() -> ContactLaw<f64> {
        ContactLaw::new(&Material::default())
    }

    #[test]
    fn hertz_force_and_stiffness_table() {
        // (ri, rj, delta): F_n = 4/3 E* sqrt(R*) delta^1.5, k_n = dF_n/ddelta = 2 E* sqrt(R* delta)
        let l = law();
        let es = 1.0 / 1.82;
        for (ri, rj, delta) in [(0.5, 0.5, 1e-3), (0.5, 0.75, 1e-2), (1.0, 0.5, 0.1), (0.5, 0.5, 1e-6)] {
            let d = Vec3::new(ri + rj - delta, 0.0, 0.0);
            let c = normal::<f64, Libm>(&l, d, d.norm2(), ri, rj).unwrap();
            let rs: f64 = ri * rj / (ri + rj);
            let fn_exact = 4.0 / 3.0 * es * rs.sqrt() * delta.powf(1.5);
            let kn_exact = 2.0 * es * (rs * delta).sqrt();
            // δ is formed as (ri + rj) − |d| from |d| = ri + rj − δ: cancellation costs
            // ε·(ri + rj)/δ relative; the rest is a few roundings.
            let tol = 8.0 * f64::EPSILON * (1.0 + (ri + rj) / delta);
            assert!(((c.delta - delta) / delta).abs() < tol);
            assert!(((c.f_n - fn_exact) / fn_exact).abs() < 2.0 * tol, "F_n at {ri},{rj},{delta}");
            assert!(((c.k_n - kn_exact) / kn_exact).abs() < 2.0 * tol, "k_n");
            // k_n is the derivative of F_n: central difference, error O(h²)
            let h = delta * 1e-4;
            let f = |dl: f64| 4.0 / 3.0 * es * rs.sqrt() * dl.powf(1.5);
            let fd = (f(delta + h) - f(delta - h)) / (2.0 * h);
            assert!(((fd - c.k_n) / c.k_n).abs() < 1e-7);
            assert_eq!(c.n, Vec3::new(1.0, 0.0, 0.0));
        }
    }

    #[test]
    fn no_contact_when_apart_or_touching() {
        let l = law();
        let d = Vec3::new(1.0, 0.0, 0.0);
        assert!(normal::<f64, Libm>(&l, d, 1.0, 0.5, 0.5).is_none());
        let d = Vec3::new(1.1, 0.0, 0.0);
        assert!(normal::<f64, Libm>(&l, d, d.norm2(), 0.5, 0.5).is_none());
    }

    #[test]
    fn coincident_centres_take_fixed_normal() {
        let c = normal::<f64, Libm>(&law(), Vec3::ZERO, 0.0, 0.5, 0.5).unwrap();
        assert_eq!(c.n, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(c.delta, 1.0);
        assert!(c.f_n.is_finite() && c.k_n.is_finite());
    }

    #[test]
    fn mindlin_stiffness_and_cap() {
        let l = law();
        let gs = 1.0 / (2.6 * 3.4);
        let d = Vec3::new(0.99, 0.0, 0.0);
        let c = normal::<f64, Libm>(&l, d, d.norm2(), 0.5, 0.5).unwrap();
        // small tangential displacement: F_t = k_t · du, k_t = 8 G* sqrt(R* delta)
        let du = Vec3::new(0.0, 1e-9, 0.0);
        let t = tangential::<f64, Libm>(&l, &c, Vec3::ZERO, du);
        let kt = 8.0 * gs * (0.25f64 * 0.01).sqrt();
        assert!(((t.k_t - kt) / kt).abs() < 1e-13);
        assert!(((t.f_t.y - kt * 1e-9) / (kt * 1e-9)).abs() < 1e-13);
        assert!(!t.sliding && t.friction_loss == 0.0);
        // large displacement: capped exactly at mu F_n, loss = cap (|trial| - cap)/k_t
        let du = Vec3::new(0.0, 0.0, 1.0);
        let t = tangential::<f64, Libm>(&l, &c, Vec3::ZERO, du);
        let cap = 0.5 * c.f_n;
        assert!(((t.f_t.norm2().sqrt() - cap) / cap).abs() < 4.0 * f64::EPSILON);
        assert!(t.sliding);
        let expect = cap * (kt - cap) / kt;
        assert!(((t.friction_loss - expect) / expect).abs() < 1e-12);
    }

    #[test]
    fn history_rotated_into_tangent_plane_keeps_magnitude() {
        let l = law();
        let d = Vec3::new(0.9, 0.3, 0.1);
        let c = normal::<f64, Libm>(&l, d, d.norm2(), 0.5, 0.5).unwrap();
        let old = Vec3::new(0.0, 1e-6, 2e-6);
        let t = tangential::<f64, Libm>(&l, &c, old, Vec3::ZERO);
        assert!(t.f_t.dot(c.n).abs() < 1e-20);
        assert!((t.f_t.norm2().sqrt() - old.norm2().sqrt()).abs() < 1e-19);
    }
}
