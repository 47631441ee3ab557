//! The std side of the kernel's diagnostics (the "defmt-free std shim"): counts every event
//! and reports the ones a user must see on stderr, above the progress bar.

use dimdem_core::{Event, Observer};
use serde::{Deserialize, Serialize};

/// What the run has seen so far (stored in checkpoints, so a resumed run reports the same;
/// fields in alphabetical order, the key order of `summary.json`'s `events`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// the largest Δt̃ taken
    pub dt_max: Option<f64>,
    /// the smallest Δt̃ taken
    pub dt_min: Option<f64>,
    /// flips of a sheared cell
    #[serde(default)]
    pub flips: u64,
    /// times the rigorous bound fell below the paper's Δt̃_c
    pub heuristic_unsafe: u64,
    /// neighbour rebuilds
    pub neighbour_rebuilds: u64,
    /// refused steps
    pub refused_steps: u64,
    /// servo convergences
    pub servo_converged: u64,
    /// largest Δt̃/Δt̃_crit (rigorous bound) after any step
    pub worst_dt_over_dt_crit: f64,
}

/// Counts and forwards kernel events.
#[derive(Debug, Default)]
pub struct Shim {
    /// the counts
    pub counts: Counts,
    /// messages to print (drained by the caller)
    pub messages: Vec<String>,
}

impl Observer for Shim {
    fn event(&mut self, e: Event) {
        let c = &mut self.counts;
        match e {
            Event::NeighbourRebuild { .. } => c.neighbour_rebuilds += 1,
            Event::ServoConverged { .. } => c.servo_converged += 1,
            Event::HeuristicUnsafe { step, dt_rigorous, dt_paper } => {
                c.heuristic_unsafe += 1;
                self.messages.push(format!(
                    "warning: step {step}: the contacts' rigorous bound dt_crit = {dt_rigorous:.4} fell below the paper's dt_c = {dt_paper:.4}: the paper's estimate is no longer safe here"
                ));
            }
            Event::StabilityMargin { step, dt_over_dt_crit } if dt_over_dt_crit >= 0.9 => {
                self.messages.push(format!(
                    "warning: step {step}: dt is at {dt_over_dt_crit:.3} of the rigorous stability bound"
                ));
            }
            Event::Refused { .. } => c.refused_steps += 1,
            Event::Flip { .. } => c.flips += 1,
            _ => {}
        }
    }
}

impl Shim {
    /// Takes the margin Δt̃/Δt̃_crit of a step into the worst so far.
    pub fn margin(&mut self, dt_over_dt_crit: f64) {
        let c = &mut self.counts;
        c.worst_dt_over_dt_crit = c.worst_dt_over_dt_crit.max(dt_over_dt_crit);
    }
    /// Takes a step of `dt` into the smallest and largest so far.
    pub fn step_taken(&mut self, dt: f64) {
        let c = &mut self.counts;
        c.dt_min = Some(c.dt_min.map_or(dt, |m| m.min(dt)));
        c.dt_max = Some(c.dt_max.map_or(dt, |m| m.max(dt)));
    }
}
