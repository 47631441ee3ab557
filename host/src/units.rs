//! `dimdem units`: the paper's dimensionless calculator (Yousefi & Ng 2017, section 2).

use dimdem_core::{inertial_number, KgPerM3, Meters, Number, Pascals, PerSecond, Scales};
use serde::Serialize;

use crate::error::{bad, InputError};

/// ν when none is given (`--poisson`, `dimdem.units(poisson=…)`): the kernel's default,
/// 0.3, the paper's glass beads.
pub const DEFAULT_POISSON: f64 = dimdem_core::DEFAULT_POISSON;

/// Inputs of the calculator (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitsInput {
    /// ρ (kg/m³)
    pub density: f64,
    /// E (Pa)
    pub youngs: f64,
    /// ν (default [`DEFAULT_POISSON`])
    pub poisson: f64,
    /// R_min (m)
    pub r_min: f64,
    /// R_max (m), for the cost of a size ratio
    pub r_max: Option<f64>,
    /// L0 (m), default 2·R_min
    pub l0: Option<f64>,
    /// ε̇ (1/s)
    pub strain_rate: Option<f64>,
    /// σ (Pa)
    pub stress: Option<f64>,
    /// ξ
    pub xi: Option<f64>,
    /// α (1/s)
    pub alpha: Option<f64>,
    /// target strain
    pub strain: Option<f64>,
    /// Δt/Δt_c (default 1)
    pub dt_fraction: Option<f64>,
}

/// What the calculator prints (`--json` keys are a contract).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct UnitsOutput {
    /// T0 = L0·√(ρ/E) (s)
    pub t0_s: f64,
    /// Δt_c = 2·R_min·√(ρ/E) (s)
    pub dt_c_s: f64,
    /// Δt̃_c = 2·R_min/L0
    pub dt_c_dimensionless: f64,
    /// ε̇̃ = ε̇·T0
    pub strain_rate_dimensionless: Option<f64>,
    /// α̃ = α·T0
    pub alpha_dimensionless: Option<f64>,
    /// ξ (given, or from α)
    pub xi: Option<f64>,
    /// σ̃ = σ/E
    pub stress_dimensionless: Option<f64>,
    /// I = ε̇̃·d̃/√σ̃ with d = 2·R_min
    pub inertial_number: Option<f64>,
    /// ε/(ε̇̃·Δt̃)
    pub steps_to_strain: Option<f64>,
    /// λ = R_max/R_min: Δt_c is set by R_min, so a gradation of ratio λ takes λ times the steps
    /// of spheres all of R_max to the same strain at the same rate (and holds about λ³ times
    /// the spheres in a cell of the same size, at equal volume fractions)
    pub size_ratio: Option<f64>,
}

fn pos(name: &str, v: f64) -> Result<f64, InputError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        bad(format!("--{name} = {}: must be a finite number > 0", Number(v)))
    }
}

/// A rate whose sign means something (compression > 0, extension < 0): finite and not 0.
fn nonzero(name: &str, v: f64) -> Result<f64, InputError> {
    if v.is_finite() && v != 0.0 {
        Ok(v)
    } else {
        bad(format!("--{name} = {}: must be a finite number other than 0 (> 0 compresses, < 0 extends)", Number(v)))
    }
}

/// Computes the calculator's outputs.
pub fn compute(i: &UnitsInput) -> Result<UnitsOutput, InputError> {
    let rho = pos("density", i.density)?;
    let e = pos("youngs", i.youngs)?;
    let r = pos("r-min", i.r_min)?;
    if !(i.poisson.is_finite() && i.poisson > -1.0 && i.poisson < 0.5) {
        return bad(format!("--poisson = {}: allowed -1 < poisson < 0.5", Number(i.poisson)));
    }
    let l0 = match i.l0 {
        Some(l) => pos("l0", l)?,
        None => 2.0 * r,
    };
    if i.xi.is_some() && i.alpha.is_some() {
        return bad("--xi and --alpha are two ways to give the same damping: give one");
    }
    let size_ratio = match i.r_max {
        Some(m) if pos("r-max", m)? < r => {
            return bad(format!("--r-max = {}: must be >= --r-min = {}", Number(m), Number(r)))
        }
        Some(m) if m / r > dimdem_core::MAX_SIZE_RATIO => {
            return bad(format!(
                "--r-max = {}: R_max/R_min = {} is above the supported {}",
                Number(m),
                Number(m / r),
                dimdem_core::MAX_SIZE_RATIO
            ))
        }
        m => m.map(|m| m / r),
    };
    let s = Scales::new(KgPerM3(rho), Pascals(e), Meters(l0)).map_err(InputError::new)?;
    let r_min = Meters(r);
    let dt_c = s.dt_crit_paper(r_min);
    let dt_c_t = s.time(dt_c);
    let rate = i.strain_rate.map(|v| nonzero("strain-rate", v).map(|v| s.rate(PerSecond(v)))).transpose()?;
    let stress = i.stress.map(|v| pos("stress", v).map(|v| s.stress(Pascals(v)))).transpose()?;
    let (alpha, xi) = match (i.xi, i.alpha) {
        (Some(x), None) => {
            if !(x.is_finite() && x >= 0.0) {
                return bad(format!("--xi = {}: must be >= 0", Number(x)));
            }
            (Some(s.rate(s.alpha_from_xi(x, r_min))), Some(x))
        }
        (None, Some(a)) => {
            if !(a.is_finite() && a >= 0.0) {
                return bad(format!("--alpha = {}: must be >= 0", Number(a)));
            }
            (Some(s.rate(PerSecond(a))), Some(s.xi_from_alpha(PerSecond(a), r_min)))
        }
        _ => (None, None),
    };
    let d = s.length(Meters(2.0 * r));
    let inertial = match (rate, stress) {
        (Some(rt), Some(st)) => Some(inertial_number(rt, d, st)),
        _ => None,
    };
    let frac = match i.dt_fraction {
        Some(f) => pos("dt-fraction", f)?,
        None => 1.0,
    };
    let steps = match (i.strain, rate) {
        (Some(eps), Some(_)) if !eps.is_finite() => {
            return bad(format!("--strain = {}: must be a finite number", Number(eps)))
        }
        (Some(eps), Some(rt)) => Some((eps / (rt * frac * dt_c_t)).abs()),
        (Some(_), None) => return bad("--strain needs --strain-rate to count steps"),
        _ => None,
    };
    Ok(UnitsOutput {
        t0_s: s.t0().0,
        dt_c_s: dt_c.0,
        dt_c_dimensionless: dt_c_t,
        strain_rate_dimensionless: rate,
        alpha_dimensionless: alpha,
        xi,
        stress_dimensionless: stress,
        inertial_number: inertial,
        steps_to_strain: steps,
        size_ratio,
    })
}

/// A step count as an integer while it reads as one (below 10¹⁵), else in scientific notation
/// (a 300-digit integer tells nobody anything).
fn steps_text(n: f64) -> String {
    if n < 1e15 {
        format!("{n:.0}")
    } else {
        format!("{n:.3e}")
    }
}

/// The human-readable report.
pub fn text(i: &UnitsInput, o: &UnitsOutput) -> String {
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.6e}"));
    let m = dimdem_core::Material { poisson: i.poisson, friction: 0.0, ..dimdem_core::Material::default() };
    format!(
        "characteristic time      T0 = L0*sqrt(rho/E)        = {:.6e} s\n\
         critical step (paper)  dt_c = 2*R_min*sqrt(rho/E)   = {:.6e} s  ({:.6} T0)\n\
         strain rate            de~  = de/dt * T0           = {}\n\
         mass damping           a~   = alpha * T0           = {}   (xi = {})\n\
         stress                 s~   = sigma/E              = {}\n\
         inertial number        I    = de~ * d~ / sqrt(s~)  = {}\n\
         steps to strain        n    = eps/(de~ * dt~)      = {}\n\
         contact moduli         E*/E = {:.6}, G*/E = {:.6}\n{}",
        o.t0_s,
        o.dt_c_s,
        o.dt_c_dimensionless,
        opt(o.strain_rate_dimensionless),
        opt(o.alpha_dimensionless),
        o.xi.map_or("-".into(), |x| format!("{x:.6}")),
        opt(o.stress_dimensionless),
        opt(o.inertial_number),
        o.steps_to_strain.map_or("-".into(), steps_text),
        m.e_star(),
        m.g_star(),
        o.size_ratio.map_or(String::new(), |l| format!(
            "size ratio             R_max/R_min = {l:.6}: dt_c follows R_min, {l:.3} times shorter than for spheres of R_max\n\
             {:23}(so {l:.3} times the steps to the same strain at the same rate)\n",
            ""
        ))
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass() -> UnitsInput {
        UnitsInput {
            density: 2500.0,
            youngs: 70e9,
            poisson: 0.3,
            r_min: 0.5e-3,
            r_max: None,
            l0: None,
            strain_rate: Some(10.0),
            stress: Some(7e6),
            xi: Some(0.1),
            alpha: None,
            strain: Some(0.1),
            dt_fraction: Some(0.5),
        }
    }

    #[test]
    fn a_size_ratio_costs_its_factor_in_steps() {
        // spheres all of R_max step at dt_c(R_max); a gradation down to R_min at dt_c(R_min)
        let wide = compute(&UnitsInput { r_max: Some(10.0 * 0.5e-3), ..glass() }).unwrap();
        let coarse = compute(&UnitsInput { r_min: 5e-3, l0: Some(1e-3), ..glass() }).unwrap();
        let lambda = wide.size_ratio.unwrap();
        assert!((lambda - 10.0).abs() < 1e-12);
        assert!((coarse.dt_c_s / wide.dt_c_s - lambda).abs() < 1e-9);
        assert!((wide.steps_to_strain.unwrap() / coarse.steps_to_strain.unwrap() - lambda).abs() < 1e-9);
        assert!(text(&glass(), &wide).contains("R_max/R_min = 10"));
    }

    #[test]
    fn glass_beads() {
        let o = compute(&glass()).unwrap();
        let t0 = 1e-3 * (2500.0f64 / 70e9).sqrt();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(o.t0_s, t0) < 1e-14);
        assert!(rel(o.dt_c_s, t0) < 1e-14, "dt_c = T0 at the default L0");
        assert!((o.dt_c_dimensionless - 1.0).abs() < 1e-14);
        assert!(rel(o.strain_rate_dimensionless.unwrap(), 10.0 * t0) < 1e-14);
        assert!(rel(o.alpha_dimensionless.unwrap(), 0.4) < 1e-14, "alpha~ = 4 xi");
        assert!(rel(o.stress_dimensionless.unwrap(), 1e-4) < 1e-14);
        assert!(rel(o.inertial_number.unwrap(), 10.0 * t0 / 1e-2) < 1e-12);
        assert!(rel(o.steps_to_strain.unwrap(), 0.1 / (10.0 * t0 * 0.5)) < 1e-12);
        // ξ from α inverts α from ξ
        let mut a = glass();
        a.xi = None;
        a.alpha = Some(0.4 / t0);
        assert!(rel(compute(&a).unwrap().xi.unwrap(), 0.1) < 1e-12);
    }

    #[test]
    fn rejects_bad_flags() {
        for (f, want) in [
            (UnitsInput { density: 0.0, ..glass() }, "--density"),
            (UnitsInput { poisson: 0.5, ..glass() }, "--poisson"),
            (UnitsInput { alpha: Some(1.0), ..glass() }, "give one"),
            (UnitsInput { strain_rate: None, ..glass() }, "--strain needs"),
            (UnitsInput { strain: Some(f64::NAN), ..glass() }, "--strain = NaN"),
            (UnitsInput { strain: Some(f64::INFINITY), ..glass() }, "--strain = inf"),
            (UnitsInput { r_max: Some(0.4e-3), ..glass() }, "--r-max = 0.0004: must be >= --r-min"),
            (UnitsInput { r_max: Some(20.5 * 0.5e-3), ..glass() }, "above the supported 20"),
        ] {
            assert!(compute(&f).unwrap_err().to_string().contains(want));
        }
    }

    #[test]
    fn step_counts_read_as_integers_until_they_are_astronomical() {
        for (n, want) in [(0.0, "0"), (31622.8, "31623"), (9.99e14, "999000000000000"), (3.16e305, "3.160e305")] {
            assert_eq!(steps_text(n), want);
        }
    }
}
