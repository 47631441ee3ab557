//! Scales: the door between physical (SI) and dimensionless quantities (paper §2, docs/PHYSICS.md §1–2).
//!
//! Three independent scales, density ρ, Young's modulus E and a characteristic length L0
//! (default L0 = 2·R_min, eq. 11), make every quantity dimensionless:
//!
//! | quantity | unit |
//! |---|---|
//! | time | T0 = L0·√(ρ/E) (eq. 12) |
//! | mass | ρ·L0³ |
//! | force | E·L0² |
//! | stress | E |
//! | velocity | L0/T0 = √(E/ρ) |
//! | strain rate | 1/T0 |
//! | energy | E·L0³ |
//!
//! Physical values travel in the SI newtypes below ([`Meters`], [`Seconds`], [`Pascals`], …);
//! dimensionless values are plain numbers. The two cannot be mixed up: the only way from one
//! to the other is through a [`Scales`].

use crate::ConfigError;

macro_rules! si_unit {
    ($(#[$doc:meta])* $name:ident, $unit:literal) => {
        $(#[$doc])*
        #[doc = concat!("\n\nSI unit: ", $unit, ".")]
        #[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default)]
        pub struct $name(pub f64);
        impl core::fmt::Display for $name {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(f, "{} {}", self.0, $unit)
            }
        }
    };
}

si_unit!(/// A length.
    Meters, "m");
si_unit!(/// A time.
    Seconds, "s");
si_unit!(/// A stress or pressure (and Young's modulus).
    Pascals, "Pa");
si_unit!(/// A mass density.
    KgPerM3, "kg/m^3");
si_unit!(/// A rate: strain rate, frequency, mass-damping coefficient α.
    PerSecond, "1/s");
si_unit!(/// A force.
    Newtons, "N");
si_unit!(/// An energy.
    Joules, "J");
si_unit!(/// A velocity.
    MetersPerSecond, "m/s");
si_unit!(/// A mass.
    Kilograms, "kg");

/// The three scales ρ, E, L0 and every unit derived from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    density: KgPerM3,
    youngs: Pascals,
    l0: Meters,
}

fn positive(name: &'static str, v: f64) -> Result<f64, ConfigError> {
    if !v.is_finite() {
        Err(ConfigError::NonFinite(name))
    } else if v <= 0.0 {
        Err(ConfigError::NonPositive(name))
    } else {
        Ok(v)
    }
}

impl Scales {
    /// Scales from ρ (kg/m³), E (Pa) and L0 (m); each must be finite and positive.
    pub fn new(density: KgPerM3, youngs_modulus: Pascals, l0: Meters) -> Result<Self, ConfigError> {
        positive("density", density.0)?;
        positive("youngs_modulus", youngs_modulus.0)?;
        positive("l0", l0.0)?;
        Ok(Self { density, youngs: youngs_modulus, l0 })
    }
    /// Scales with the paper's default L0 = 2·R_min (eq. 11).
    pub fn with_default_l0(density: KgPerM3, youngs_modulus: Pascals, r_min: Meters) -> Result<Self, ConfigError> {
        positive("radius_min", r_min.0)?;
        Self::new(density, youngs_modulus, Meters(2.0 * r_min.0))
    }
    /// ρ
    pub fn density(&self) -> KgPerM3 {
        self.density
    }
    /// E
    pub fn youngs_modulus(&self) -> Pascals {
        self.youngs
    }
    /// L0
    pub fn l0(&self) -> Meters {
        self.l0
    }
    /// T0 = L0·√(ρ/E) (eq. 12).
    pub fn t0(&self) -> Seconds {
        Seconds(self.l0.0 * crate::math::sqrt64(self.density.0 / self.youngs.0))
    }
    /// Unit of mass ρ·L0³.
    pub fn mass_unit(&self) -> Kilograms {
        Kilograms(self.density.0 * self.l0.0 * self.l0.0 * self.l0.0)
    }
    /// Unit of force E·L0².
    pub fn force_unit(&self) -> Newtons {
        Newtons(self.youngs.0 * self.l0.0 * self.l0.0)
    }
    /// Unit of stress E.
    pub fn stress_unit(&self) -> Pascals {
        self.youngs
    }
    /// Unit of velocity L0/T0 = √(E/ρ).
    pub fn velocity_unit(&self) -> MetersPerSecond {
        MetersPerSecond(crate::math::sqrt64(self.youngs.0 / self.density.0))
    }
    /// Unit of rate 1/T0.
    pub fn rate_unit(&self) -> PerSecond {
        PerSecond(1.0 / self.t0().0)
    }
    /// Unit of energy E·L0³.
    pub fn energy_unit(&self) -> Joules {
        Joules(self.youngs.0 * self.l0.0 * self.l0.0 * self.l0.0)
    }

    /// x̃ = x/L0
    pub fn length(&self, x: Meters) -> f64 {
        x.0 / self.l0.0
    }
    /// x = x̃·L0
    pub fn length_si(&self, x: f64) -> Meters {
        Meters(x * self.l0.0)
    }
    /// t̃ = t/T0
    pub fn time(&self, t: Seconds) -> f64 {
        t.0 / self.t0().0
    }
    /// t = t̃·T0
    pub fn time_si(&self, t: f64) -> Seconds {
        Seconds(t * self.t0().0)
    }
    /// σ̃ = σ/E
    pub fn stress(&self, s: Pascals) -> f64 {
        s.0 / self.youngs.0
    }
    /// σ = σ̃·E
    pub fn stress_si(&self, s: f64) -> Pascals {
        Pascals(s * self.youngs.0)
    }
    /// ε̇̃ = ε̇·T0 (also α̃ = α·T0 and ω̃ = ω·T0)
    pub fn rate(&self, r: PerSecond) -> f64 {
        r.0 * self.t0().0
    }
    /// ε̇ = ε̇̃/T0
    pub fn rate_si(&self, r: f64) -> PerSecond {
        PerSecond(r / self.t0().0)
    }
    /// ṽ = v·T0/L0
    pub fn velocity(&self, v: MetersPerSecond) -> f64 {
        v.0 / self.velocity_unit().0
    }
    /// v = ṽ·√(E/ρ)
    pub fn velocity_si(&self, v: f64) -> MetersPerSecond {
        MetersPerSecond(v * self.velocity_unit().0)
    }
    /// F̃ = F/(E·L0²)
    pub fn force(&self, f: Newtons) -> f64 {
        f.0 / self.force_unit().0
    }
    /// F = F̃·E·L0²
    pub fn force_si(&self, f: f64) -> Newtons {
        Newtons(f * self.force_unit().0)
    }
    /// Ẽ = W/(E·L0³)
    pub fn energy(&self, w: Joules) -> f64 {
        w.0 / self.energy_unit().0
    }
    /// W = W̃·E·L0³
    pub fn energy_si(&self, w: f64) -> Joules {
        Joules(w * self.energy_unit().0)
    }
    /// m̃ = m/(ρ·L0³)
    pub fn mass(&self, m: Kilograms) -> f64 {
        m.0 / self.mass_unit().0
    }

    /// The paper's highest natural frequency ω_max = √(E/ρ)/R_min (eq. 10), in 1/s.
    pub fn omega_max(&self, r_min: Meters) -> PerSecond {
        PerSecond(self.velocity_unit().0 / r_min.0)
    }
    /// The mass-damping coefficient α = 2·ω_max·ξ (eq. 6), in 1/s.
    pub fn alpha_from_xi(&self, xi: f64, r_min: Meters) -> PerSecond {
        PerSecond(2.0 * self.omega_max(r_min).0 * xi)
    }
    /// The damping ratio ξ = α/(2·ω_max) of a given α (eq. 6 inverted).
    pub fn xi_from_alpha(&self, alpha: PerSecond, r_min: Meters) -> f64 {
        alpha.0 / (2.0 * self.omega_max(r_min).0)
    }
    /// The paper's critical step Δt_c = 2/ω_max = 2·R_min·√(ρ/E) (eqs. 7–10), in s.
    pub fn dt_crit_paper(&self, r_min: Meters) -> Seconds {
        Seconds(2.0 / self.omega_max(r_min).0)
    }
}

/// Dimensionless ω̃_max = ω_max·T0 = L0/R_min = 1/R̃_min (eq. 10; 2 at the default L0).
pub fn omega_max_tilde(r_min: f64) -> f64 {
    1.0 / r_min
}

/// Dimensionless damping coefficient α̃ = α·T0 = 2·ξ·L0/R_min = 2·ξ/R̃_min (eq. 6; 4ξ at the
/// default L0). `r_min` is R̃_min = R_min/L0.
pub fn alpha_tilde(xi: f64, r_min: f64) -> f64 {
    2.0 * xi * omega_max_tilde(r_min)
}

/// The damping ratio of a dimensionless α̃: ξ = α̃·R̃_min/2.
pub fn xi_from_alpha_tilde(alpha: f64, r_min: f64) -> f64 {
    alpha / (2.0 * omega_max_tilde(r_min))
}

/// The paper's dimensionless critical step Δt̃_c = 2/ω̃_max = 2·R̃_min (1 at the default L0).
pub fn dt_crit_paper_tilde(r_min: f64) -> f64 {
    2.0 / omega_max_tilde(r_min)
}

/// Inertial number I = ε̇·d·√(ρ/p) = ε̇̃·d̃/√p̃ (docs/PHYSICS.md §6); ∞ when p̃ ≤ 0.
pub fn inertial_number(rate: f64, d: f64, p: f64) -> f64 {
    if p > 0.0 {
        rate.abs() * d / crate::math::sqrt64(p)
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Glass beads: ρ = 2500 kg/m³, E = 70 GPa, R_min = 0.5 mm.
    fn glass() -> Scales {
        Scales::with_default_l0(KgPerM3(2500.0), Pascals(70e9), Meters(0.5e-3)).unwrap()
    }

    #[test]
    fn t0_and_units() {
        let s = glass();
        // T0 = 1e-3 · √(2500/7e10) = 1.889822e-7 s
        let t0 = 1e-3 * (2500.0f64 / 70e9).sqrt();
        // each unit is a product of at most four correctly rounded factors: 4 ulp
        let tol = 8.0 * f64::EPSILON;
        assert!(rel(s.t0().0, t0) < tol);
        assert!(rel(s.velocity_unit().0, 1e-3 / t0) < tol);
        assert!(rel(s.rate_unit().0, 1.0 / t0) < tol);
        assert!(rel(s.force_unit().0, 70e9 * 1e-6) < tol);
        assert!(rel(s.energy_unit().0, 70e9 * 1e-9) < tol);
        assert!(rel(s.mass_unit().0, 2500.0 * 1e-9) < tol);
        // velocity unit is L0/T0 and also √(E/ρ)
        assert!(rel(s.velocity_unit().0, (70e9f64 / 2500.0).sqrt()) < tol);
    }

    #[test]
    fn round_trips() {
        let s = glass();
        let tol = 4.0 * f64::EPSILON;
        let cases = [
            (s.stress(Pascals(1e5)), s.stress_si(s.stress(Pascals(1e5))).0, 1e5),
            (s.rate(PerSecond(0.1)), s.rate_si(s.rate(PerSecond(0.1))).0, 0.1),
            (s.time(Seconds(3e-6)), s.time_si(s.time(Seconds(3e-6))).0, 3e-6),
            (s.length(Meters(2e-3)), s.length_si(s.length(Meters(2e-3))).0, 2e-3),
        ];
        for (_, back, orig) in cases {
            assert!(rel(back, orig) < tol, "{back} vs {orig}");
        }
        // σ̃ = σ/E
        assert!(rel(s.stress(Pascals(7e6)), 1e-4) < tol);
    }

    #[test]
    fn damping_and_dt_crit_agree_between_si_and_dimensionless() {
        let s = glass();
        let r_min = Meters(0.5e-3);
        let r_min_t = s.length(r_min);
        assert!(rel(r_min_t, 0.5) < 1e-15);
        // α̃ = 4ξ at the default L0
        for xi in [0.0125, 0.1, 0.7] {
            assert!((alpha_tilde(xi, 0.5) - 4.0 * xi).abs() < 1e-15);
            let a_si = s.alpha_from_xi(xi, r_min);
            assert!(rel(s.rate(a_si), alpha_tilde(xi, r_min_t)) < 8.0 * f64::EPSILON);
            assert!(rel(s.xi_from_alpha(a_si, r_min), xi) < 8.0 * f64::EPSILON);
            assert!(rel(xi_from_alpha_tilde(alpha_tilde(xi, 0.5), 0.5), xi) < 4.0 * f64::EPSILON);
        }
        // Δt̃_c = 1 at the default L0; Δt_c = 2 R_min √(ρ/E)
        assert!((dt_crit_paper_tilde(0.5) - 1.0).abs() < 1e-15);
        let dtc = s.dt_crit_paper(r_min);
        assert!(rel(dtc.0, 2.0 * 0.5e-3 * (2500.0f64 / 70e9).sqrt()) < 8.0 * f64::EPSILON);
        assert!(rel(s.time(dtc), 1.0) < 8.0 * f64::EPSILON);
    }

    #[test]
    fn rejects_bad_scales() {
        assert_eq!(Scales::new(KgPerM3(0.0), Pascals(1.0), Meters(1.0)), Err(ConfigError::NonPositive("density")));
        assert_eq!(
            Scales::new(KgPerM3(1.0), Pascals(-1.0), Meters(1.0)),
            Err(ConfigError::NonPositive("youngs_modulus"))
        );
        assert_eq!(Scales::new(KgPerM3(1.0), Pascals(1.0), Meters(f64::NAN)), Err(ConfigError::NonFinite("l0")));
    }

    #[test]
    fn inertial_number_formula() {
        // I = ε̇̃ d̃ / √p̃
        assert!(rel(inertial_number(1e-5, 1.0, 1e-4), 1e-3) < 1e-15);
        assert_eq!(inertial_number(1e-5, 1.0, 0.0), f64::INFINITY);
    }
}
