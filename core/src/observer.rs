//! Diagnostics leave the kernel through this trait, never by printing: the host implements
//! it with std (its "defmt-free std shim"), firmware can count events or ignore them.

use crate::Bound;

/// Something worth knowing that happened during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Event {
    /// The neighbour list was rebuilt.
    NeighbourRebuild {
        /// step index after which it happened
        step: u64,
        /// pairs now listed
        pairs: usize,
    },
    /// Δt̃/Δt̃_crit (the rigorous bound) entered a new tenth: 0.5, 0.6, … 0.9, or fell back.
    StabilityMargin {
        /// step index
        step: u64,
        /// Δt̃ over the rigorous Δt̃_crit
        dt_over_dt_crit: f64,
    },
    /// The rigorous bound fell below the paper's Δt̃_c: the heuristic is no longer safe.
    HeuristicUnsafe {
        /// step index
        step: u64,
        /// the rigorous Δt̃_crit
        dt_rigorous: f64,
        /// the paper's Δt̃_c
        dt_paper: f64,
    },
    /// A stress-controlled component came within 1 % of its target (a shear component: within
    /// 1 % of the mean stress).
    ServoConverged {
        /// step index
        step: u64,
        /// axis 0, 1, 2, or shear component 3, 4, 5 (yz, xz, xy)
        axis: usize,
        /// measured σ̃
        stress: f64,
    },
    /// The cell was re-mapped to its less skewed twin ([`crate::Cell::reduced`]).
    Flip {
        /// step index after which it happened
        step: u64,
        /// flips since the world was built
        flips: u64,
    },
    /// A step was refused.
    Refused {
        /// step index
        step: u64,
        /// which bound, if a stability refusal
        bound: Option<Bound>,
    },
}

/// Receives [`Event`]s. Every method has a default that ignores the event.
pub trait Observer {
    /// Called for every event, in order.
    fn event(&mut self, _event: Event) {}
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// Counts events by kind (useful on targets with no output at all).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EventCounts {
    /// neighbour rebuilds
    pub rebuilds: u64,
    /// stability margin changes
    pub margins: u64,
    /// heuristic-unsafe warnings
    pub heuristic_unsafe: u64,
    /// servo convergences
    pub servo_converged: u64,
    /// refused steps
    pub refused: u64,
    /// flips of the cell
    pub flips: u64,
}

impl Observer for EventCounts {
    fn event(&mut self, e: Event) {
        match e {
            Event::NeighbourRebuild { .. } => self.rebuilds += 1,
            Event::StabilityMargin { .. } => self.margins += 1,
            Event::HeuristicUnsafe { .. } => self.heuristic_unsafe += 1,
            Event::ServoConverged { .. } => self.servo_converged += 1,
            Event::Refused { .. } => self.refused += 1,
            Event::Flip { .. } => self.flips += 1,
        }
    }
}
