//! Stability of the explicit step (docs/PHYSICS.md §3, paper eqs. 7–10).
//!
//! Central difference is stable for a mode of frequency ω iff ω·Δt < 2 (eq. 7). Two bounds on
//! the highest frequency are known to the kernel:
//!
//! - **the paper's heuristic** ω̃_max = 1/R̃_min (eq. 10), hence Δt̃_c = 2·R̃_min (1 at the
//!   default L0). It ignores how Hertz stiffness grows with overlap: safe (and about 2×
//!   wasteful) at small overlaps, unsafe near δ/R ≈ 0.2.
//! - **a rigorous bound** ω̃_b from the current contacts. With y = M^{1/2}·x (mass-scaled
//!   translations and rotations) and the tangent stiffness K = Σ_c B_cᵀ(k_n·nnᵀ +
//!   k_t·(I − nnᵀ))B_c acting on the relative displacement of the contact points, each contact
//!   is bounded on its own, xᵀK_c x ≤ w_i^c·|y_i|² + w_j^c·|y_j|², so that
//!   ω_max² ≤ ω̃_b² = max_i w_i with w_i = Σ_{c∋i} w_i^c (a Gershgorin-type bound over all six
//!   degrees of freedom of every particle). End i moves the contact point through B_ci with
//!   B_ci·M_i⁻¹·B_ciᵀ = nnᵀ/m_i + (I − nnᵀ)·(1/m_i + a_i²/I_i), a = R − δ/2. Two ways of
//!   splitting a contact between its ends are used, both valid:
//!
//!   - Cauchy–Schwarz on the sum of the two ends' compliances (spheres of similar mass):
//!     w_i^c = w_j^c = max(k_n·S_n, k_t·S_t), S_n = 1/m_i + 1/m_j,
//!     S_t = S_n + a_i²/I_i + a_j²/I_j; it gives each end the same share, the best split of one
//!     contact on its own, and is exact for an isolated frictionless pair.
//!   - Young's inequality with the mass-scaled weights (ends whose g differ by more than
//!     [`GEOMETRIC_SPLIT_ABOVE`], a size ratio of about 4):
//!     g_i = max(k_n/m_i, k_t·(1/m_i + a_i²/I_i)), w_i^c = g_i + √(g_i·g_j). A large sphere's
//!     row then weighs each small partner by √(m_small/m_large) instead of 1: its hundreds of
//!     contacts with fines would otherwise set the step of a wide gradation (at a size ratio
//!     of 20 the first split refused Δt = 0.2·Δt_c in the bidisperse benchmark).
//!
//!   With rolling resistance ([`crate::rolling`]) the rolling spring k_r acts on the spins'
//!   difference alone, xᵀK_r x = k_r·|P(θ_i − θ_j)|², and is bounded on its own in the same
//!   two ways with the inverse inertias in place of the compliances (g_r = k_r/I; w_i^r =
//!   w_j^r = k_r·(1/I_i + 1/I_j), or g_r,i + √(g_r,i·g_r,j) when the g_r differ by more than
//!   [`GEOMETRIC_SPLIT_ABOVE`]); its w^r is added to the contact's ([`rolling_weights`]).
//!
//!   Frictionless scenes have no tangential stiffness and no rotations: S_t and the tangential
//!   g drop out. The geometric stiffness of the normal forces (−F_n/|d| on transverse relative
//!   motion) is negative semi-definite for repulsive contacts and can only lower ω_max, so
//!   leaving it out keeps the bound an upper bound.
//!
//! The kernel evaluates ω̃_b at every force evaluation and checks the next step against it.
//! Because the stiffness can grow during that step, each listed pair enters the bound with
//! its stiffness at the overlap it reaches after closing for the step at twice its present
//! closing speed along the line of centres (translation and affine flow; the factor 2 covers
//! the change of velocity within the step): δ + a with a = 2·max(0, −v_n)·Δt̃, k ∝ √δ bounded
//! by k·(1 + a/2δ); pairs not yet touching but within a of contact enter with k(a − gap). A
//! collision about to happen is therefore seen before it happens, and an empty packing does
//! not allow an arbitrarily large step into a contact. At rest the bound is the static one.

use crate::{Bound, StepError};

/// Which bound decides whether a step may be taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StabilityPolicy {
    /// Default. Δt̃ must not exceed the paper's Δt̃_c = 2·R̃_min, and must stay below the
    /// rigorous bound 2/ω̃_b as the packing stiffens.
    #[default]
    Paper,
    /// Only the rigorous contact-based bound: Δt̃ < 2/ω̃_b (allows larger steps where the
    /// contacts are soft, refuses them where they are stiff).
    Rigorous,
}

impl StabilityPolicy {
    /// Name as written in scene files: `"paper"` or `"rigorous"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Rigorous => "rigorous",
        }
    }
}

/// The rigorous critical step 2/ω̃_b; ∞ when there is no contact (ω̃_b = 0).
pub fn dt_crit_rigorous(omega_b: f64) -> f64 {
    if omega_b > 0.0 {
        2.0 / omega_b
    } else {
        f64::INFINITY
    }
}

/// How close the step Δt̃ is to the rigorous bound Δt̃_crit ([`dt_crit_rigorous`]): their
/// ratio, 0 when the bound is infinite (no contact). Stable while below 1.
pub fn dt_over_dt_crit(dt: f64, dt_crit: f64) -> f64 {
    if dt_crit.is_finite() {
        dt / dt_crit
    } else {
        0.0
    }
}

/// The approach a = 2·max(0, v_c)·Δt̃ a pair closing at speed `closing` (along the line of
/// centres) may make during the next step of `dt_next` (see the module docs).
#[inline(always)]
pub fn next_step_approach<R: crate::Real>(closing: R, dt_next: R) -> R {
    R::TWO * closing.max(R::ZERO) * dt_next
}

/// The factor k(δ + a)/k(δ) = √(1 + a/δ) by which a contact's stiffness (∝ √δ) can grow over
/// the next step: 1 for a = 0; its bound 1 + a/(2δ) without a root when a ≤ δ/50 (the
/// quasi-static case); else `root`, which the caller computed as √(1 + a/δ) (in a loop of
/// its own, so that the roots vectorise).
#[inline(always)]
pub fn stiffness_growth<R: crate::Real>(a_next: R, delta: R, root: R) -> R {
    if a_next == R::ZERO {
        R::ONE
    } else if a_next * R::from_f64(50.0) <= delta {
        R::ONE + a_next * R::HALF / delta
    } else {
        root
    }
}

/// Ends of a contact whose mass-scaled weights g differ by more than this factor are split by
/// Young's inequality ([`contact_weights`]); below it both ends take the Cauchy–Schwarz share.
/// 64 is the mass ratio of spheres four times larger (the largest ratio before the kernel
/// supported wide gradations, whose bound is therefore unchanged).
pub const GEOMETRIC_SPLIT_ABOVE: f64 = 64.0;

/// One end's mass-scaled weight g = max(k_n/m, k_t·(1/m + a²/I)) of a contact (see the
/// module docs). `inv_m` is 1/m̃, `a2_i` is a²/Ĩ (0 for frictionless scenes, together with
/// `k_t` = 0).
#[inline(always)]
pub fn end_weight<R: crate::Real>(k_n: R, k_t: R, inv_m: R, a2_i: R) -> R {
    (k_n * inv_m).max(k_t * (inv_m + a2_i))
}

/// One contact's contributions (w_i^c, w_j^c) to w_i and w_j (see the module docs): for
/// stiffnesses `k_n`, `k_t`, 1/m̃ of both ends and a²/Ĩ of both (0 without friction), the
/// ends' [`end_weight`]s `g` and `root` = √(g_i·g_j) (computed by the caller, in a loop of its
/// own so that the roots vectorise).
#[inline(always)]
pub fn contact_weights<R: crate::Real>(k_n: R, k_t: R, inv_m: [R; 2], a2_i: [R; 2], g: [R; 2], root: R) -> (R, R) {
    let far = R::from_f64(GEOMETRIC_SPLIT_ABOVE);
    if g[0] > far * g[1] || g[1] > far * g[0] {
        (g[0] + root, g[1] + root)
    } else {
        let s_n = inv_m[0] + inv_m[1];
        let s_t = s_n + a2_i[0] + a2_i[1];
        let w = (k_n * s_n).max(k_t * s_t);
        (w, w)
    }
}

/// The rolling spring's contributions (w_i^r, w_j^r), added to the contact's (see the module
/// docs): for the rolling stiffness `k_r`, 1/Ĩ of both ends, their weights `g` = k_r/Ĩ
/// ([`end_weight`] with no tangential part) and `root` = √(g_i·g_j). The same two splits as
/// [`contact_weights`], the spins in place of the contact point's motion.
#[inline(always)]
pub fn rolling_weights<R: crate::Real>(k_r: R, inv_i: [R; 2], g: [R; 2], root: R) -> (R, R) {
    contact_weights(k_r, R::ZERO, inv_i, [R::ZERO; 2], g, root)
}

/// Checks a step `dt` against `policy`, given the paper's Δt̃_c and the rigorous ω̃_b.
pub fn check(policy: StabilityPolicy, dt: f64, dt_paper: f64, omega_b: f64) -> Result<(), StepError> {
    if policy == StabilityPolicy::Paper && dt > dt_paper {
        return Err(StepError::Unstable { dt, dt_crit: dt_paper, bound: Bound::Paper });
    }
    // ω̃_b·Δt̃ < 2, written so that ω̃_b = 0 always passes
    if omega_b * dt >= 2.0 {
        return Err(StepError::Unstable { dt, dt_crit: dt_crit_rigorous(omega_b), bound: Bound::Rigorous });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy_table() {
        // (policy, dt, dt_paper, omega_b, accepted?)
        let table = [
            (StabilityPolicy::Paper, 1.0, 1.0, 0.0, true),
            (StabilityPolicy::Paper, 1.01, 1.0, 0.0, false),
            (StabilityPolicy::Paper, 0.5, 1.0, 3.99, true),
            (StabilityPolicy::Paper, 0.5, 1.0, 4.0, false),
            (StabilityPolicy::Rigorous, 1.5, 1.0, 1.3, true),
            (StabilityPolicy::Rigorous, 1.5, 1.0, 1.34, false),
            (StabilityPolicy::Rigorous, 50.0, 1.0, 0.0, true),
        ];
        for (p, dt, dtp, w, ok) in table {
            assert_eq!(check(p, dt, dtp, w).is_ok(), ok, "{p:?} dt={dt} w={w}");
        }
        match check(StabilityPolicy::Rigorous, 1.5, 1.0, 2.0) {
            Err(StepError::Unstable { dt_crit, bound: Bound::Rigorous, .. }) => assert_eq!(dt_crit, 1.0),
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn weight_exact_for_frictionless_pair() {
        // two masses on a spring: ω² = k (1/m1 + 1/m2), each end's share
        let g = [end_weight(3.0f64, 0.0, 0.5, 0.0), end_weight(3.0, 0.0, 0.25, 0.0)];
        let w = contact_weights(3.0f64, 0.0, [0.5, 0.25], [0.0, 0.0], g, (g[0] * g[1]).sqrt());
        assert_eq!(w, (3.0 * 0.75, 3.0 * 0.75));
        // with friction, the tangential-rotational mode dominates for spheres
        let g = [end_weight(1.0f64, 0.8, 1.0, 2.5); 2];
        let w = contact_weights(1.0f64, 0.8, [1.0, 1.0], [2.5, 2.5], g, g[0]);
        assert!((w.0 - 0.8 * 7.0).abs() < 1e-15 && w.0 == w.1);
        // a large sphere (1/m = 1e-3) on a small one (1/m = 1): Young's split, the large end
        // weighted by √(g_small·g_large) instead of g_small
        let g = [end_weight(1.0f64, 0.0, 1e-3, 0.0), end_weight(1.0, 0.0, 1.0, 0.0)];
        let w = contact_weights(1.0f64, 0.0, [1e-3, 1.0], [0.0, 0.0], g, (g[0] * g[1]).sqrt());
        assert!((w.0 - (1e-3 + 1e-3f64.sqrt())).abs() < 1e-15 && (w.1 - (1.0 + 1e-3f64.sqrt())).abs() < 1e-15);
    }
}
