//! Local non-viscous damping (Cundall 1987; Yade's `NewtonIntegrator(damping=…)`, PFC's "local
//! damping"; docs/PHYSICS.md §2).
//!
//! Every component of the unbalanced force (and torque) on a particle is reduced by a fraction
//! α_l of its magnitude, against the particle's velocity (spin) component:
//!
//! ```text
//! F_c ← F_c − α_l·|F_c|·sgn(v_c) = F_c·(1 − α_l·sgn(F_c)·sgn(v_c)),    0 ≤ α_l < 1
//! v_c = u_c(n−½) + ½·Δt̃_{n−1}·F_c/m̃     (the velocity at step n, as Yade estimates it)
//! ```
//!
//! with u the velocity relative to the affine flow of the cell (the spin ω for a torque) and
//! sgn(0) = 0, each sign taken by comparisons so that the factor is one of 1 − α_l, 1, 1 + α_l
//! exactly on every target (sgn(F)·sgn(v) rather than sgn(F·v), whose product can underflow).
//! With α_l = 0 the factor is exactly 1 and the step is bit for bit the undamped one.
//!
//! **Energy.** The damping force F_d = F·(factor − 1) acts over the kick with the step's mean
//! velocity ū, so that it does the work Δt̃_kick·F_d·ū exactly (as the centred mass damping
//! does, [`crate::Leapfrog`]); the kernel books −Σ F_d·ū·Δt̃_kick as damping loss.
//!
//! **Stability.** A component whose force opposes its velocity is pushed by (1 + α_l)·F: the
//! stiffness the step sees is up to 1 + α_l times the contacts', so the highest frequency of
//! the frozen system is at most ω̃_b·√(1 + α_l) (the factor scales M⁻¹ by at most 1 + α_l),
//! and the kernel checks the step against that bound ([`frequency_factor`]). On a linear
//! oscillator the bound is sharp: every ω·Δt̃ < 2/√(1 + α_l) is stable, and 0.1 % above it
//! the amplitude grows without bound for every α_l from 0.05 to 0.9 (for α_l ≥ 0.2 also at
//! 0.2 %, 0.5 % and 1 % above; a switched system has stable islands above its bound, so not
//! every step above diverges), while the undamped limit ω·Δt̃ < 2 is not safe (α_l = 0.4
//! diverges at 0.9 of it).
//!
//! **Restitution.** In a head-on collision the force opposes the motion while the spheres
//! approach and follows it while they separate, so 1 + α_l times the elastic energy is taken
//! in and 1 − α_l times it given back, whatever the contact law: e = √((1 − α_l)/(1 + α_l)).

use crate::Real;

/// The coefficient α_l and the half step that estimates v(n) from v(n−½).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalDamping<R> {
    /// α_l (0: none)
    pub alpha: R,
    /// ½·Δt̃_{n−1}, the time from n−½ to n
    pub half: R,
}

impl<R: Real> LocalDamping<R> {
    /// For the coefficient `alpha` (α_l) and the step `dt_prev` (Δt̃_{n−1}) that ended at n.
    pub fn new(alpha: f64, dt_prev: f64) -> Self {
        Self { alpha: R::from_f64(alpha), half: R::from_f64(0.5 * dt_prev) }
    }

    /// The damped acceleration a·(1 − α_l·sgn(a)·sgn(v + ½Δt̃·a)) from the half-step velocity
    /// `v` (v(n−½)) and the acceleration `a` = F/m̃ (branch-free: selects only).
    #[inline(always)]
    pub fn damped(&self, v: R, a: R) -> R {
        let s = sign(a) * sign(v + self.half * a);
        a * (R::ONE - self.alpha * s)
    }
}

/// sgn(x) ∈ {−1, 0, 1} (0 for ±0 and NaN).
#[inline(always)]
fn sign<R: Real>(x: R) -> R {
    let p = if x > R::ZERO { R::ONE } else { R::ZERO };
    if x < R::ZERO {
        R::ZERO - R::ONE
    } else {
        p
    }
}

/// The factor √(1 + α_l) by which local damping can raise the highest frequency (see the
/// module docs): the bound the step is checked against is ω̃_b·√(1 + α_l), ω̃_b that of the
/// contacts ([`crate::stability`]); exactly 1 for α_l = 0.
#[inline(always)]
pub fn frequency_factor(alpha: f64) -> f64 {
    crate::math::sqrt64(1.0 + alpha)
}

/// The coefficient of restitution of a head-on collision under local damping α_l alone,
/// e = √((1 − α_l)/(1 + α_l)) (see the module docs); and its inverse, the α_l that gives e,
/// α_l = (1 − e²)/(1 + e²), for a user who knows a restitution.
pub fn restitution(alpha: f64) -> f64 {
    crate::math::sqrt64((1.0 - alpha) / (1.0 + alpha))
}

/// α_l = (1 − e²)/(1 + e²): the local damping whose head-on restitution is `e` ([`restitution`]).
pub fn for_restitution(e: f64) -> f64 {
    (1.0 - e * e) / (1.0 + e * e)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest |x| of x'' = −ω²x under local damping, leapfrog at ω·Δt̃ = `wdt` (ω = 1).
    fn oscillator(alpha: f64, wdt: f64, steps: usize) -> f64 {
        let ld = LocalDamping::<f64>::new(alpha, wdt);
        let (mut x, mut v, mut peak) = (1.0f64, 0.0f64, 0.0f64);
        for _ in 0..steps {
            v += wdt * ld.damped(v, -x);
            x += wdt * v;
            peak = peak.max(x.abs());
            if peak > 1e6 {
                break;
            }
        }
        peak
    }

    #[test]
    fn zero_coefficient_is_the_identity_bit_for_bit() {
        let ld = LocalDamping::<f64>::new(0.0, 0.2);
        for a in [1.5, -2.25, 0.0, -0.0, 1e-310, f64::MAX, f64::INFINITY] {
            for v in [0.0, -3.0, 7.0] {
                assert_eq!(ld.damped(v, a).to_bits(), a.to_bits(), "a = {a}, v = {v}");
            }
        }
    }

    #[test]
    fn factor_is_exactly_one_plus_or_minus_alpha() {
        let ld = LocalDamping::<f64>::new(0.3, 0.0);
        assert_eq!(ld.damped(1.0, 2.0), 2.0 * 0.7);
        assert_eq!(ld.damped(-1.0, 2.0), 2.0 * 1.3);
        assert_eq!(ld.damped(0.0, 2.0), 2.0);
        // sgn(F)·sgn(v), not sgn(F·v): no underflow to 0 for tiny values
        assert_eq!(ld.damped(1e-200, -1e-200), -1e-200 * 1.3);
    }

    #[test]
    fn the_scaled_bound_is_sharp_on_an_oscillator() {
        // every step below 2/√(1 + α_l) keeps the amplitude bounded (by the leapfrog's
        // 1/√(1 − (ωΔt̃/2)²)-type growth of the undamped case, far below 10 here) ...
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut checked = 0;
        for alpha in [0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 0.9] {
            let bound = 2.0 / frequency_factor(alpha);
            for _ in 0..50 {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                let f = 0.3 + 0.699 * (seed >> 11) as f64 / (1u64 << 53) as f64;
                let peak = oscillator(alpha, f * bound, 5_000);
                assert!(peak < 10.0, "alpha = {alpha}, f = {f}: {peak}");
                checked += 1;
            }
            // ... and just above it the amplitude grows without bound
            if alpha >= 0.2 {
                for f in [1.001, 1.005, 1.01] {
                    let peak = oscillator(alpha, f * bound, 200_000);
                    assert!(peak > 1e6, "alpha = {alpha}, f = {f}: {peak}");
                }
            }
        }
        assert_eq!(checked, 350);
        // the undamped limit ω·Δt̃ < 2 is not safe under local damping
        assert!(oscillator(0.4, 0.9 * 2.0, 5_000) > 1e6);
    }

    /// A sphere of inverse mass `im` under the constant force `f`, kicked and drifted as the
    /// kernel does (leapfrog, [`LocalDamping::damped`]) from the half-step velocity `v0`:
    /// the half-step velocities of `steps` steps.
    fn pushed(alpha: f64, f: f64, im: f64, v0: f64, dt: f64, steps: usize) -> [f64; 2000] {
        let ld = LocalDamping::<f64>::new(alpha, dt);
        let mut v = [0.0; 2000];
        let mut u = v0;
        for s in v.iter_mut().take(steps) {
            u += dt * ld.damped(u, f * im);
            *s = u;
        }
        v
    }

    #[test]
    fn a_sphere_under_a_constant_force_accelerates_at_the_laws_rate() {
        // The local law has no terminal velocity: a force along the motion is reduced to
        // (1 − α_l)·F, so a sphere pushed from rest accelerates uniformly at (1 − α_l)·F/m,
        // v(t) = (1 − α_l)·F·t/m (leapfrog is exact for a constant force: to round-off).
        let (f, im, dt) = (0.8, 0.4, 0.05);
        for alpha in [0.05, 0.2, 0.7] {
            let v = pushed(alpha, f, im, 0.0, dt, 2000);
            for (n, &u) in v.iter().enumerate() {
                let exact = (1.0 - alpha) * f * im * dt * (n + 1) as f64;
                assert!((u - exact).abs() <= 1e-12 * exact, "alpha = {alpha}, step {n}: {u} vs {exact}");
            }
        }
        // Against the motion the force is raised to (1 + α_l)·F: from v0 the sphere stops
        // at t_s = v0·m/((1 + α_l)·F), then comes back at (1 − α_l)·F/m. The step where the
        // sign changes is within one of t_s/Δt, and after it v = −(1 − α_l)·F·(t − t_s)/m to
        // within the one step the switch can be off by, (1 + α_l)·F·Δt/m.
        let v0 = 1.5;
        for alpha in [0.05, 0.2, 0.7] {
            let v = pushed(alpha, -f, im, v0, dt, 2000);
            let t_s = v0 / ((1.0 + alpha) * f * im);
            let turn = v.iter().position(|&u| u <= 0.0).expect("it stops") as f64;
            assert!((turn + 1.0 - t_s / dt).abs() <= 1.0, "alpha = {alpha}: turns at {turn}, t_s/dt = {}", t_s / dt);
            let slack = (1.0 + alpha) * f * im * dt;
            for (n, &u) in v.iter().enumerate().skip(turn as usize + 1) {
                let t = dt * (n + 1) as f64;
                let exact = -(1.0 - alpha) * f * im * (t - t_s);
                assert!((u - exact).abs() <= slack, "alpha = {alpha}, step {n}: {u} vs {exact}");
            }
        }
    }

    #[test]
    fn restitution_and_its_inverse() {
        for e in [0.1, 0.5, 0.9, 1.0] {
            assert!((restitution(for_restitution(e)) - e).abs() < 1e-15, "e = {e}");
        }
    }
}
