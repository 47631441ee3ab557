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

/// How the step Δt̃ = Δt/T0 is given (paper eqs. 7–10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// Δt̃ itself (> 0).
    Absolute(f64),
    /// A fraction f > 0 of the paper's critical step: Δt̃ = f·Δt̃_c with Δt̃_c = 2·R̃_min
    /// (eq. 10; = 1 at the default L0 = 2·R_min), resolved from the particles at
    /// [`crate::World::prepare`], as [`Damping::Ratio`] is.
    FractionOfPaper(f64),
}

impl TimeStep {
    /// The step Δt̃ for the smallest radius `r_min` (L0): the one place the fraction of the
    /// paper's Δt̃_c becomes a step.
    pub fn resolve(self, r_min: f64) -> f64 {
        match self {
            Self::Absolute(dt) => dt,
            Self::FractionOfPaper(f) => f * crate::dt_crit_paper_tilde(r_min),
        }
    }
}

/// Dimensionless parameters of a world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// ν and μ (defaults 0.3, 0.5)
    pub material: Material,
    /// mass damping (default ξ = 0.1)
    pub damping: Damping,
    /// the step Δt̃ = Δt/T0 (default `Absolute(0.2)`, a fifth of the paper's Δt̃_c at the
    /// default L0)
    pub time_step: TimeStep,
    /// stability policy (default [`StabilityPolicy::Paper`])
    pub policy: StabilityPolicy,
    /// Verlet skin (L0, default 0.1): pairs within R_i + R_j + skin are listed
    pub skin: f64,
    /// servo gains (dimensionless)
    pub servo: ServoGains,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            material: Material::default(),
            damping: Damping::Ratio(0.1),
            time_step: TimeStep::Absolute(0.2),
            policy: StabilityPolicy::Paper,
            skin: 0.1,
            servo: ServoGains::default(),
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
        }
        positive("skin", self.skin)?;
        positive("servo_relaxation", self.servo.relaxation)?;
        positive("servo_integral_ratio", self.servo.integral_ratio)?;
        Ok(())
    }
}
