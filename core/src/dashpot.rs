//! Viscous contact damping set by a coefficient of restitution: the Hertz–Mindlin dashpots of
//! Tsuji, Tanaka & Ishida (1992), as LIGGGHTS's `model hertz` and Yade's
//! `Ip2_FrictMat_FrictMat_MindlinPhys(en=…, es=…)` write them (docs/PHYSICS.md §4).
//!
//! For a contact of stiffnesses k_n = 2·E*·√(R*·δ) and k_t = 8·G*·√(R*·δ) between spheres of
//! effective mass m* = m_i·m_j/(m_i + m_j) (all dimensionless, ρ̃ = 1):
//!
//! ```text
//! c_n = η·√(k_n·m*),  c_t = η·√(k_t·m*) = c_n·√(k_t/k_n)
//! η = −2·√(5/6)·ln e / √(ln²e + π²)          (0 at e = 1, → 2·√(5/6) as e → 0)
//! F_n,i ← F_n,i + c_n·(v·n)·n,  F_t,i ← F_t,i + c_t·v_t   (forces on i; −F on j)
//! ```
//!
//! with v the velocity of j's contact point relative to i's (translation, spin and the affine
//! flow; its normal part v·n < 0 while the spheres approach) at the half step before the force
//! evaluation, v_t its tangential part. c ∝ δ^{1/4}, so that e does not depend on the impact
//! speed (Tsuji's reason for the form).
//!
//! Choices where the peers differ, stated once here:
//! - the Coulomb cap μ·F_n limits the tangential spring and uses the elastic normal force
//!   (Yade); while the contact slides the tangential dashpot is off (LIGGGHTS): sliding
//!   dissipates by friction alone, and its loss stays the one of [`crate::hertz_mindlin`];
//! - the total normal force may become attractive near the end of an impact (LIGGGHTS's
//!   default, `limitForce off`), so that e is the one asked for.
//!
//! **Energy.** The dashpots' power c_n·(v·n)² + c_t·|v_t|² (the tangential term only while
//! sticking), over the step that brought the contact to this evaluation, is booked in the
//! damping loss: first order in Δt̃, as the tangential spring's work.
//!
//! **Stability.** Velocities lag the positions by half a step, so the dashpots are explicit
//! (the lagged form of `stability.rs`'s tests): a mode of frequency ω and damping ratio ζ is
//! stable for ω²Δt̃² + 4ζωΔt̃ < 4, not for ωΔt̃ < 2. In general, with the mass-scaled stiffness
//! A and damping D of the frozen contacts, the energy ½|v_{n+½}|² + ½x_nᵀAx_{n+1} −
//! ¼Δt̃·v_{n+½}ᵀDv_{n+½} never grows (it falls by Δt̃·v̄ᵀDv̄ per step, with mass damping also by
//! Δt̃·α̃|v̄|²) and is positive definite while λ_max(Δt̃²A + 2Δt̃D) < 4. D has the form of A with
//! (c_n, c_t) in place of (k_n, k_t), so the same contact-by-contact weights bound it: with W_i
//! and V_i the rows of A and D ([`crate::stability`]), the step is stable if
//! Δt̃²W_i + 2Δt̃V_i < 4 for every i, i.e. Δt̃ < 2/ω̃_i with ω̃_i = (V_i + √(V_i² + 4W_i))/2
//! ([`equivalent_frequency`]); the kernel reports max ω̃_i as ω̃_b. Sharp for one mode (an
//! isolated pair, the alternating mode of a chain). Over the next step c grows as √k: by at
//! most (1 + g)/2 where k grows by g.

use crate::Real;

/// η = −2·√(5/6)·ln e/√(ln²e + π²) for a coefficient of restitution e ∈ (0, 1]: the factor of
/// √(k·m*) in both dashpots (0 at e = 1: no damping).
pub fn damping_factor(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let l = libm::log(restitution);
    -2.0 * crate::math::sqrt64(5.0 / 6.0) * l
        / crate::math::sqrt64(l * l + core::f64::consts::PI * core::f64::consts::PI)
}

/// The damping ratio ζ = η/2 of the normal dashpot (c_n over 2·√(k_n·m*), the critical
/// damping of the pair at its tangent stiffness): 0.54 at e = 0.1, 0.20 at e = 0.5, 0.031 at e = 0.9.
pub fn damping_ratio(restitution: f64) -> f64 {
    0.5 * damping_factor(restitution)
}

/// c = η·√(k·m*) from the stiffness `k` and the sum of the inverse masses 1/m̃_i + 1/m̃_j
/// (m* = 1/that), the backend's root.
#[inline(always)]
pub fn coefficient<R: Real, B: crate::Backend<R>>(eta: R, k: R, inv_mass_sum: R) -> R {
    eta * B::sqrt(k / inv_mass_sum)
}

/// The bound by which a dashpot's coefficient can grow over the next step when the stiffness
/// grows by `growth` (c ∝ √k): √g ≤ (1 + g)/2, without a root.
#[inline(always)]
pub fn coefficient_growth<R: Real>(growth: R) -> R {
    (R::ONE + growth) * R::HALF
}

/// The frequency whose undamped bound 2/ω̃ is the largest stable step of a particle with
/// stiffness row `w` (W_i, the square of the undamped ω̃) and damping row `v` (V_i):
/// (V + √(V² + 4W))/2; √W when V = 0.
#[inline(always)]
pub fn equivalent_frequency(w: f64, v: f64) -> f64 {
    0.5 * (v + crate::math::sqrt64(v * v + 4.0 * w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_from_restitution() {
        // β = ln e/√(ln²e + π²), η = −2√(5/6)β (Tsuji et al. 1992; LIGGGHTS's γ_n = −2√(5/6)β√(S_n m*))
        for (e, beta) in [(0.1f64, -0.591_155_034), (0.5, -0.215_453_762), (0.9, -0.033_518_449)] {
            let want = -2.0 * (5.0f64 / 6.0).sqrt() * beta;
            assert!((damping_factor(e) - want).abs() < 1e-8, "e={e}: {} against {want}", damping_factor(e));
        }
        assert_eq!(damping_factor(1.0), 0.0);
        // monotone: less restitution, more damping
        let mut last = 0.0;
        for k in (1..100).rev() {
            let eta = damping_factor(k as f64 / 100.0);
            assert!(eta > last, "e={}", k as f64 / 100.0);
            last = eta;
        }
        assert!(last < 2.0 * (5.0f64 / 6.0).sqrt());
    }

    #[test]
    fn equivalent_frequency_is_the_undamped_one_without_damping_and_sharp_for_one_mode() {
        assert_eq!(equivalent_frequency(4.0, 0.0), 2.0);
        // one mode ω, ζ: W = ω², V = 2ζω; the step 2/ω̃ satisfies ω²Δt² + 4ζωΔt = 4
        for (omega, zeta) in [(1.0f64, 0.1), (3.0, 0.54), (0.2, 1.5)] {
            let dt = 2.0 / equivalent_frequency(omega * omega, 2.0 * zeta * omega);
            let lhs = omega * omega * dt * dt + 4.0 * zeta * omega * dt;
            assert!((lhs - 4.0).abs() < 1e-12, "ω={omega} ζ={zeta}: {lhs}");
            // the lagged limit 2(√(1+ζ²) − ζ)/ω
            let lagged = 2.0 * ((1.0 + zeta * zeta).sqrt() - zeta) / omega;
            assert!((dt - lagged).abs() < 1e-12 * lagged);
        }
    }
}
