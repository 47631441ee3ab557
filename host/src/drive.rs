//! How a strain-controlled stage ends: at its `until_*` strain, after its duration, or after
//! its cycles ([`Drive`]), and the measure each kind is driven by ([`controlled`]).
//!
//! A cyclic stage goes 0 → +A → −A → 0 in the sense of its rate (A the strain amplitude, or
//! the stress amplitude of q or τ), reversing its controlled rate at ±A; a cycle is complete
//! when it comes back through 0, and the stage ends after `cycles` of them.
//!
//! A stage with a `ramp_strain` ε_r starts its rate from zero ([`ramp`]): the rate is
//! ε̇·s(t/t_r), s(x) = x²·(3 − 2x) (smoothstep: no jump in the rate nor in its derivative at
//! either end) over t_r = 2·ε_r/|ε̇|, so that the ramp strains the cell by ε_r (∫₀¹ s = ½), and
//! the stage takes ε_r/|ε̇| longer to reach its target than it would at once.

use dimdem_core::{Cell, Measures, Number, SHEAR_AXES};
use serde::{Deserialize, Serialize};

use crate::resolve::Stage;
use crate::scene::StageKind;
use crate::view::View;

/// What the stage does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// go on
    Continue,
    /// reverse the controlled rate (the stage's control in [`Drive::direction`])
    Reverse,
    /// the stage is done
    Done,
}

/// The state of a stage's drive (checkpointed with the run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Drive {
    /// +1 or −1: the sign the stage's rate is applied with now
    pub direction: f64,
    /// 0: towards +A, 1: towards −A, 2: back towards 0
    pub phase: u8,
    /// full cycles done
    pub cycles_done: u32,
    /// t̃ at the start of the stage
    pub start_time: f64,
    /// how far the stresses the stage holds have departed from their targets
    #[serde(default)]
    pub held: crate::held::Drift,
}

impl Default for Drive {
    fn default() -> Self {
        Self::starting_at(0.0)
    }
}

/// The shear plane of a stage, (i, j) with v_i = γ̇·x_j: a simple shear's; a deformation's
/// largest off-diagonal component L_ij of its velocity gradient (the first of equals); else xz.
pub fn plane(st: &Stage) -> (usize, usize) {
    if let Some(p) = st.plane {
        return p;
    }
    let l = &st.velocity_gradient;
    let mut best = ((0, 2), 0.0f64);
    if st.kind == StageKind::Deformation {
        for i in 0..3 {
            for j in (0..3).filter(|&j| j != i) {
                if l[i][j].abs() > best.1 {
                    best = ((i, j), l[i][j].abs());
                }
            }
        }
    }
    best.0
}

/// Whether a stage is driven in a shear plane ([`plane`]): a simple shear, or a deformation
/// with an off-diagonal velocity gradient.
pub fn shears_a_plane(st: &Stage) -> bool {
    match st.kind {
        StageKind::SimpleShear => true,
        StageKind::Deformation => (0..3).any(|i| (0..3).any(|j| i != j && st.velocity_gradient[i][j] != 0.0)),
        _ => false,
    }
}

/// τ = −σ_ij (symmetric part) on the plane (i, j): positive when it resists v_i = γ̇·x_j.
pub fn shear_stress(m: &Measures, (i, j): (usize, usize)) -> f64 {
    // 0 − x, not −x: a state without shear stress has τ = 0, not −0
    0.0 - 0.5 * (m.stress[i][j] + m.stress[j][i])
}

/// The strain and the stress a stage is driven by: ε_a and q for axial stages, γ = F_ij and
/// τ = −σ_ij for simple shear (both 0 for other kinds), from the cell and the stress of the
/// last force evaluation (`diag`, `shear` as [`dimdem_core::World::stress_now`]).
pub fn controlled(st: &Stage, (diag, shear): ([f64; 3], [f64; 3]), cell: &Cell) -> (f64, f64) {
    match st.kind {
        StageKind::SimpleShear => {
            let (i, j) = plane(st);
            let k = SHEAR_AXES.iter().position(|&p| p == (i.min(j), i.max(j))).unwrap_or(2);
            (cell.f[i][j], -shear[k])
        }
        k if k.is_shear() => (cell.strain()[2], diag[2] - 0.5 * (diag[0] + diag[1])),
        _ => (0.0, 0.0),
    }
}

/// The factor s ∈ [0, 1] on the rate of stage `st` at t̃ = `time` (see the module docs): 1
/// without a ramp and after it. Polynomial, so the same bits on every target.
pub fn ramp(st: &Stage, start_time: f64, time: f64) -> f64 {
    if st.ramp_strain <= 0.0 || st.strain_rate == 0.0 {
        return 1.0;
    }
    let t_r = 2.0 * st.ramp_strain / st.strain_rate.abs();
    let x = (time - start_time) / t_r;
    if x >= 1.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x * x * (3.0 - 2.0 * x)
    }
}

impl Drive {
    /// The factor on the stage's rate for the step from t̃ = `time` of length `dt`, taken at
    /// the step's middle ([`ramp`]).
    pub fn ramp(&self, st: &Stage, time: f64, dt: f64) -> f64 {
        ramp(st, self.start_time, time + 0.5 * dt)
    }

    /// The drive of a stage starting at t̃ = `time`.
    pub fn starting_at(time: f64) -> Self {
        Self { direction: 1.0, phase: 0, cycles_done: 0, start_time: time, held: crate::held::Drift::default() }
    }

    /// The current cycle, 1-based, for a cyclic stage (0 otherwise; the last once all are
    /// done).
    pub fn cycle(&self, st: &Stage) -> u32 {
        st.cyclic.map_or(0, |c| (self.cycles_done + 1).min(c.cycles))
    }

    /// What a strain-controlled stage does after a step that left it with `stress`
    /// ([`controlled`]) in `cell` at t̃ = `time`; stages ended by their stress or UFR always
    /// continue here.
    pub fn update(&mut self, st: &Stage, stress: ([f64; 3], [f64; 3]), cell: &Cell, time: f64) -> Action {
        if st.kind == StageKind::Deformation {
            // (the same test whatever the rounding of the accumulated time: a step less than
            // 1e-9 of the duration short counts as there)
            let elapsed = time - self.start_time;
            return if elapsed >= st.duration * (1.0 - 1e-9) { Action::Done } else { Action::Continue };
        }
        if !st.kind.is_sheared() {
            return Action::Continue;
        }
        let sense = st.strain_rate.signum();
        let (strain, stress) = controlled(st, stress, cell);
        let Some(c) = st.cyclic else {
            let e = strain * sense;
            return if e >= st.until_axial_strain * sense { Action::Done } else { Action::Continue };
        };
        let x = if c.by_stress { stress } else { strain } * sense;
        match self.phase {
            0 if x >= c.amplitude => {
                self.phase = 1;
                self.direction = -1.0;
                Action::Reverse
            }
            1 if x <= -c.amplitude => {
                self.phase = 2;
                self.direction = 1.0;
                Action::Reverse
            }
            2 if x >= 0.0 => {
                self.cycles_done += 1;
                self.phase = 0;
                if self.cycles_done >= c.cycles {
                    Action::Done
                } else {
                    Action::Continue
                }
            }
            _ => Action::Continue,
        }
    }
}

/// A stage's step budget.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Budget {
    /// steps remain
    Left,
    /// `max_steps` taken by a relax stage that has no UFR to reach: it ends there
    Done,
    /// `max_steps` taken short of the end condition: what was not reached, with the budget
    /// and the state
    Exhausted(String),
}

/// Steps between the end checks of the stages ended by their stress and UFR (isotropic,
/// relax): a schedule of their own, so that how often a run is written (`output_every`,
/// `--vtk-every`, checkpoints) changes nothing it computes.
pub const CHECK_EVERY: u64 = 10;

impl Drive {
    /// What stage `st` does before its step `k` (from 0) in the world `w`, its stress and UFR
    /// ends checked every [`CHECK_EVERY`] steps: the one place every stage kind's end
    /// condition and cyclic reversal is decided.
    pub fn next(&mut self, st: &Stage, k: u64, w: &dyn View) -> Action {
        if st.kind.is_shear() || matches!(st.kind, StageKind::SimpleShear | StageKind::Deformation) {
            return self.update(st, w.stress_now(), w.cell(), w.time());
        }
        if k > 0 && k % CHECK_EVERY == 0 {
            let m = w.measure();
            let stress_ok = st.kind != StageKind::Isotropic
                || (0..3).all(|a| (m.stress[a][a] - st.stress).abs() <= 0.01 * st.stress);
            if stress_ok && st.ufr_below.is_some_and(|u| m.ufr < u) {
                return Action::Done;
            }
        }
        Action::Continue
    }

    /// The stage's step budget before its step `k`.
    pub fn budget(&self, st: &Stage, k: u64, w: &dyn View) -> Budget {
        if k < st.max_steps {
            return Budget::Left;
        }
        if st.kind == StageKind::Relax && st.ufr_below.is_none() {
            return Budget::Done;
        }
        let m = w.measure();
        let n = st.max_steps;
        Budget::Exhausted(match st.kind {
            StageKind::Isotropic => format!(
                "the servo did not reach stress {} with UFR < {} within max_steps = {n} (p = {:.5e}, UFR = {:.4})",
                Number(st.stress),
                Number(st.ufr_below.unwrap_or(0.01)),
                m.p,
                m.ufr
            ),
            StageKind::Relax => format!(
                "UFR did not fall below {} within max_steps = {n} (UFR = {:.4})",
                Number(st.ufr_below.unwrap_or(0.0)),
                m.ufr
            ),
            StageKind::Deformation => {
                format!("duration {} T0 not reached within max_steps = {n}", Number(st.duration))
            }
            _ if st.cyclic.is_some() => format!(
                "{} cycles not completed within max_steps = {n} ({} done)",
                st.cyclic.map_or(0, |c| c.cycles),
                self.cycles_done
            ),
            StageKind::SimpleShear => format!(
                "shear strain {} not reached within max_steps = {n} (gamma = {:.5})",
                Number(st.until_axial_strain),
                controlled(st, w.stress_now(), w.cell()).0
            ),
            _ => format!(
                "axial strain {} not reached within max_steps = {n} (eps_a = {:.5})",
                Number(st.until_axial_strain),
                m.eps_a
            ),
        })
    }

    /// The steps stage `st` will take at Δt̃ = `dt` when that is known beforehand: a
    /// strain-controlled stage to its target strain, a deformation for its duration.
    pub fn expected_steps(st: &Stage, dt: f64) -> Option<u64> {
        if st.cyclic.is_none() && st.kind.is_sheared() {
            // a ramp takes t_r = 2·ε_r/|ε̇| for the strain ε_r
            let strain = st.until_axial_strain.abs() + st.ramp_strain;
            Some((strain / (st.strain_rate * dt)).abs().ceil() as u64)
        } else if st.kind == StageKind::Deformation {
            Some((st.duration / dt).ceil() as u64)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resolve::Cyclic;

    #[test]
    fn a_ramp_rises_smoothly_and_strains_the_cell_by_its_ramp_strain() {
        let mut st = crate::resolve::tests::stage(StageKind::Triaxial);
        st.strain_rate = -2e-5;
        st.ramp_strain = 1e-3;
        let t_r = 2.0 * 1e-3 / 2e-5;
        assert_eq!((ramp(&st, 5.0, 5.0), ramp(&st, 5.0, 5.0 + t_r), ramp(&st, 5.0, 1e9)), (0.0, 1.0, 1.0));
        assert_eq!(ramp(&st, 5.0, 5.0 + 0.5 * t_r), 0.5);
        // the midpoint sum of the rate over the ramp is the ramp strain, to the rule's O(h²)
        let n = 1000;
        let h = t_r / n as f64;
        let strain: f64 = (0..n).map(|k| st.strain_rate.abs() * ramp(&st, 0.0, (k as f64 + 0.5) * h) * h).sum();
        assert!((strain / st.ramp_strain - 1.0).abs() < 1e-6, "{strain}");
        // monotone, and without a ramp always 1
        let s: Vec<f64> = (0..=n).map(|k| ramp(&st, 0.0, k as f64 * h)).collect();
        assert!(s.windows(2).all(|w| w[1] >= w[0]));
        st.ramp_strain = 0.0;
        assert_eq!(ramp(&st, 5.0, 5.0), 1.0);
    }

    #[test]
    fn a_cycle_goes_up_down_and_back_through_zero() {
        // a simple shear cycled twice by γ, amplitude 2⁻⁷, in steps of 2⁻⁹ (exact in binary),
        // its rate negative (the first half cycle goes to −A): it reverses at ±A and ends at
        // the second return through 0, after 2·16 increments
        let mut st = crate::resolve::tests::stage(StageKind::SimpleShear);
        st.plane = Some((0, 1));
        st.strain_rate = -1e-5;
        let a = 1.0 / 128.0;
        st.cyclic = Some(Cyclic { cycles: 2, amplitude: a, by_stress: false });
        let mut d = Drive::default();
        let mut cell = Cell::new([10.0; 3]).unwrap();
        let mut actions = Vec::new();
        let mut extreme = 0.0f64;
        for _ in 0..100 {
            let act = d.update(&st, ([0.0; 3], [0.0; 3]), &cell, 0.0);
            actions.push(act);
            if act == Action::Done {
                break;
            }
            cell.f[0][1] += d.direction * st.strain_rate.signum() / 512.0;
            extreme = extreme.max(cell.f[0][1].abs());
        }
        let reversals = actions.iter().filter(|x| **x == Action::Reverse).count();
        assert_eq!(reversals, 4);
        assert_eq!(actions.last(), Some(&Action::Done));
        assert_eq!((d.cycles_done, d.cycle(&st)), (2, 2));
        assert_eq!(cell.f[0][1], 0.0);
        assert_eq!(extreme, a);
        assert_eq!(actions.len(), 2 * 16 + 1);
        // the first reversal came at γ = −A (the rate's sense)
        let first = actions.iter().position(|x| *x == Action::Reverse).unwrap();
        assert_eq!(first, 4);
    }
}
