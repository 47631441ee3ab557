//! The time integrator: leapfrog (central difference) with the mass-damping term centred in
//! time (docs/PHYSICS.md §2–3, paper eqs. 2–6).
//!
//! For each particle, with u the velocity relative to the affine flow of the cell, ω the
//! spin, F, T the contact force and torque at step n and α̃ the mass-damping coefficient:
//!
//! ```text
//! u(n+½) = [ (1 − α̃Δt̃/2)·u(n−½) + Δt̃·F(n)/m̃ ] / (1 + α̃Δt̃/2)
//! ω(n+½) = [ (1 − α̃Δt̃/2)·ω(n−½) + Δt̃·T(n)/Ĩ ] / (1 + α̃Δt̃/2)   (α̃ = 0 here unless
//!                                                                   `Params::damp_rotations`)
//! x(n+1) = x(n) + Δt̃·u(n+½)            (plus the affine motion of the cell)
//! ```
//!
//! For a linear oscillator of frequency ω this scheme is stable iff ω·Δt̃ < 2 for every
//! α̃ ≥ 0, so damping never lowers the stability limit (the lagged variant does). Over one
//! step the damping force −α̃·m̃·ū, ū = (u(n−½) + u(n+½))/2, does the work −α̃·m̃·|ū|²·Δt̃
//! exactly, which is how the kernel books the damping loss.

use crate::{LocalDamping, Real};

/// The two coefficients of the centred update `v' = c1·v + c2·a` with a = F/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leapfrog<R> {
    /// c1 = (1 − α̃Δt̃/2)/(1 + α̃Δt̃/2)
    pub c1: R,
    /// c2 = Δt̃/(1 + α̃Δt̃/2)
    pub c2: R,
    /// Δt̃ of the drift
    pub dt: R,
}

impl<R: Real> Leapfrog<R> {
    /// Coefficients for step `dt` (Δt̃) and mass damping `alpha` (α̃), both dimensionless.
    pub fn new(dt: f64, alpha: f64) -> Self {
        Self::variable(dt, dt, alpha)
    }
    /// Coefficients of a step of variable length: the velocities, at half steps, are kicked
    /// over `kick` = (Δt̃_{n−1} + Δt̃_n)/2, the mean of the step before and this one (the time
    /// from n−½ to n+½), the positions drift over `drift` = Δt̃_n. Second order as long as the
    /// steps change smoothly; [`Self::new`] is the case kick = drift.
    pub fn variable(kick: f64, drift: f64, alpha: f64) -> Self {
        let h = 0.5 * alpha * kick;
        Self { c1: R::from_f64((1.0 - h) / (1.0 + h)), c2: R::from_f64(kick / (1.0 + h)), dt: R::from_f64(drift) }
    }
    /// v(n+½) from v(n−½) and the acceleration a(n).
    #[inline(always)]
    pub fn kick(&self, v: R, a: R) -> R {
        self.c1 * v + self.c2 * a
    }
    /// The step's mean velocity ū = (v(n−½) + v(n+½))/2, on which the centred damping force
    /// −α̃·m̃·ū acts.
    #[inline(always)]
    pub fn mean(old: R, new: R) -> R {
        (old + new) * R::HALF
    }
}

/// The work of the damping over one step, Δt̃·P from `kick` = Δt̃ (the kick's, the interval
/// the damping forces act over) and the damping power P = Σ α̃·(m̃|ū|² + Ĩ|ω̄|²) − F_d·ū − T_d·ω̄
/// over the particles (the spin's mass term only when the spins are damped; F_d, T_d the
/// local damping's forces, [`crate::local_damping`]).
#[inline(always)]
pub fn damping_work(kick: f64, power: f64) -> f64 {
    kick * power
}

/// Velocities at the integer step n, for energies: the half-step v(n−½) synchronised with the
/// force F(n) of the same instant, v(n) = [v(n−½) + ½Δt̃·a(n)]/(1 + ½α̃Δt̃) (likewise ω), Δt̃
/// the step that ended at n (the time from n−½ to n is half of it) and a(n) = F(n)/m̃ with the
/// local damping's factor ([`LocalDamping`]), so that kinetic and elastic energy refer to one
/// instant and the balance closes to O(Δt̃²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Synchronise {
    half: f64,
    den: f64,
    local: LocalDamping<f64>,
}

impl Synchronise {
    /// For step `dt` (Δt̃), mass damping `alpha` (α̃) and local damping `local` (α_l).
    pub fn new(dt: f64, alpha: f64, local: f64) -> Self {
        Self { half: 0.5 * dt, den: 1.0 + 0.5 * alpha * dt, local: LocalDamping::new(local, dt) }
    }
    /// v(n) from v(n−½), the force (or torque) and the inverse mass (or inertia).
    #[inline(always)]
    pub fn velocity(&self, v: f64, force: f64, inverse_mass: f64) -> f64 {
        (v + self.half * self.local.damped(v, force * inverse_mass)) / self.den
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest |x| over `periods` periods of x'' = −ω²x − α x' with the centred scheme.
    fn run(omega: f64, xi: f64, dt: f64, steps: usize) -> f64 {
        let lf = Leapfrog::<f64>::new(dt, 2.0 * omega * xi);
        let (mut x, mut v) = (1.0f64, 0.0f64);
        let mut peak = 0.0f64;
        for _ in 0..steps {
            v = lf.kick(v, -omega * omega * x);
            x += dt * v;
            peak = peak.max(x.abs());
        }
        peak
    }

    #[test]
    fn stable_below_two_unstable_above_for_any_damping() {
        // Below the bound the amplitude stays O(1/√(1 − (ωΔt/2)²)); above, it grows
        // geometrically: after 2000 steps at ωΔt = 2.02 by far more than 1e3.
        for xi in [0.0, 0.1, 0.5, 1.0, 2.0] {
            let below = run(1.0, xi, 1.98, 2000);
            assert!(below < 10.0, "xi = {xi}: {below}");
            let above = run(1.0, xi, 2.02, 2000);
            assert!(above > 1e3, "xi = {xi}: {above}");
        }
    }

    #[test]
    fn coefficients() {
        let lf = Leapfrog::<f64>::new(0.2, 0.05);
        assert!((lf.c1 - 0.995 / 1.005).abs() < 1e-15);
        assert!((lf.c2 - 0.2 / 1.005).abs() < 1e-15);
        let undamped = Leapfrog::<f64>::new(0.2, 0.0);
        assert_eq!((undamped.c1, undamped.c2), (1.0, 0.2));
    }
}
