//! One material: Poisson ratio ν, friction coefficient μ and rolling friction coefficient μ_r;
//! E = 1 in the dimensionless scale.
//!
//! Effective moduli of the simplified Hertz–Mindlin law (docs/PHYSICS.md §4), in units of E:
//! E* = 1/(2·(1 − ν²)), G = 1/(2·(1 + ν)), G* = G/(2·(2 − ν)).

use crate::ConfigError;

/// Dimensionless material constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Poisson ratio ν, in (−1, 0.5) (default 0.3).
    pub poisson: f64,
    /// Coulomb friction coefficient μ ≥ 0 (default 0.5). μ = 0 makes the scene frictionless:
    /// no tangential history is kept and rotations are not integrated.
    pub friction: f64,
    /// Rolling friction coefficient μ_r ≥ 0 (default 0): the rolling torque is capped at
    /// μ_r·R*·F_n and its spring is k_r = 2.25·k_n·μ_r²·R*² ([`crate::rolling`], docs/PHYSICS.md
    /// §4). At 0 nothing of it is computed or stored; above 0 it needs μ > 0 (without friction
    /// the spheres do not spin) and a world with rolling-history capacity (`World<…, PR = P>`).
    pub rolling_friction: f64,
    /// Coefficient of restitution e ∈ (0, 1] of the viscous contact dashpots (default 1: none):
    /// c_n = η·√(k_n·m*), c_t = η·√(k_t·m*), η = −2·√(5/6)·ln e/√(ln²e + π²)
    /// ([`crate::dashpot`], Tsuji et al. 1992, as LIGGGHTS's `model hertz`).
    pub restitution: f64,
}

/// The default Poisson's ratio ν = 0.3 (the paper's).
pub const DEFAULT_POISSON: f64 = 0.3;

/// The default friction coefficient μ = 0.5.
pub const DEFAULT_FRICTION: f64 = 0.5;

impl Default for Material {
    /// ν = [`DEFAULT_POISSON`], μ = [`DEFAULT_FRICTION`], no rolling resistance (μ_r = 0), no
    /// dashpots (e = 1).
    fn default() -> Self {
        Self { poisson: DEFAULT_POISSON, friction: DEFAULT_FRICTION, rolling_friction: 0.0, restitution: 1.0 }
    }
}

impl Material {
    /// Checks ν ∈ (−1, 0.5), μ ∈ [0, ∞), μ_r ∈ [0, ∞) (μ_r = 0 when μ = 0) and e ∈ (0, 1].
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !self.poisson.is_finite() {
            return Err(ConfigError::NonFinite("poisson"));
        }
        if self.poisson <= -1.0 || self.poisson >= 0.5 {
            return Err(ConfigError::OutOfRange { name: "poisson", value: self.poisson, min: -1.0, max: 0.5 });
        }
        if !self.friction.is_finite() {
            return Err(ConfigError::NonFinite("friction"));
        }
        if self.friction < 0.0 {
            return Err(ConfigError::OutOfRange {
                name: "friction",
                value: self.friction,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        if !self.rolling_friction.is_finite() {
            return Err(ConfigError::NonFinite("rolling_friction"));
        }
        let max_rolling = if self.friction > 0.0 { f64::INFINITY } else { 0.0 };
        if self.rolling_friction < 0.0 || self.rolling_friction > max_rolling {
            return Err(ConfigError::OutOfRange {
                name: "rolling_friction",
                value: self.rolling_friction,
                min: 0.0,
                max: max_rolling,
            });
        }
        if !self.restitution.is_finite() {
            return Err(ConfigError::NonFinite("restitution"));
        }
        if self.restitution <= 0.0 || self.restitution > 1.0 {
            return Err(ConfigError::OutOfRange { name: "restitution", value: self.restitution, min: 0.0, max: 1.0 });
        }
        Ok(())
    }
    /// E* = 1/(2·(1 − ν²)) (units of E).
    pub fn e_star(&self) -> f64 {
        1.0 / (2.0 * (1.0 - self.poisson * self.poisson))
    }
    /// G = 1/(2·(1 + ν)) (units of E).
    pub fn shear_modulus(&self) -> f64 {
        1.0 / (2.0 * (1.0 + self.poisson))
    }
    /// G* = G/(2·(2 − ν)) (units of E).
    pub fn g_star(&self) -> f64 {
        self.shear_modulus() / (2.0 * (2.0 - self.poisson))
    }
    /// k_t/k_n = 8G*/(2E*) = 2(1 − ν)/(2 − ν): 0.8235 at ν = 0.3, in [2/3, 1] for ν ∈ [0, 0.5).
    pub fn stiffness_ratio(&self) -> f64 {
        4.0 * self.g_star() / self.e_star()
    }
    /// `true` when μ > 0.
    pub fn is_frictional(&self) -> bool {
        self.friction > 0.0
    }
    /// `true` when e < 1 (the contacts have dashpots).
    pub fn has_dashpots(&self) -> bool {
        self.restitution < 1.0
    }
    /// `true` when μ_r > 0 (rolling resistance is computed).
    pub fn has_rolling_resistance(&self) -> bool {
        self.rolling_friction > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effective_moduli_table() {
        // (ν, E*, G*, k_t/k_n)
        let table = [
            (0.0, 0.5, 0.125, 1.0),
            (0.3, 1.0 / 1.82, 1.0 / (2.6 * 3.4), 1.4 / 1.7),
            (0.25, 1.0 / 1.875, 1.0 / (2.5 * 3.5), 1.5 / 1.75),
        ];
        for (nu, es, gs, ratio) in table {
            let m = Material { poisson: nu, ..Material::default() };
            let tol = 4.0 * f64::EPSILON;
            assert!((m.e_star() - es).abs() < tol, "E* at nu={nu}");
            assert!((m.g_star() - gs).abs() < tol, "G* at nu={nu}");
            assert!((m.stiffness_ratio() - ratio).abs() < tol, "kt/kn at nu={nu}");
        }
    }

    #[test]
    fn rejects_meaningless_values() {
        // (ν, μ, μ_r, e)
        let bad = [
            (0.5, 0.5, 0.0, 1.0),
            (-1.0, 0.5, 0.0, 1.0),
            (f64::NAN, 0.5, 0.0, 1.0),
            (0.3, -0.1, 0.0, 1.0),
            (0.3, f64::INFINITY, 0.0, 1.0),
            (0.3, 0.5, -0.01, 1.0),
            (0.3, 0.5, f64::NAN, 1.0),
            (0.3, 0.0, 0.05, 1.0),
            (0.3, 0.5, 0.0, 0.0),
            (0.3, 0.5, 0.0, 1.01),
            (0.3, 0.5, 0.0, f64::NAN),
            (0.3, 0.5, 0.0, -0.5),
        ];
        for (nu, mu, mu_r, e) in bad {
            let m = Material { poisson: nu, friction: mu, rolling_friction: mu_r, restitution: e };
            assert!(m.validate().is_err(), "nu={nu} mu={mu} mu_r={mu_r} e={e}");
        }
        assert!(Material { restitution: 0.01, ..Material::default() }.validate().is_ok());
        assert!(Material::default().validate().is_ok());
        assert!(Material { rolling_friction: 0.1, ..Material::default() }.validate().is_ok());
        assert!(Material { friction: 0.0, ..Material::default() }.validate().is_ok());
    }
}
