//! Typed errors. Each names the parameter or quantity at fault and, where it helps, what is
//! allowed. None of the kernel's functions panics; every failure is one of these.

use crate::Number;
use core::fmt;

/// A configuration value, particle or cell the kernel cannot accept.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// The named value must be finite and > 0.
    NonPositive(&'static str),
    /// The named value must be finite.
    NonFinite(&'static str),
    /// The named value must lie in `[min, max]` (or the open end stated in the message).
    OutOfRange {
        /// parameter name
        name: &'static str,
        /// the value given
        value: f64,
        /// smallest allowed
        min: f64,
        /// largest allowed
        max: f64,
    },
    /// The radii span a size ratio the neighbour search is not built for.
    SizeRatio {
        /// R_max/R_min of the particles
        ratio: f64,
        /// the largest supported ratio, [`crate::MAX_SIZE_RATIO`]
        max: f64,
    },
    /// A cell side is too short for the minimum-image convention with these particles.
    CellTooSmall {
        /// axis 0, 1, 2 (x, y, z)
        axis: usize,
        /// side length (L0)
        side: f64,
        /// smallest allowed side: twice the largest pair cut-off 2·R_max + skin (L0)
        min: f64,
    },
    /// The world holds no particle.
    Empty,
    /// `rolling_friction` > 0 in a world type with no room for the rolling history
    /// (`World<R, N, P, B, PR>` with `PR` < `P`).
    RollingHistory {
        /// the world's rolling-history capacity `PR`
        capacity: usize,
        /// the pair capacity `P` it must equal
        needed: usize,
    },
    /// The named choice is not available on this machine (or in this build).
    Unsupported {
        /// parameter name
        name: &'static str,
        /// the value asked for
        value: &'static str,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonPositive(n) => write!(f, "`{n}` must be a finite number greater than 0"),
            Self::NonFinite(n) => write!(f, "`{n}` must be a finite number"),
            Self::OutOfRange { name, value, min, max } => {
                write!(f, "`{name}` = {} is out of range: allowed {} to {}", Number(value), Number(min), Number(max))
            }
            Self::SizeRatio { ratio, max } => {
                write!(f, "size ratio R_max/R_min = {} exceeds the supported maximum {max}", Number(ratio))
            }
            Self::CellTooSmall { axis, side, min } => write!(
                f,
                "cell side {} = {} (L0) is below the minimum-image limit {} = 2·(2·R_max + skin)",
                ["x", "y", "z"][axis % 3],
                Number(side),
                Number(min)
            ),
            Self::Empty => write!(f, "the world holds no particle"),
            Self::RollingHistory { capacity, needed } => write!(
                f,
                "`rolling_friction` > 0 needs the rolling history of every pair: capacity {capacity}, needed {needed}"
            ),
            Self::Unsupported { name, value } => write!(f, "`{name}` = {value} is not available on this machine"),
        }
    }
}

impl core::error::Error for ConfigError {}

/// Which stability bound refused a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// The paper's Δt̃_c = 2·R̃_min (eqs. 7–10).
    Paper,
    /// The rigorous bound 2/ω̃_b from the current contacts ([`crate::stability`]).
    Rigorous,
}

/// Why a step was refused. After any `Err`, the world's state is exactly what it was
/// before the call (positions, velocities, spins, contact histories, cell, servo).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// Δt̃ exceeds the bound the policy enforces.
    Unstable {
        /// the step Δt̃
        dt: f64,
        /// the bound Δt̃_crit it exceeds
        dt_crit: f64,
        /// which bound
        bound: Bound,
    },
    /// The step would produce a non-finite value (named) at a particle.
    NonFinite {
        /// which quantity
        what: &'static str,
        /// particle index
        particle: usize,
    },
    /// A particle would move farther in one step than R̃_min, the smallest radius (the L1 norm
    /// of its translation, or of its surface's motion by spin): the dynamics has blown up or
    /// the step is far too large.
    TooFast {
        /// particle index
        particle: usize,
        /// displacement this step (L0)
        displacement: f64,
        /// the limit, R̃_min (L0)
        limit: f64,
    },
    /// The deforming cell would become shorter than the minimum-image limit.
    CellTooSmall {
        /// axis 0, 1, 2
        axis: usize,
        /// side after the step (L0)
        side: f64,
        /// smallest allowed side (L0)
        min: f64,
    },
    /// The neighbour list needs more pair slots than the capacity `P`.
    PairCapacity {
        /// pairs needed
        needed: usize,
        /// capacity `P`
        capacity: usize,
    },
    /// One particle has more neighbours than the rebuild's fixed buffer holds.
    NeighbourOverflow {
        /// particle index
        particle: usize,
        /// limit, [`crate::MAX_NEIGHBOURS`]
        limit: usize,
    },
    /// The world is not valid to step (no particles, or configuration refused).
    Config(ConfigError),
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Unstable { dt, dt_crit, bound } => write!(
                f,
                "step dt = {} exceeds the {} stability bound dt_crit = {} (dt/dt_crit = {})",
                Number(dt),
                match bound {
                    Bound::Paper => "paper's",
                    Bound::Rigorous => "rigorous contact-based",
                },
                Number(dt_crit),
                Number(dt / dt_crit)
            ),
            Self::NonFinite { what, particle } => {
                write!(f, "non-finite {what} at particle {particle}; state kept at the last good step")
            }
            Self::TooFast { particle, displacement, limit } => write!(
                f,
                "particle {particle} would move {} in one step, more than R_min = {}: the run is blowing up",
                Number(displacement),
                Number(limit)
            ),
            Self::CellTooSmall { axis, side, min } => write!(
                f,
                "cell side {} would shrink to {}, below the minimum-image limit {}",
                ["x", "y", "z"][axis % 3],
                Number(side),
                Number(min)
            ),
            Self::PairCapacity { needed, capacity } => {
                write!(f, "neighbour list needs {needed} pair slots but capacity P = {capacity}")
            }
            Self::NeighbourOverflow { particle, limit } => {
                write!(f, "particle {particle} has more than {limit} neighbours (size ratio too large?)")
            }
            Self::Config(e) => write!(f, "invalid world: {e}"),
        }
    }
}

impl core::error::Error for StepError {}

impl From<ConfigError> for StepError {
    fn from(e: ConfigError) -> Self {
        Self::Config(e)
    }
}

/// A fixed-capacity buffer is full: carries what was refused (heapless style).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapacityError<T> {
    /// the value that did not fit
    pub refused: T,
    /// the capacity that was reached
    pub capacity: usize,
}

impl<T> fmt::Display for CapacityError<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "capacity {} reached", self.capacity)
    }
}

impl<T: fmt::Debug> core::error::Error for CapacityError<T> {}

/// Why a particle could not be added.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AddError<T> {
    /// The particle store is full.
    Full(CapacityError<T>),
    /// The particle's data is invalid.
    Invalid(ConfigError),
}

impl<T> fmt::Display for AddError<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Full(e) => write!(f, "particle refused: {e}"),
            Self::Invalid(e) => write!(f, "particle refused: {e}"),
        }
    }
}

impl<T: fmt::Debug> core::error::Error for AddError<T> {}
