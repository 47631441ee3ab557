//! The world of a cell behind one object-safe trait, so that a [`super::Cell`] holds any of the
//! host's kernel configurations and is compiled once.

use dimdem_core::{Backend, CellControl, ConfigError, Damping, Real, StepError, World};

use crate::shim::Shim;
use crate::view::View;

/// What a cell does to its world: the controls, the step, the state's words.
pub(crate) trait Driven: View + Send + Sync {
    /// the control in force
    fn control(&self) -> CellControl;
    /// a new control (the servo starts afresh)
    fn set_control(&mut self, control: CellControl) -> Result<(), ConfigError>;
    /// the damping of the steps to come
    fn set_damping(&mut self, damping: Damping, damp_rotations: bool) -> Result<(), ConfigError>;
    /// Cundall's local damping α_l of the steps to come
    fn set_local_damping(&mut self, alpha: f64) -> Result<(), ConfigError>;
    /// the restitution e of the contact dashpots of the steps to come
    fn set_restitution(&mut self, e: f64) -> Result<(), ConfigError>;
    /// one step, its events to `shim`; a refused step leaves the state as it was
    fn step(&mut self, shim: &mut Shim) -> Result<(), StepError>;
    /// Δt̃ of the next step
    fn dt(&self) -> f64;
    /// Δt̃ of the step just taken
    fn dt_prev(&self) -> f64;
    /// Δt̃/Δt̃_crit of the rigorous bound at the present contacts
    fn dt_over_dt_crit(&self) -> f64;
    /// strains measured from here on
    fn reset_strain_reference(&mut self);
    /// the kernel's whole state ([`World::save`])
    fn save(&mut self) -> Vec<u64>;
    /// the world as a [`View`]
    fn view(&self) -> &dyn View;
}

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> Driven for World<R, N, P, B, PR> {
    fn control(&self) -> CellControl {
        *World::control(self)
    }
    fn set_control(&mut self, control: CellControl) -> Result<(), ConfigError> {
        World::set_control(self, control)
    }
    fn set_damping(&mut self, damping: Damping, damp_rotations: bool) -> Result<(), ConfigError> {
        World::set_damping(self, damping, damp_rotations)
    }
    fn set_local_damping(&mut self, alpha: f64) -> Result<(), ConfigError> {
        World::set_local_damping(self, alpha)
    }
    fn set_restitution(&mut self, e: f64) -> Result<(), ConfigError> {
        World::set_restitution(self, e)
    }
    fn step(&mut self, shim: &mut Shim) -> Result<(), StepError> {
        self.step_with(shim)
    }
    fn dt(&self) -> f64 {
        World::dt(self)
    }
    fn dt_prev(&self) -> f64 {
        World::dt_prev(self)
    }
    fn dt_over_dt_crit(&self) -> f64 {
        World::dt_over_dt_crit(self)
    }
    fn reset_strain_reference(&mut self) {
        World::reset_strain_reference(self);
    }
    fn save(&mut self) -> Vec<u64> {
        let mut words = vec![0; self.state_words()];
        let used = World::save(self, &mut words).unwrap_or(0);
        words.truncate(used);
        words
    }
    fn view(&self) -> &dyn View {
        self
    }
}
