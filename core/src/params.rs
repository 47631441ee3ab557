//! [`Params`]: the dimensionless parameters of a world, and how the mass damping
//! ([`Damping`]) is given. Validated once, by [`Params::validate`]; everything derived from
//! them (α̃, Δt̃) is resolved by the world when its particles are known ([`crate::World::prepare`]).

use crate::{ConfigError, Material, ServoGains, StabilityPolicy};

/// How the mass-damping coefficient is given (paper eq. 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// Damping ratio ξ ≥ 0: α̃ = 2·ξ·ω̃_max = 2·ξ/R̃_min (4ξ at the default L0).
    Ratio(f64),
    /// The dimensionless coefficient α̃ = α·T0 ≥ 0 directly.
    Coefficient(f64),
}

impl Damping {
    /// The coefficient α̃ it gives for spheres down to R̃_min `r_min` ([`crate::alpha_tilde`]
    /// for a ratio; 0 while `r_min` is unknown, an empty world's infinity).
    pub fn alpha(self, r_min: f64) -> f64 {
        match self {
            Self::Coefficient(a) => a,
            Self::Ratio(xi) if r_min.is_finite() => crate::alpha_tilde(xi, r_min),
            Self::Ratio(_) => 0.0,
        }
    }
}

/// How the step Δt̃ = Δt/T0 is given (paper eqs. 7–10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// Δt̃ itself (> 0).
    Absolute(f64),
    /// A fraction f > 0 of the paper's critical step: Δt̃ = f·Δt̃_c with Δt̃_c = 2·R̃_min
    /// (eq. 10; = 1 at the default L0 = 2·R_min), resolved from the particles at
    /// [`crate::World::prepare`], as [`Damping::Ratio`] is.
    FractionOfPaper(f64),
    /// The largest step that is provably stable, with a margin: after every force evaluation
    /// Δt̃ = `safety`·Δt̃_crit, Δt̃_crit = 2/ω̃_b the rigorous bound of the current contacts
    /// ([`crate::stability`]), grown by at most [`ADAPTIVE_GROWTH`] per step and cut at once
    /// when the bound falls, at most [`ADAPTIVE_MAX_OVER_PAPER`] times the paper's Δt̃_c and
    /// small enough that the cell strains at most 0.9·[`crate::MAX_STRAIN_PER_STEP`] per
    /// step. 0 < safety < 1 (default [`ADAPTIVE_SAFETY`]). The stability policy is then the
    /// rigorous bound's (the paper's Δt̃_c is what the step is meant to exceed where it can).
    /// The first step is `safety`·Δt̃_c, cut by the bound of the starting contacts.
    Adaptive {
        /// Δt̃/Δt̃_crit aimed at, 0 < safety < 1
        safety: f64,
    },
}

/// The default `safety` of [`TimeStep::Adaptive`], Δt̃/Δt̃_crit = 0.8: a fifth of the bound
/// kept in reserve. It is also the margin a fixed step must have kept, on every replica, for
/// `dimdem advise` to recommend it (a fixed step closer to the bound may be refused on another
/// packing of the same scene).
pub const ADAPTIVE_SAFETY: f64 = 0.8;

/// The default damping ratio ξ = 0.1 of [`Damping::Ratio`] (the paper's: α = 2·ξ·ω_max).
pub const DEFAULT_DAMPING_RATIO: f64 = 0.1;

/// The default Verlet skin, 0.1 L0: pairs within R_i + R_j + skin are listed.
pub const DEFAULT_SKIN: f64 = 0.1;

/// The most an adaptive step grows from one step to the next (a factor): slow enough that the
/// leapfrog with variable steps stays second order, fast enough to follow a packing that
/// softens.
pub const ADAPTIVE_GROWTH: f64 = 1.02;

/// The largest adaptive step, in units of the paper's Δt̃_c (a ceiling for a packing with no
/// contact, whose rigorous bound is infinite; a dense one never reaches it).
pub const ADAPTIVE_MAX_OVER_PAPER: f64 = 4.0;

impl TimeStep {
    /// The step Δt̃ for the smallest radius `r_min` (L0): the one place the fraction of the
    /// paper's Δt̃_c becomes a step (for an adaptive step, the first step before the bound of
    /// the starting contacts cuts it).
    pub fn resolve(self, r_min: f64) -> f64 {
        match self {
            Self::Absolute(dt) => dt,
            Self::FractionOfPaper(f) => f * crate::dt_crit_paper_tilde(r_min),
            Self::Adaptive { safety } => safety * crate::dt_crit_paper_tilde(r_min),
        }
    }
    /// `true` for [`Self::Adaptive`].
    pub fn is_adaptive(self) -> bool {
        matches!(self, Self::Adaptive { .. })
    }
}

/// Dimensionless parameters of a world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// ν and μ (defaults 0.3, 0.5)
    pub material: Material,
    /// mass damping (default ξ = 0.1)
    pub damping: Damping,
    /// Cundall's local non-viscous damping α_l, 0 ≤ α_l < 1 (default 0: none; Yade scripts
    /// use 0.05–0.4, PFC 0.7 for static problems), on every component of the force and
    /// torque ([`crate::local_damping`]); it combines with the mass damping
    pub local_damping: f64,
    /// whether the mass damping also acts on the spins (default `false`: the paper's eqs. 2–5
    /// damp the translational motion only; with friction the tangential forces still drain
    /// the spins through the damped translations)
    pub damp_rotations: bool,
    /// the step Δt̃ = Δt/T0 (default `Absolute(0.2)`, a fifth of the paper's Δt̃_c at the
    /// default L0)
    pub time_step: TimeStep,
    /// stability policy (default [`StabilityPolicy::Paper`])
    pub policy: StabilityPolicy,
    /// Verlet skin (L0, default 0.1): pairs within R_i + R_j + skin are listed
    pub skin: f64,
    /// servo gains (dimensionless)
    pub servo: ServoGains,
    /// a general cell is re-mapped when a cell vector leans over another by more than this
    /// fraction of it (default [`crate::FLIP_TILT`]; at least 0.5; ∞ never flips, which is
    /// valid while every perpendicular width stays above twice the largest cut-off)
    pub flip_tilt: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            material: Material::default(),
            damping: Damping::Ratio(DEFAULT_DAMPING_RATIO),
            local_damping: 0.0,
            damp_rotations: false,
            time_step: TimeStep::Absolute(0.2),
            policy: StabilityPolicy::Paper,
            skin: DEFAULT_SKIN,
            servo: ServoGains::default(),
            flip_tilt: crate::FLIP_TILT,
        }
    }
}

impl Params {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.material.validate()?;
        let nonneg = |name, v: f64| {
            if !v.is_finite() {
                Err(ConfigError::NonFinite(name))
            } else if v < 0.0 {
                Err(ConfigError::OutOfRange { name, value: v, min: 0.0, max: f64::INFINITY })
            } else {
                Ok(())
            }
        };
        match self.damping {
            Damping::Ratio(x) => nonneg("damping_ratio", x)?,
            Damping::Coefficient(a) => nonneg("alpha", a)?,
        }
        if !self.local_damping.is_finite() {
            return Err(ConfigError::NonFinite("local_damping"));
        }
        if !(self.local_damping >= 0.0 && self.local_damping < 1.0) {
            let value = self.local_damping;
            return Err(ConfigError::OutOfRange { name: "local_damping", value, min: 0.0, max: 1.0 });
        }
        let positive = |name, v: f64| {
            if !v.is_finite() {
                Err(ConfigError::NonFinite(name))
            } else if v <= 0.0 {
                Err(ConfigError::NonPositive(name))
            } else {
                Ok(())
            }
        };
        match self.time_step {
            TimeStep::Absolute(dt) => positive("dt", dt)?,
            TimeStep::FractionOfPaper(f) => positive("dt_over_dt_c", f)?,
            TimeStep::Adaptive { safety } => {
                if !safety.is_finite() {
                    return Err(ConfigError::NonFinite("safety"));
                }
                if !(safety > 0.0 && safety < 1.0) {
                    return Err(ConfigError::OutOfRange { name: "safety", value: safety, min: 0.0, max: 1.0 });
                }
            }
        }
        positive("skin", self.skin)?;
        positive("servo_relaxation", self.servo.relaxation)?;
        positive("servo_integral_ratio", self.servo.integral_ratio)?;
        if self.flip_tilt.is_nan() || self.flip_tilt < 0.5 {
            let value = self.flip_tilt;
            return Err(ConfigError::OutOfRange { name: "flip_tilt", value, min: 0.5, max: f64::INFINITY });
        }
        Ok(())
    }
}
