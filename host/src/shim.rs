//! The std side of the kernel's diagnostics (the "defmt-free std shim"): counts every event
//! and reports the ones a user must see on stderr, above the progress bar.

use dimdem_core::{Event, Observer};

/// Counts and forwards kernel events.
#[derive(Debug, Default)]
pub struct Shim {
    /// neighbour rebuilds
    pub rebuilds: u64,
    /// servo convergences
    pub servo_converged: u64,
    /// times the rigorous bound fell below the paper's Δt̃_c
    pub heuristic_unsafe: u64,
    /// largest Δt̃/Δt̃_crit reported
    pub worst_margin: f64,
    /// refused steps
    pub refused: u64,
    /// messages to print (drained by the caller)
    pub messages: Vec<String>,
}

impl Observer for Shim {
    fn event(&mut self, e: Event) {
        match e {
            Event::NeighbourRebuild { .. } => self.rebuilds += 1,
            Event::ServoConverged { .. } => self.servo_converged += 1,
            Event::HeuristicUnsafe { step, dt_rigorous, dt_paper } => {
                self.heuristic_unsafe += 1;
                self.messages.push(format!(
                    "warning: step {step}: the contacts' rigorous bound dt_crit = {dt_rigorous:.4} fell below the paper's dt_c = {dt_paper:.4}: the paper's estimate is no longer safe here"
                ));
            }
            Event::StabilityMargin { step, dt_over_dt_crit } if dt_over_dt_crit > self.worst_margin => {
                self.worst_margin = dt_over_dt_crit;
                if dt_over_dt_crit >= 0.9 {
                    self.messages.push(format!(
                        "warning: step {step}: dt is at {dt_over_dt_crit:.3} of the rigorous stability bound"
                    ));
                }
            }
            Event::Refused { .. } => self.refused += 1,
            _ => {}
        }
    }
}

impl Shim {
    /// Event counts as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "neighbour_rebuilds": self.rebuilds,
            "servo_converged": self.servo_converged,
            "heuristic_unsafe": self.heuristic_unsafe,
            "worst_dt_over_dt_crit": self.worst_margin,
            "refused_steps": self.refused,
        })
    }
}
