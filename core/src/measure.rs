//! Measurements of the state (docs/PHYSICS.md §5–6), all dimensionless and in `f64`.
//!
//! - Stress (Love–Weber, contact part): σ_kl = −(1/V)·Σ_c f_k·d_l, f the force on i from j,
//!   d the branch from i to j: compression positive. p = tr σ/3, q = σ_33 − (σ_11 + σ_22)/2.
//! - Unbalanced force ratio UFR = mean over particles with contacts of |Σ_c f| divided by
//!   the mean contact force magnitude (Ng); quasi-static when UFR < 1 %.
//! - Coordination Z = 2C/N; mechanical Z_m = (2C − N₁)/(N − N₀ − N₁) without rattlers
//!   (particles with 0 or 1 contact).
//! - Energies: kinetic ½m|u|² + ½I|ω|² (fluctuating velocity, synchronised to the step), elastic
//!   2/5·F_n·δ + |F_t|²/(2k_t), and the cumulative balance terms: boundary work
//!   ∫V·σ:(−D) dt (trapezoidal in σ), damping loss Σ α̃·m·|ū|²·Δt̃ and friction loss.
//!   Closure: work = Δkinetic + Δelastic + damping + friction + Mindlin term (the energy the
//!   incremental tangential law gains or loses as k_t follows the overlap), up to O(Δt̃²).

/// A snapshot of every measure the kernel provides.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measures {
    /// steps taken
    pub step: u64,
    /// t̃ (units of T0)
    pub time: f64,
    /// stress tensor σ̃_kl (units of E, compression positive)
    pub stress: [[f64; 3]; 3],
    /// principal stresses σ̃_1 ≥ σ̃_2 ≥ σ̃_3 of the symmetric part of σ̃
    pub principal: [f64; 3],
    /// unit direction of the major principal stress σ̃_1 (sign arbitrary)
    pub major_direction: [f64; 3],
    /// p̃ = tr σ̃/3
    pub p: f64,
    /// q̃ = σ̃_33 − (σ̃_11 + σ̃_22)/2
    pub q: f64,
    /// q/p (0 when p ≤ 0)
    pub q_over_p: f64,
    /// log strains per axis, compression positive
    pub strain: [f64; 3],
    /// axial strain ε_a = ε_3
    pub eps_a: f64,
    /// volumetric strain ε_v = −ln(V/V₀)
    pub eps_v: f64,
    /// unbalanced force ratio (0 when no contact)
    pub ufr: f64,
    /// coordination 2C/N
    pub z: f64,
    /// mechanical coordination without rattlers
    pub z_mech: f64,
    /// contacts C
    pub contacts: usize,
    /// sliding contacts
    pub sliding: usize,
    /// solid fraction φ
    pub solid_fraction: f64,
    /// cell sides (L0): the diagonal of h
    pub cell: [f64; 3],
    /// the cell matrix h (L0), columns the cell vectors
    pub cell_matrix: [[f64; 3]; 3],
    /// shear strains γ_yz, γ_xz, γ_xy since the strain reference ([`crate::Cell::shear_strain`])
    pub shear_strain: [f64; 3],
    /// the deformation gradient F since the strain reference
    pub deformation_gradient: [[f64; 3]; 3],
    /// flips of the cell so far
    pub flips: u64,
    /// applied rates ε̇̃ of the last step (compression positive)
    pub rates: [f64; 3],
    /// applied tensor shear rates ε̇̃_yz, ε̇̃_xz, ε̇̃_xy of the last step (compression positive)
    pub shear_rates: [f64; 3],
    /// kinetic energy (units of E·L0³)
    pub kinetic: f64,
    /// elastic energy stored in the contacts
    pub elastic: f64,
    /// cumulative boundary work done on the packing
    pub boundary_work: f64,
    /// cumulative damping loss
    pub damping_loss: f64,
    /// cumulative friction loss
    pub friction_loss: f64,
    /// cumulative energy the incremental Mindlin law removes as k_t changes with overlap:
    /// Σ U·Δk_t/k_t, U = |F_t|²/(2k_t) (negative when contacts unload), and with rolling
    /// resistance the same of the rolling spring, Σ U_r·Δk_r/k_r. Not a physical dissipation
    /// but a property of the incremental springs; booked so the balance closes.
    pub mindlin_loss: f64,
    /// cumulative work dissipated by rolling at the cap μ_r·R*·F_n (0 without rolling
    /// resistance)
    pub rolling_loss: f64,
    /// Δt̃ of the next step (with an adaptive step, where the schedule has taken it)
    pub dt: f64,
    /// the paper's Δt̃_c = 2·R̃_min
    pub dt_crit_paper: f64,
    /// the rigorous 2/ω̃_b of the current contacts (∞ with no contact)
    pub dt_crit_rigorous: f64,
    /// neighbour pairs listed
    pub pairs: usize,
    /// largest overlap δ/min(R_i, R_j) of any contact: Hertz theory assumes δ ≪ R
    pub max_overlap: f64,
}

/// One contact of the last force evaluation ([`crate::World::for_each_contact`]), in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// the first particle: the one of lower rank (size class ⌊log₂ R⌋, then index)
    pub i: usize,
    /// the second particle
    pub j: usize,
    /// branch vector d from i to the nearest image of j (L0)
    pub branch: [f64; 3],
    /// normal force magnitude F_n ≥ 0 (E·L0²)
    pub normal_force: f64,
    /// tangential force on i (E·L0²)
    pub tangential_force: [f64; 3],
    /// the whole contact force on i from j, −F_n·n + F_t (E·L0²): σ = −(1/V)·Σ f ⊗ d
    pub force: [f64; 3],
    /// the tangential force is at the Coulomb cap μ·F_n (to 1e-9)
    pub sliding: bool,
    /// the rolling torque on i (−it on j; E·L0³), zero without rolling resistance
    pub rolling_torque: [f64; 3],
}

impl Measures {
    /// Δt̃ over the rigorous Δt̃_crit of this state ([`crate::stability::dt_over_dt_crit`]).
    pub fn dt_over_dt_crit(&self) -> f64 {
        crate::stability::dt_over_dt_crit(self.dt, self.dt_crit_rigorous)
    }
}

/// p, q and q/p of a stress tensor (compression positive, z axial).
pub fn invariants(s: &[[f64; 3]; 3]) -> (f64, f64, f64) {
    let p = (s[0][0] + s[1][1] + s[2][2]) / 3.0;
    let q = s[2][2] - 0.5 * (s[0][0] + s[1][1]);
    (p, q, if p > 0.0 { q / p } else { 0.0 })
}

/// Mechanical coordination (2C − N₁)/(N − N₀ − N₁); 0 when every particle is a rattler.
pub fn mechanical_coordination(contacts: usize, n: usize, n0: usize, n1: usize) -> f64 {
    let den = n.saturating_sub(n0 + n1);
    if den == 0 {
        0.0
    } else {
        (2.0 * contacts as f64 - n1 as f64) / den as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invariants_table() {
        // (σ11, σ22, σ33) → (p, q, q/p)
        let table = [
            ([1.0, 1.0, 1.0], (1.0, 0.0, 0.0)),
            ([1.0, 1.0, 4.0], (2.0, 3.0, 1.5)),
            ([0.0, 0.0, 0.0], (0.0, 0.0, 0.0)),
        ];
        for (d, (p, q, r)) in table {
            let s = [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]];
            let (pp, qq, rr) = invariants(&s);
            assert!((pp - p).abs() < 1e-15 && (qq - q).abs() < 1e-15 && (rr - r).abs() < 1e-15);
        }
    }

    #[test]
    fn mechanical_coordination_removes_rattlers() {
        // 4 particles: a triangle (3 contacts) plus one rattler with none
        assert_eq!(mechanical_coordination(3, 4, 1, 0), 2.0);
        assert_eq!(mechanical_coordination(0, 4, 4, 0), 0.0);
        // a chain end with one contact counts out: 2 contacts, 3 particles, two ends
        assert_eq!(mechanical_coordination(2, 3, 0, 2), 2.0);
    }
}
