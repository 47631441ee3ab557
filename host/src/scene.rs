//! Scene files (TOML) as written: their keys, read by serde into typed stages, and checked
//! where they are written (`FILE:LINE: [table] \`key\` …`). A [`Scene`] stays in the file's
//! units; [`crate::resolve`] turns it, with its particles, into the dimensionless values a run
//! uses, in one place.
//!
//! Keys (a contract, see the README): `units = "si" | "dimensionless"`; `[material]`
//! `density`, `youngs_modulus` (SI only), `poisson`, `friction`, `rolling_friction`, `restitution`;
//! `[particles]` `count`,
//! `radius_min`, `radius_max` or `distribution` with its keys, `seed`, `solid_fraction`, or
//! `packing = "file"` with `cell` (when the file states none) and `packing_scale`;
//! `[numerics]` `damping_ratio`, `dt_over_dt_c`, `stability`, `precision`, `math`,
//! `output_every`, `skin`; `[[stage]]` `kind` and the keys of that kind ([`StageSpec`]).
//! Stresses and strain rates are compression-positive.

use std::path::{Path, PathBuf};

use dimdem_core::{
    ConfigError, Damping, KgPerM3, Material, Meters, Number, Params, Pascals, Scales, StabilityPolicy, TimeStep,
};
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::packing::{Distribution, DistributionKeys};

/// The built-in default scene (also shipped as `scenes/default.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/default.toml");

/// Units of the numbers in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Already dimensionless: lengths in L0, times in T0, stresses in E.
    #[default]
    Dimensionless,
    /// SI: lengths in m, stresses in Pa, rates in 1/s; L0 = 2·R_min of the particles.
    Si,
}

/// Precision of the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// f64
    #[default]
    F64,
    /// f32
    F32,
}

impl Precision {
    /// Name as in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::F64 => "f64",
            Self::F32 => "f32",
        }
    }
}

/// Square-root backend of the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Math {
    /// correctly rounded
    #[default]
    Libm,
    /// ≈ 5 % approximations (f32 only)
    Micromath,
}

impl Math {
    /// Name as in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Libm => "libm",
            Self::Micromath => "micromath",
        }
    }
}

/// Stability policy as written (`"paper"` or `"rigorous"`), the kernel's [`StabilityPolicy`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stability {
    /// the paper's Δt_c (default)
    #[default]
    Paper,
    /// the rigorous bound of the current contacts
    Rigorous,
}

impl From<Stability> for StabilityPolicy {
    fn from(s: Stability) -> Self {
        match s {
            Stability::Paper => Self::Paper,
            Stability::Rigorous => Self::Rigorous,
        }
    }
}

/// How the step is chosen (`time_step`): `dt_over_dt_c` of the paper's Δt_c, or following the
/// rigorous bound of the contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepKind {
    /// Δt = `dt_over_dt_c`·Δt_c (default)
    #[default]
    Fixed,
    /// Δt = `safety`·Δt_crit of the current contacts ([`TimeStep::Adaptive`])
    Adaptive,
}

/// `[material]` as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialKeys {
    /// ρ (kg/m³), SI only
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// E (Pa), SI only
    #[serde(skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    /// ν (default 0.3)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poisson: Option<f64>,
    /// μ (default 0.5)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// μ_r, the rolling friction coefficient (default 0: no rolling resistance)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
    /// e, the coefficient of restitution of the contact dashpots (default 1: none)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
}

/// `[particles]` as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleKeys {
    /// number of spheres to generate
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<i64>,
    /// smallest radius (uniform, lognormal truncation)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius_min: Option<f64>,
    /// largest radius (uniform, lognormal truncation)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius_max: Option<f64>,
    /// "uniform" (default), "discrete", "lognormal" or "gradation"
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distribution: Option<String>,
    /// discrete radii
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radii: Option<Vec<f64>>,
    /// discrete number fractions
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fractions: Option<Vec<f64>>,
    /// lognormal median radius
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius_median: Option<f64>,
    /// lognormal standard deviation of ln r
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log_sigma: Option<f64>,
    /// gradation: sieve sizes (diameters, increasing)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sizes: Option<Vec<f64>>,
    /// gradation: percent passing by mass at each size (0 at the first, 100 at the last)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub passing: Option<Vec<f64>>,
    /// generator seed (default 1)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<i64>,
    /// solid fraction of the generated loose packing (default 0.3)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solid_fraction: Option<f64>,
    /// a packing file instead (dimdem CSV or Yade text)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packing: Option<String>,
    /// every length of the packing file times this, into the scene's units (default 1; e.g.
    /// 1e-3 for a file in millimetres in an SI scene)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packing_scale: Option<f64>,
    /// the packing's cell when its file states none
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cell: Option<Vec<f64>>,
}

/// `[numerics]` as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsKeys {
    /// ξ (default 0.1)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Δt/Δt_c (default 0.3; fixed steps only)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_over_dt_c: Option<f64>,
    /// "fixed" (default) or "adaptive"
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_step: Option<StepKind>,
    /// Δt/Δt_crit an adaptive step aims at (default 0.8; adaptive steps only)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub safety: Option<f64>,
    /// stability policy (default paper)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stability: Option<Stability>,
    /// precision (default f64)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub precision: Option<Precision>,
    /// square-root backend (default libm)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub math: Option<Math>,
    /// steps between history rows (default 100)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output_every: Option<i64>,
    /// Verlet skin in L0 (default 0.1)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skin: Option<f64>,
    /// whether the mass damping acts on the spins too (default false: the paper damps the
    /// translations only)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damp_rotations: Option<bool>,
    /// Cundall's local non-viscous damping α_l (default 0: none; 0 <= α_l < 1), beside the
    /// mass damping (`damping_ratio = 0` for local damping alone, as Yade's and PFC's)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub local_damping: Option<f64>,
}

/// `[output]` as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputKeys {
    /// write VTK snapshots every K steps (and at the end of every stage); `--vtk-every`
    /// overrides it
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vtk_every: Option<i64>,
}

/// One `[[stage]]` as written: its `kind` and the keys of that kind, nothing else (a key of
/// another kind is refused as unknown). Values in the file's units, compression positive.
///
/// Every strain-controlled stage may be cyclic: `cycles = n` with `amplitude` (the controlled
/// strain: ε_a, or γ for simple shear) or `stress_amplitude` (q, or τ for simple shear); the
/// controlled rate reverses at ±amplitude, and the stage ends after n full cycles
/// (0 → +A → −A → 0) instead of at its `until_*` strain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StageSpec {
    /// The servo compresses all three axes to `stress` until each is within 1 % of it and the
    /// UFR is below `ufr_below`.
    Isotropic {
        /// target σ (required)
        stress: f64,
        /// the servo's largest rate (default 1e-3 per T0)
        #[serde(skip_serializing_if = "Option::is_none")]
        strain_rate: Option<f64>,
        /// UFR to reach (default 0.01)
        #[serde(skip_serializing_if = "Option::is_none")]
        ufr_below: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget (default 10,000,000)
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// Drained triaxial: axial rate given, lateral stress held by the servo. A negative
    /// `strain_rate` (and `until_axial_strain`) is triaxial extension.
    Triaxial {
        /// lateral σ (default: the stress of the last isotropic stage before)
        #[serde(skip_serializing_if = "Option::is_none")]
        lateral_stress: Option<f64>,
        /// axial ε̇, compression positive; negative is extension
        strain_rate: f64,
        /// ε_a at which the stage ends (the sign of `strain_rate`; not with `cycles`)
        #[serde(skip_serializing_if = "Option::is_none")]
        until_axial_strain: Option<f64>,
        /// strain over which the rate rises smoothly from 0 at the start of the stage
        /// (smoothstep in time; default: none, the rate at once)
        #[serde(skip_serializing_if = "Option::is_none")]
        ramp_strain: Option<f64>,
        /// the lateral servo's largest rate (default 10·|strain_rate|, at least 1e-3 per T0,
        /// lowered to the kernel's limit)
        #[serde(skip_serializing_if = "Option::is_none")]
        servo_max_rate: Option<f64>,
        /// full cycles of cyclic loading
        #[serde(skip_serializing_if = "Option::is_none")]
        cycles: Option<i64>,
        /// axial strain amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        amplitude: Option<f64>,
        /// deviator (q) amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        stress_amplitude: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// Undrained (constant volume): axial rate given, lateral sides at minus half of it.
    ConstantVolume {
        /// axial ε̇
        strain_rate: f64,
        /// ε_a at which the stage ends (not with `cycles`)
        #[serde(skip_serializing_if = "Option::is_none")]
        until_axial_strain: Option<f64>,
        /// strain over which the rate rises smoothly from 0 at the start of the stage
        /// (smoothstep in time; default: none, the rate at once)
        #[serde(skip_serializing_if = "Option::is_none")]
        ramp_strain: Option<f64>,
        /// full cycles of cyclic loading
        #[serde(skip_serializing_if = "Option::is_none")]
        cycles: Option<i64>,
        /// axial strain amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        amplitude: Option<f64>,
        /// deviator (q) amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        stress_amplitude: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// Oedometric: axial rate given, lateral sides fixed.
    Oedometric {
        /// axial ε̇
        strain_rate: f64,
        /// ε_a at which the stage ends (not with `cycles`)
        #[serde(skip_serializing_if = "Option::is_none")]
        until_axial_strain: Option<f64>,
        /// strain over which the rate rises smoothly from 0 at the start of the stage
        /// (smoothstep in time; default: none, the rate at once)
        #[serde(skip_serializing_if = "Option::is_none")]
        ramp_strain: Option<f64>,
        /// full cycles of cyclic loading
        #[serde(skip_serializing_if = "Option::is_none")]
        cycles: Option<i64>,
        /// axial strain amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        amplitude: Option<f64>,
        /// deviator (q) amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        stress_amplitude: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// Triaxial compression (or, with a negative rate, extension) at a constant mean stress:
    /// axial rate given, the lateral servo targets (3p − σ_a)/2.
    ConstantP {
        /// p held (default: the stress of the last isotropic stage before)
        #[serde(skip_serializing_if = "Option::is_none")]
        mean_stress: Option<f64>,
        /// axial ε̇, compression positive
        strain_rate: f64,
        /// ε_a at which the stage ends (not with `cycles`)
        #[serde(skip_serializing_if = "Option::is_none")]
        until_axial_strain: Option<f64>,
        /// strain over which the rate rises smoothly from 0 at the start of the stage
        /// (smoothstep in time; default: none, the rate at once)
        #[serde(skip_serializing_if = "Option::is_none")]
        ramp_strain: Option<f64>,
        /// the lateral servo's largest rate (default as triaxial)
        #[serde(skip_serializing_if = "Option::is_none")]
        servo_max_rate: Option<f64>,
        /// full cycles of cyclic loading
        #[serde(skip_serializing_if = "Option::is_none")]
        cycles: Option<i64>,
        /// axial strain amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        amplitude: Option<f64>,
        /// deviator (q) amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        stress_amplitude: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// True triaxial: z the major axis at the given rate, p and b = (σ2 − σ3)/(σ1 − σ3) held
    /// (σ2 on y, σ3 on x).
    TrueTriaxial {
        /// b in [0, 1]
        b: f64,
        /// p held (default: the stress of the last isotropic stage before)
        #[serde(skip_serializing_if = "Option::is_none")]
        mean_stress: Option<f64>,
        /// axial ε̇, compression positive
        strain_rate: f64,
        /// ε_a at which the stage ends
        until_axial_strain: f64,
        /// strain over which the rate rises smoothly from 0 at the start of the stage
        /// (smoothstep in time; default: none, the rate at once)
        #[serde(skip_serializing_if = "Option::is_none")]
        ramp_strain: Option<f64>,
        /// the lateral servo's largest rate (default as triaxial)
        #[serde(skip_serializing_if = "Option::is_none")]
        servo_max_rate: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// Simple shear v_i = γ̇·x_j in `plane` = "ij" (default "xy": v_x = γ̇·y), the lateral
    /// lengths held; the normal axis j under `normal_stress` (drained) or fixed
    /// (`constant_volume = true`, undrained).
    SimpleShear {
        /// γ̇, engineering shear strain rate (its sign is the direction)
        shear_rate: f64,
        /// the plane: direction of motion, then the normal ("xy", "xz", "yx", "yz", "zx", "zy")
        #[serde(skip_serializing_if = "Option::is_none")]
        plane: Option<String>,
        /// σ_n held by the servo (default: the stress of the last isotropic stage before)
        #[serde(skip_serializing_if = "Option::is_none")]
        normal_stress: Option<f64>,
        /// hold the normal length instead (undrained)
        #[serde(skip_serializing_if = "Option::is_none")]
        constant_volume: Option<bool>,
        /// γ at which the stage ends (the sign of `shear_rate`; not with `cycles`)
        #[serde(skip_serializing_if = "Option::is_none")]
        until_shear_strain: Option<f64>,
        /// strain over which the rate rises smoothly from 0 at the start of the stage
        /// (smoothstep in time; default: none, the rate at once)
        #[serde(skip_serializing_if = "Option::is_none")]
        ramp_strain: Option<f64>,
        /// the normal servo's largest rate (default 10·|shear_rate|, at least 1e-3 per T0)
        #[serde(skip_serializing_if = "Option::is_none")]
        servo_max_rate: Option<f64>,
        /// full cycles of cyclic shear
        #[serde(skip_serializing_if = "Option::is_none")]
        cycles: Option<i64>,
        /// γ amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        amplitude: Option<f64>,
        /// τ amplitude of the cycles
        #[serde(skip_serializing_if = "Option::is_none")]
        stress_amplitude: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// Any homogeneous deformation: the velocity gradient L (v = L·x, extension positive, per
    /// unit of time) for `duration`; the components named in `stress` are held by the servo
    /// instead (their rate in L is ignored; the spin of L is always applied).
    Deformation {
        /// L as rows: `[[Lxx, Lxy, Lxz], [Lyx, Lyy, Lyz], [Lzx, Lzy, Lzz]]`
        velocity_gradient: [[f64; 3]; 3],
        /// stresses held, compression positive: any of xx, yy, zz, yz, xz, xy
        #[serde(skip_serializing_if = "Option::is_none")]
        stress: Option<StressKeys>,
        /// how long the stage lasts (T0, or s for an SI scene)
        duration: f64,
        /// the servo's largest rate (default 10 × the largest |L| component, at least 1e-3
        /// per T0)
        #[serde(skip_serializing_if = "Option::is_none")]
        servo_max_rate: Option<f64>,
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
    },
    /// A fixed cell, for `max_steps` or until the UFR is below `ufr_below`.
    Relax {
        /// ξ of this stage, overriding `[numerics] damping_ratio` (>= 0)
        #[serde(skip_serializing_if = "Option::is_none")]
        damping_ratio: Option<f64>,
        /// Cundall's local damping α_l of this stage, overriding `[numerics] local_damping`
        /// (0 <= α_l < 1)
        #[serde(skip_serializing_if = "Option::is_none")]
        local_damping: Option<f64>,
        /// restitution e of the contact dashpots in this stage, overriding `[material]
        /// restitution` (0 < e <= 1; 1: none)
        #[serde(skip_serializing_if = "Option::is_none")]
        restitution: Option<f64>,
        /// step budget (required without `ufr_below`)
        #[serde(skip_serializing_if = "Option::is_none")]
        max_steps: Option<i64>,
        /// UFR to reach
        #[serde(skip_serializing_if = "Option::is_none")]
        ufr_below: Option<f64>,
    },
}

/// The stresses a `deformation` stage holds (compression positive).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StressKeys {
    /// σ_xx
    #[serde(skip_serializing_if = "Option::is_none")]
    pub xx: Option<f64>,
    /// σ_yy
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yy: Option<f64>,
    /// σ_zz
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zz: Option<f64>,
    /// σ_yz
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yz: Option<f64>,
    /// σ_xz
    #[serde(skip_serializing_if = "Option::is_none")]
    pub xz: Option<f64>,
    /// σ_xy
    #[serde(skip_serializing_if = "Option::is_none")]
    pub xy: Option<f64>,
}

impl StressKeys {
    /// (i, j, σ) of each component given, i ≤ j, with its key name.
    pub fn components(&self) -> Vec<(usize, usize, f64, &'static str)> {
        let all = [
            (0, 0, self.xx, "xx"),
            (1, 1, self.yy, "yy"),
            (2, 2, self.zz, "zz"),
            (1, 2, self.yz, "yz"),
            (0, 2, self.xz, "xz"),
            (0, 1, self.xy, "xy"),
        ];
        all.into_iter().filter_map(|(i, j, v, k)| v.map(|v| (i, j, v, k))).collect()
    }
}

/// The cyclic keys of a strain-controlled stage as written: (cycles, amplitude,
/// stress_amplitude).
pub type CyclicKeys = (Option<i64>, Option<f64>, Option<f64>);

/// The loading path of one stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StageKind {
    /// servo to an isotropic stress
    Isotropic,
    /// axial rate, lateral stress held
    Triaxial,
    /// axial rate, lateral sides at minus half of it
    ConstantVolume,
    /// axial rate, lateral sides fixed
    Oedometric,
    /// axial rate, p held
    ConstantP,
    /// axial rate, p and b held
    TrueTriaxial,
    /// shear in a plane
    SimpleShear,
    /// a given velocity gradient
    Deformation,
    /// fixed cell
    Relax,
}

impl StageKind {
    /// Name as in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Isotropic => "isotropic",
            Self::Triaxial => "triaxial",
            Self::ConstantVolume => "constant_volume",
            Self::Oedometric => "oedometric",
            Self::ConstantP => "constant_p",
            Self::TrueTriaxial => "true_triaxial",
            Self::SimpleShear => "simple_shear",
            Self::Deformation => "deformation",
            Self::Relax => "relax",
        }
    }
    /// Stages driven to an axial strain at an axial rate (their curve is q/p against ε_a).
    pub fn is_shear(self) -> bool {
        matches!(self, Self::Triaxial | Self::ConstantVolume | Self::Oedometric | Self::ConstantP | Self::TrueTriaxial)
    }
    /// Stages with a stress–strain curve to judge: the axial shear stages and simple shear.
    pub fn is_sheared(self) -> bool {
        self.is_shear() || self == Self::SimpleShear
    }
    /// The `history.csv` columns of the stage's curve, (strain, stress ratio, ε_v): γ and
    /// τ/σ_n for simple shear, ε_a and q/p for the others.
    pub fn curve_columns(self) -> [&'static str; 3] {
        if self == Self::SimpleShear {
            ["gamma", "tau_over_sigma_n", "eps_v"]
        } else {
            ["eps_a", "q_over_p", "eps_v"]
        }
    }
}

impl StageSpec {
    /// The stage's kind.
    pub fn kind(&self) -> StageKind {
        match self {
            Self::Isotropic { .. } => StageKind::Isotropic,
            Self::Triaxial { .. } => StageKind::Triaxial,
            Self::ConstantVolume { .. } => StageKind::ConstantVolume,
            Self::Oedometric { .. } => StageKind::Oedometric,
            Self::ConstantP { .. } => StageKind::ConstantP,
            Self::TrueTriaxial { .. } => StageKind::TrueTriaxial,
            Self::SimpleShear { .. } => StageKind::SimpleShear,
            Self::Deformation { .. } => StageKind::Deformation,
            Self::Relax { .. } => StageKind::Relax,
        }
    }
    /// The step budget, for derived scenes (a sweep that changes the step).
    pub fn max_steps_mut(&mut self) -> &mut Option<i64> {
        match self {
            Self::Isotropic { max_steps, .. }
            | Self::Triaxial { max_steps, .. }
            | Self::ConstantVolume { max_steps, .. }
            | Self::Oedometric { max_steps, .. }
            | Self::ConstantP { max_steps, .. }
            | Self::TrueTriaxial { max_steps, .. }
            | Self::SimpleShear { max_steps, .. }
            | Self::Deformation { max_steps, .. }
            | Self::Relax { max_steps, .. } => max_steps,
        }
    }
    /// ξ of this stage as written (`None`: the `[numerics]` one).
    pub fn damping_ratio_mut(&mut self) -> &mut Option<f64> {
        match self {
            Self::Isotropic { damping_ratio, .. }
            | Self::Triaxial { damping_ratio, .. }
            | Self::ConstantVolume { damping_ratio, .. }
            | Self::Oedometric { damping_ratio, .. }
            | Self::ConstantP { damping_ratio, .. }
            | Self::TrueTriaxial { damping_ratio, .. }
            | Self::SimpleShear { damping_ratio, .. }
            | Self::Deformation { damping_ratio, .. }
            | Self::Relax { damping_ratio, .. } => damping_ratio,
        }
    }
    /// ξ of this stage as written.
    pub fn damping_ratio(&self) -> Option<f64> {
        self.clone().damping_ratio_mut().to_owned()
    }
    /// α_l of this stage as written (`None`: the `[numerics]` one).
    pub fn local_damping_mut(&mut self) -> &mut Option<f64> {
        match self {
            Self::Isotropic { local_damping, .. }
            | Self::Triaxial { local_damping, .. }
            | Self::ConstantVolume { local_damping, .. }
            | Self::Oedometric { local_damping, .. }
            | Self::ConstantP { local_damping, .. }
            | Self::TrueTriaxial { local_damping, .. }
            | Self::SimpleShear { local_damping, .. }
            | Self::Deformation { local_damping, .. }
            | Self::Relax { local_damping, .. } => local_damping,
        }
    }
    /// α_l of this stage as written.
    pub fn local_damping(&self) -> Option<f64> {
        self.clone().local_damping_mut().to_owned()
    }
    /// e of this stage as written (`None`: the `[material]` one).
    pub fn restitution_mut(&mut self) -> &mut Option<f64> {
        match self {
            Self::Isotropic { restitution, .. }
            | Self::Triaxial { restitution, .. }
            | Self::ConstantVolume { restitution, .. }
            | Self::Oedometric { restitution, .. }
            | Self::ConstantP { restitution, .. }
            | Self::TrueTriaxial { restitution, .. }
            | Self::SimpleShear { restitution, .. }
            | Self::Deformation { restitution, .. }
            | Self::Relax { restitution, .. } => restitution,
        }
    }
    /// e of this stage as written.
    pub fn restitution(&self) -> Option<f64> {
        self.clone().restitution_mut().to_owned()
    }
    /// The step budget as written.
    pub fn max_steps(&self) -> Option<i64> {
        self.clone().max_steps_mut().to_owned()
    }
    /// The ramp strain of a strain-controlled stage (`None` for the kinds that have none), for
    /// derived scenes (a sweep's ramp knob).
    pub fn ramp_strain_mut(&mut self) -> Option<&mut Option<f64>> {
        match self {
            Self::Triaxial { ramp_strain, .. }
            | Self::ConstantVolume { ramp_strain, .. }
            | Self::Oedometric { ramp_strain, .. }
            | Self::ConstantP { ramp_strain, .. }
            | Self::TrueTriaxial { ramp_strain, .. }
            | Self::SimpleShear { ramp_strain, .. } => Some(ramp_strain),
            _ => None,
        }
    }
    /// The strain over which a strain-controlled stage ramps its rate up, as written.
    pub fn ramp_strain(&self) -> Option<f64> {
        match *self {
            Self::Triaxial { ramp_strain, .. }
            | Self::ConstantVolume { ramp_strain, .. }
            | Self::Oedometric { ramp_strain, .. }
            | Self::ConstantP { ramp_strain, .. }
            | Self::TrueTriaxial { ramp_strain, .. }
            | Self::SimpleShear { ramp_strain, .. } => ramp_strain,
            _ => None,
        }
    }
    /// The cyclic keys of a strain-controlled stage.
    pub fn cyclic(&self) -> Option<CyclicKeys> {
        match *self {
            Self::Triaxial { cycles, amplitude, stress_amplitude, .. }
            | Self::ConstantVolume { cycles, amplitude, stress_amplitude, .. }
            | Self::Oedometric { cycles, amplitude, stress_amplitude, .. }
            | Self::ConstantP { cycles, amplitude, stress_amplitude, .. }
            | Self::SimpleShear { cycles, amplitude, stress_amplitude, .. } => {
                Some((cycles, amplitude, stress_amplitude))
            }
            _ => None,
        }
    }
    /// Every strain rate the stage writes (`strain_rate`, `shear_rate`, `servo_max_rate`, the
    /// velocity gradient) mapped by `f`, in the file's units; a duration scales inversely, so
    /// the stage keeps its strain. A rate left to its default is not written, and stays the
    /// default.
    pub fn map_rates(&mut self, f: impl Fn(f64) -> f64) {
        match self {
            Self::Isotropic { strain_rate, .. } => *strain_rate = strain_rate.map(&f),
            Self::Triaxial { strain_rate, servo_max_rate, .. }
            | Self::ConstantP { strain_rate, servo_max_rate, .. }
            | Self::TrueTriaxial { strain_rate, servo_max_rate, .. } => {
                *strain_rate = f(*strain_rate);
                *servo_max_rate = servo_max_rate.map(&f);
            }
            Self::ConstantVolume { strain_rate, .. } | Self::Oedometric { strain_rate, .. } => {
                *strain_rate = f(*strain_rate);
            }
            Self::SimpleShear { shear_rate, servo_max_rate, .. } => {
                *shear_rate = f(*shear_rate);
                *servo_max_rate = servo_max_rate.map(&f);
            }
            Self::Deformation { velocity_gradient, duration, servo_max_rate, .. } => {
                let scale = f(1.0);
                for x in velocity_gradient.iter_mut().flatten() {
                    *x = f(*x);
                }
                if scale != 0.0 {
                    *duration /= scale;
                }
                *servo_max_rate = servo_max_rate.map(&f);
            }
            Self::Relax { .. } => {}
        }
    }
    /// A stress the stage takes from the last isotropic stage before it when it gives none
    /// (a triaxial `lateral_stress`, a `mean_stress`, a drained simple shear's
    /// `normal_stress`), written as `stress`, so that the stage stands without that one (a
    /// sweep runs the shear stages of a scene from packings prepared once).
    pub fn inherit_stress(&mut self, stress: f64) {
        match self {
            Self::Triaxial { lateral_stress: s, .. }
            | Self::ConstantP { mean_stress: s, .. }
            | Self::TrueTriaxial { mean_stress: s, .. } => {
                s.get_or_insert(stress);
            }
            Self::SimpleShear { normal_stress, constant_volume, .. } if *constant_volume != Some(true) => {
                normal_stress.get_or_insert(stress);
            }
            _ => {}
        }
    }
    /// The target stress of an isotropic stage.
    pub fn isotropic_stress(&self) -> Option<f64> {
        match self {
            Self::Isotropic { stress, .. } => Some(*stress),
            _ => None,
        }
    }
    /// Every stress the stage writes mapped by `f`, in the file's units.
    pub fn map_stresses(&mut self, f: impl Fn(f64) -> f64) {
        match self {
            Self::Isotropic { stress, .. } => *stress = f(*stress),
            Self::Triaxial { lateral_stress, stress_amplitude, .. } => {
                *lateral_stress = lateral_stress.map(&f);
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::ConstantVolume { stress_amplitude, .. } | Self::Oedometric { stress_amplitude, .. } => {
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::ConstantP { mean_stress, stress_amplitude, .. } => {
                *mean_stress = mean_stress.map(&f);
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::TrueTriaxial { mean_stress, .. } => *mean_stress = mean_stress.map(&f),
            Self::SimpleShear { normal_stress, stress_amplitude, .. } => {
                *normal_stress = normal_stress.map(&f);
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::Deformation { stress: Some(st), .. } => {
                for x in [&mut st.xx, &mut st.yy, &mut st.zz, &mut st.yz, &mut st.xz, &mut st.xy] {
                    *x = x.map(&f);
                }
            }
            Self::Deformation { stress: None, .. } | Self::Relax { .. } => {}
        }
    }
}

/// The axes (i, j) of a simple-shear plane written "ij" (v_i = γ̇·x_j).
pub fn parse_plane(p: &str) -> Option<(usize, usize)> {
    let axis = |c: char| "xyz".find(c);
    let mut ch = p.chars();
    let (i, j) = (axis(ch.next()?)?, axis(ch.next()?)?);
    (ch.next().is_none() && i != j).then_some((i, j))
}

/// The isotropic servo's largest rate when the scene gives none (per T0).
pub const DEFAULT_ISOTROPIC_RATE: f64 = 1e-3;

/// A scene file's keys, as serde reads and writes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneKeys {
    /// units of the numbers (default dimensionless)
    #[serde(default)]
    pub units: Units,
    /// `[material]`
    #[serde(default)]
    pub material: MaterialKeys,
    /// `[particles]`
    pub particles: ParticleKeys,
    /// `[numerics]`
    #[serde(default)]
    pub numerics: NumericsKeys,
    /// `[output]`
    #[serde(default, skip_serializing_if = "is_default")]
    pub output: OutputKeys,
    /// `[[stage]]`, in order
    #[serde(default, rename = "stage")]
    pub stages: Vec<StageSpec>,
}

/// Where the particles come from (lengths in the file's units).
#[derive(Debug, Clone, PartialEq)]
pub enum ParticleSource {
    /// A random loose packing generated in the host.
    Generate {
        /// number of spheres
        count: usize,
        /// radii
        distribution: Distribution,
        /// generator seed
        seed: u64,
        /// solid fraction of the generated loose packing
        solid_fraction: f64,
    },
    /// A packing file (dimdem CSV or Yade text).
    File {
        /// the file, as written (relative to the scene's directory)
        path: PathBuf,
        /// cell when the file does not state one
        cell: Option<[f64; 3]>,
        /// the file's lengths times this are in the scene's units
        scale: f64,
    },
}

/// Numerical choices, defaults applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Numerics {
    /// ξ (of every stage that does not give its own)
    pub damping_ratio: f64,
    /// the damping acts on the spins too
    pub damp_rotations: bool,
    /// Cundall's local damping α_l (of every stage that does not give its own; 0: none)
    pub local_damping: f64,
    /// Δt/Δt_c (paper's Δt_c) of a fixed step; for an adaptive one, the step it is compared
    /// with (0.3)
    pub dt_over_dt_c: f64,
    /// the step as the kernel takes it
    pub time_step: TimeStep,
    /// stability policy
    pub stability: StabilityPolicy,
    /// precision
    pub precision: Precision,
    /// math backend
    pub math: Math,
    /// steps between history rows
    pub output_every: u64,
    /// Verlet skin (L0)
    pub skin: f64,
    /// VTK snapshots every K steps (`[output] vtk_every`)
    pub vtk_every: Option<u64>,
}

/// A checked scene, in the file's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// file name, "built-in default scene", or what it was derived from and how
    pub source: String,
    /// directory that relative packing paths are resolved against
    pub dir: PathBuf,
    /// the TOML text the scene was read from (stored in checkpoints, used for locations)
    pub text: String,
    /// written by the program ([`Self::derive`]), not read from a file: its messages name no
    /// line, since the user has no such text
    pub derived: bool,
    /// the keys as written
    pub keys: SceneKeys,
    /// ν, μ
    pub material: Material,
    /// ρ and E of an SI scene
    pub si: Option<(f64, f64)>,
    /// the particles
    pub particles: ParticleSource,
    /// the numerics
    pub numerics: Numerics,
}

/// Line (1-based) of `key` inside table `table` (`"stage"` with its index for arrays).
fn locate(text: &str, table: &str, index: usize, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut seen = 0usize;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            current = h.trim().to_string();
            if current == table {
                seen += 1;
            }
            continue;
        }
        if let Some(h) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            current = h.trim().to_string();
            continue;
        }
        let in_table = current == table && (table != "stage" || seen == index + 1);
        if in_table || (table.is_empty() && current.is_empty()) {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == key {
                    return Some(n + 1);
                }
            }
        }
    }
    None
}

/// Where a key is: its table (`""` at the top, `"stage"` for `[[stage]]` with its index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key<'a> {
    /// the table
    pub table: &'a str,
    /// index in an array of tables
    pub index: usize,
    /// the key
    pub key: &'a str,
}

impl<'a> Key<'a> {
    /// A key of `[table]` (or of the top level with `""`).
    pub fn of(table: &'a str, key: &'a str) -> Self {
        Self { table, index: 0, key }
    }
    /// A key of the `index`-th `[[stage]]`.
    pub fn stage(index: usize, key: &'a str) -> Self {
        Self { table: "stage", index, key }
    }
    fn shown(&self) -> String {
        match self.table {
            "stage" => format!("[[stage]] #{} `{}`", self.index + 1, self.key),
            "" => format!("`{}`", self.key),
            t => format!("[{t}] `{}`", self.key),
        }
    }
}

impl Scene {
    /// Reads and checks a scene file.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let text = crate::error::read_input(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::parse(&text, &path.display().to_string(), dir)
    }

    /// The built-in default scene.
    pub fn default_scene() -> Self {
        Self::parse(DEFAULT_SCENE, "built-in default scene", PathBuf::from("."))
            .expect("the built-in default scene is valid (a unit test checks it)")
    }

    /// The error at `key`, with the line where it is written when it is.
    pub fn error(&self, key: Key<'_>, msg: impl std::fmt::Display) -> InputError {
        InputError::at(&self.source, self.line_of(key), Some(key.shown()), msg)
    }

    /// The line where `key` is written (none in a derived scene, whose text the user has not).
    fn line_of(&self, key: Key<'_>) -> Option<usize> {
        if self.derived {
            None
        } else {
            locate(&self.text, key.table, key.index, key.key)
        }
    }

    /// A derived scene: these keys changed by `change`, written as TOML and read back, so it
    /// is checked as a file is and its messages point into its own text. `how` says what was
    /// derived ("density scaling rho -> 4 rho") and becomes part of its `source`.
    pub fn derive(&self, how: &str, change: impl FnOnce(&mut SceneKeys)) -> Result<Self, InputError> {
        let mut keys = self.keys.clone();
        change(&mut keys);
        let text = toml::to_string(&keys).map_err(|e| InputError::at(&self.source, None, None, e))?;
        Self::parse_as(&text, &format!("{} ({how})", self.source), self.dir.clone(), true)
    }

    /// Parses and checks TOML `text` read from `file`.
    pub fn parse(text: &str, file: &str, dir: PathBuf) -> Result<Self, InputError> {
        Self::parse_as(text, file, dir, false)
    }

    /// [`Self::parse`], or the text of a derived scene (`derived`: its messages name no line).
    pub fn parse_text(text: &str, file: &str, dir: PathBuf, derived: bool) -> Result<Self, InputError> {
        Self::parse_as(text, file, dir, derived)
    }

    fn parse_as(text: &str, file: &str, dir: PathBuf, derived: bool) -> Result<Self, InputError> {
        let keys: SceneKeys =
            toml::from_str(text).map_err(|e| stage_error(text, file).unwrap_or_else(|| serde_error(text, file, &e)))?;
        let mut sc = Self {
            source: file.to_string(),
            dir,
            text: text.to_string(),
            derived,
            material: Material::default(),
            si: None,
            particles: ParticleSource::File { path: PathBuf::new(), cell: None, scale: 1.0 },
            numerics: Numerics {
                damping_ratio: 0.0,
                damp_rotations: false,
                local_damping: 0.0,
                dt_over_dt_c: 0.0,
                time_step: TimeStep::FractionOfPaper(0.0),
                stability: StabilityPolicy::Paper,
                precision: Precision::F64,
                math: Math::Libm,
                output_every: 1,
                skin: 0.0,
                vtk_every: None,
            },
            keys,
        };
        sc.check()?;
        Ok(sc)
    }

    /// Checks every key and fills the typed views (defaults applied, file units).
    fn check(&mut self) -> Result<(), InputError> {
        let k = self.keys.clone();
        let m = &k.material;
        self.si = match k.units {
            Units::Dimensionless => {
                for (key, v) in [("density", m.density), ("youngs_modulus", m.youngs_modulus)] {
                    if v.is_some() {
                        return Err(self.error(
                            Key::of("material", key),
                            "has no meaning with units = \"dimensionless\" (rho = E = 1); use units = \"si\"",
                        ));
                    }
                }
                None
            }
            Units::Si => Some((
                self.require(Key::of("material", "density"), m.density)?,
                self.require(Key::of("material", "youngs_modulus"), m.youngs_modulus)?,
            )),
        };
        self.material = Material {
            poisson: m.poisson.unwrap_or(0.3),
            friction: m.friction.unwrap_or(0.5),
            rolling_friction: m.rolling_friction.unwrap_or(0.0),
            restitution: m.restitution.unwrap_or(1.0),
        };
        if self.material.rolling_friction > 0.0 && self.material.friction == 0.0 {
            return Err(self.error(
                Key::of("material", "rolling_friction"),
                "> 0 needs friction > 0: without friction the spheres do not spin".to_string(),
            ));
        }
        self.particles = self.check_particles(&k.particles)?;
        self.numerics = self.check_numerics(&k.numerics)?;
        self.numerics.vtk_every = match k.output.vtk_every {
            Some(v) if v >= 1 => Some(v as u64),
            Some(v) => return Err(self.error(Key::of("output", "vtk_every"), format!("= {v}: must be >= 1"))),
            None => None,
        };
        // the kernel's own validation of what the scene gives it, mapped back to the keys
        self.params().validate().map_err(|e| self.config_error(e))?;
        self.check_stages(&k.stages)
    }

    fn positive(&self, key: Key<'_>, v: Option<f64>) -> Result<Option<f64>, InputError> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(self.error(key, format!("= {}: must be a finite number > 0", Number(x))))
            }
            v => Ok(v),
        }
    }

    fn require(&self, key: Key<'_>, v: Option<f64>) -> Result<f64, InputError> {
        match self.positive(key, v)? {
            Some(x) => Ok(x),
            None => Err(self.error(key, "is required: a finite number > 0")),
        }
    }

    fn max_steps(&self, i: usize, v: Option<i64>) -> Result<u64, InputError> {
        match v {
            Some(k) if k >= 1 => Ok(k as u64),
            Some(k) => Err(self.error(Key::stage(i, "max_steps"), format!("= {k}: must be >= 1"))),
            None => Ok(DEFAULT_MAX_STEPS),
        }
    }

    /// Cundall's local damping α_l: 0 <= α_l < 1 (at 1 a force along the motion would vanish).
    fn local_damping(&self, key: Key<'_>, a: f64) -> Result<(), InputError> {
        if a.is_finite() && (0.0..1.0).contains(&a) {
            return Ok(());
        }
        Err(self.error(
            key,
            format!("= {}: allowed 0 <= local_damping < 1 (Yade scripts use 0.05 to 0.4, PFC 0.7)", Number(a)),
        ))
    }

    /// A stage's restitution e: the kernel's rule for `[material] restitution` (0 < e <= 1).
    fn restitution(&self, key: Key<'_>, e: f64) -> Result<(), InputError> {
        match (dimdem_core::Material { restitution: e, ..dimdem_core::Material::default() }).validate() {
            Ok(()) => Ok(()),
            Err(_) => Err(self.error(key, format!("= {}: allowed 0 < restitution <= 1 (1: no dashpots)", Number(e)))),
        }
    }

    fn ufr(&self, i: usize, v: Option<f64>) -> Result<(), InputError> {
        match v {
            Some(u) if !(u.is_finite() && u > 0.0 && u < 1.0) => {
                Err(self.error(Key::stage(i, "ufr_below"), format!("= {}: allowed 0 < ufr_below < 1", Number(u))))
            }
            _ => Ok(()),
        }
    }

    /// A kernel [`ConfigError`] about a value the scene gave, at the key that gave it.
    fn config_error(&self, e: ConfigError) -> InputError {
        let name = match e {
            ConfigError::NonPositive(n) | ConfigError::NonFinite(n) => n,
            ConfigError::OutOfRange { name, .. } => name,
            _ => "",
        };
        let key = match name {
            "poisson" | "friction" | "rolling_friction" | "restitution" => Key::of("material", name),
            "damping_ratio" | "dt_over_dt_c" | "skin" | "safety" | "local_damping" => Key::of("numerics", name),
            _ => return InputError::at(&self.source, None, None, e),
        };
        // the kernel's message names the value itself: show the location, then the message
        let table = if key.table.is_empty() { String::new() } else { format!("[{}]", key.table) };
        InputError::at(&self.source, self.line_of(key), (!table.is_empty()).then_some(table), e)
    }

    fn check_particles(&self, p: &ParticleKeys) -> Result<ParticleSource, InputError> {
        let key = |k| Key::of("particles", k);
        if let Some(file) = &p.packing {
            for (k, set) in [
                ("count", p.count.is_some()),
                ("radius_min", p.radius_min.is_some()),
                ("radius_max", p.radius_max.is_some()),
                ("distribution", p.distribution.is_some()),
                ("radii", p.radii.is_some()),
                ("fractions", p.fractions.is_some()),
                ("radius_median", p.radius_median.is_some()),
                ("log_sigma", p.log_sigma.is_some()),
                ("sizes", p.sizes.is_some()),
                ("passing", p.passing.is_some()),
                ("seed", p.seed.is_some()),
                ("solid_fraction", p.solid_fraction.is_some()),
            ] {
                if set {
                    return Err(self.error(key(k), "cannot be combined with `packing` (the file gives the particles)"));
                }
            }
            let cell = match &p.cell {
                None => None,
                Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite() && *x > 0.0) => Some([v[0], v[1], v[2]]),
                Some(v) => {
                    return Err(
                        self.error(key("cell"), format!("= {v:?}: must be [lx, ly, lz], three finite numbers > 0"))
                    )
                }
            };
            let scale = self.positive(key("packing_scale"), p.packing_scale)?.unwrap_or(1.0);
            return Ok(ParticleSource::File { path: PathBuf::from(file), cell, scale });
        }
        for (k, set) in [("cell", p.cell.is_some()), ("packing_scale", p.packing_scale.is_some())] {
            if set {
                return Err(self.error(key(k), "has a meaning only with `packing = \"file\"`"));
            }
        }
        let count = match p.count {
            Some(n) if n >= 2 => n as usize,
            Some(n) => return Err(self.error(key("count"), format!("= {n}: at least 2 spheres"))),
            None => return Err(self.error(key("count"), "is required (or give `packing = \"file\"`)")),
        };
        let distribution = Distribution::from_keys(&DistributionKeys {
            kind: p.distribution.as_deref(),
            radius_min: p.radius_min,
            radius_max: p.radius_max,
            radii: p.radii.as_deref(),
            fractions: p.fractions.as_deref(),
            radius_median: p.radius_median,
            log_sigma: p.log_sigma,
            sizes: p.sizes.as_deref(),
            passing: p.passing.as_deref(),
        })
        .map_err(|e| self.error(key(e.key), e.message))?;
        let seed = match p.seed {
            Some(s) if s >= 0 => s as u64,
            Some(s) => return Err(self.error(key("seed"), format!("= {s}: must be >= 0"))),
            None => 1,
        };
        let phi = p.solid_fraction.unwrap_or(0.3);
        if !(phi > 0.0 && phi <= 0.35) {
            return Err(self.error(
                key("solid_fraction"),
                format!("= {}: a generated loose packing needs 0 < solid_fraction <= 0.35", Number(phi)),
            ));
        }
        Ok(ParticleSource::Generate { count, distribution, seed, solid_fraction: phi })
    }

    fn check_numerics(&self, n: &NumericsKeys) -> Result<Numerics, InputError> {
        let key = |k| Key::of("numerics", k);
        let dt_over_dt_c = n.dt_over_dt_c.unwrap_or(0.3);
        let time_step = match n.time_step.unwrap_or_default() {
            StepKind::Fixed => {
                if n.safety.is_some() {
                    return Err(self.error(key("safety"), "has a meaning only with time_step = \"adaptive\""));
                }
                TimeStep::FractionOfPaper(dt_over_dt_c)
            }
            StepKind::Adaptive => {
                if n.dt_over_dt_c.is_some() {
                    return Err(self.error(
                        key("dt_over_dt_c"),
                        "has no meaning with time_step = \"adaptive\" (the step follows the contacts' bound; give `safety`)",
                    ));
                }
                if n.stability == Some(Stability::Paper) {
                    return Err(self.error(
                        key("stability"),
                        "= \"paper\" cannot hold an adaptive step, which is checked against the contacts' rigorous bound: remove it or give \"rigorous\"",
                    ));
                }
                TimeStep::Adaptive { safety: n.safety.unwrap_or(dimdem_core::ADAPTIVE_SAFETY) }
            }
        };
        let stability = match time_step {
            TimeStep::Adaptive { .. } => StabilityPolicy::Rigorous,
            _ => StabilityPolicy::from(n.stability.unwrap_or_default()),
        };
        if stability == StabilityPolicy::Paper && dt_over_dt_c > 1.0 {
            return Err(self.error(
                key("dt_over_dt_c"),
                format!("= {}: exceeds the paper's stability bound dt_c = 2 R_min sqrt(rho/E) (allowed <= 1 with stability = \"paper\"; \"rigorous\" checks the contacts instead)", Number(dt_over_dt_c)),
            ));
        }
        let precision = n.precision.unwrap_or_default();
        let math = n.math.unwrap_or_default();
        if math == Math::Micromath && precision == Precision::F64 {
            return Err(self.error(key("math"), "= \"micromath\" needs precision = \"f32\" (micromath is f32 only)"));
        }
        let local_damping = n.local_damping.unwrap_or(0.0);
        self.local_damping(key("local_damping"), local_damping)?;
        let output_every = match n.output_every {
            Some(k) if k >= 1 => k as u64,
            Some(k) => return Err(self.error(key("output_every"), format!("= {k}: must be >= 1"))),
            None => 100,
        };
        Ok(Numerics {
            damping_ratio: n.damping_ratio.unwrap_or(0.1),
            damp_rotations: n.damp_rotations.unwrap_or(false),
            local_damping,
            dt_over_dt_c,
            time_step,
            stability,
            precision,
            math,
            output_every,
            skin: n.skin.unwrap_or(0.1),
            vtk_every: None,
        })
    }

    fn check_stages(&self, stages: &[StageSpec]) -> Result<(), InputError> {
        if stages.is_empty() {
            return Err(self.error(Key::of("", "stage"), "list is empty: give at least one [[stage]]"));
        }
        let mut isotropic_before = false;
        for (i, st) in stages.iter().enumerate() {
            let key = |k| Key::stage(i, k);
            let finite = |k, x: f64| {
                if x.is_finite() {
                    Ok(())
                } else {
                    Err(self.error(key(k), "must be a finite number"))
                }
            };
            // a stress that may default to the last isotropic stage's
            let inherited = |k: &'static str, v: Option<f64>| -> Result<(), InputError> {
                self.positive(key(k), v)?;
                if v.is_none() && !isotropic_before {
                    return Err(self.error(key(k), "is required (no earlier isotropic stage to take it from)"));
                }
                Ok(())
            };
            // the rate and the end of a strain-controlled stage: `until` of the rate's sign,
            // or the cyclic keys
            let driven = |rate_key: &'static str, rate: f64, until_key: &'static str, until: Option<f64>| {
                finite(rate_key, rate)?;
                if rate == 0.0 {
                    return Err(self.error(
                        key(rate_key),
                        "= 0: a strain-controlled stage needs a non-zero rate (compression positive)",
                    ));
                }
                let cyclic = st.cyclic().unwrap_or((None, None, None));
                self.check_cycles(i, cyclic, until_key, until.is_some())?;
                let ramp = self.positive(key("ramp_strain"), st.ramp_strain())?;
                // the ramp ends before the stage's strain does (its target, or its amplitude)
                let room = |r: f64, bound: f64, name: &str| {
                    if r < bound.abs() {
                        Ok(())
                    } else {
                        Err(self.error(
                            key("ramp_strain"),
                            format!("= {}: must be below |{name}| = {}", Number(r), Number(bound.abs())),
                        ))
                    }
                };
                if cyclic.0.is_some() {
                    return match (ramp, cyclic.1) {
                        (Some(r), Some(a)) => room(r, a, "amplitude"),
                        _ => Ok(()),
                    };
                }
                let Some(e) = until else {
                    return Err(self.error(key(until_key), "is required (or give cycles and amplitude)"));
                };
                finite(until_key, e)?;
                if !(e != 0.0 && e.signum() == rate.signum() && e.abs() < 1.0) {
                    return Err(self.error(
                        key(until_key),
                        format!("= {}: must have the sign of {rate_key} and |e| < 1", Number(e)),
                    ));
                }
                ramp.map_or(Ok(()), |r| room(r, e, until_key))
            };
            self.max_steps(i, st.max_steps())?;
            if let Some(xi) = st.damping_ratio() {
                if !(xi.is_finite() && xi >= 0.0) {
                    return Err(self.error(
                        key("damping_ratio"),
                        format!("= {}: allowed a finite damping ratio >= 0", Number(xi)),
                    ));
                }
            }
            if let Some(a) = st.local_damping() {
                self.local_damping(key("local_damping"), a)?;
            }
            if let Some(e) = st.restitution() {
                self.restitution(key("restitution"), e)?;
            }
            match st {
                StageSpec::Isotropic { stress, strain_rate, ufr_below, .. } => {
                    self.require(key("stress"), Some(*stress))?;
                    self.positive(key("strain_rate"), *strain_rate)?;
                    self.ufr(i, *ufr_below)?;
                    isotropic_before = true;
                }
                StageSpec::Triaxial { strain_rate, until_axial_strain, lateral_stress, servo_max_rate, .. } => {
                    driven("strain_rate", *strain_rate, "until_axial_strain", *until_axial_strain)?;
                    inherited("lateral_stress", *lateral_stress)?;
                    self.positive(key("servo_max_rate"), *servo_max_rate)?;
                }
                StageSpec::ConstantVolume { strain_rate, until_axial_strain, .. }
                | StageSpec::Oedometric { strain_rate, until_axial_strain, .. } => {
                    driven("strain_rate", *strain_rate, "until_axial_strain", *until_axial_strain)?;
                }
                StageSpec::ConstantP { strain_rate, until_axial_strain, mean_stress, servo_max_rate, .. } => {
                    driven("strain_rate", *strain_rate, "until_axial_strain", *until_axial_strain)?;
                    inherited("mean_stress", *mean_stress)?;
                    self.positive(key("servo_max_rate"), *servo_max_rate)?;
                }
                StageSpec::TrueTriaxial { b, strain_rate, until_axial_strain, mean_stress, servo_max_rate, .. } => {
                    driven("strain_rate", *strain_rate, "until_axial_strain", Some(*until_axial_strain))?;
                    if *strain_rate < 0.0 {
                        return Err(self.error(
                            key("strain_rate"),
                            "< 0: a true triaxial stage loads z as the major axis (compression positive)",
                        ));
                    }
                    if !(0.0..=1.0).contains(b) {
                        return Err(self.error(key("b"), format!("= {}: allowed 0 <= b <= 1", Number(*b))));
                    }
                    inherited("mean_stress", *mean_stress)?;
                    self.positive(key("servo_max_rate"), *servo_max_rate)?;
                }
                StageSpec::SimpleShear {
                    shear_rate,
                    plane,
                    normal_stress,
                    constant_volume,
                    until_shear_strain,
                    servo_max_rate,
                    ..
                } => {
                    if let Some(p) = plane {
                        if parse_plane(p).is_none() {
                            return Err(self.error(
                                key("plane"),
                                format!(
                                    "= \"{p}\": allowed \"xy\", \"xz\", \"yx\", \"yz\", \"zx\", \"zy\" (motion, then normal)"
                                ),
                            ));
                        }
                    }
                    finite("shear_rate", *shear_rate)?;
                    if *shear_rate == 0.0 {
                        return Err(self.error(key("shear_rate"), "= 0: a simple shear stage needs a non-zero rate"));
                    }
                    let cyclic = st.cyclic().unwrap_or((None, None, None));
                    self.check_cycles(i, cyclic, "until_shear_strain", until_shear_strain.is_some())?;
                    if cyclic.0.is_none() {
                        let Some(g) = *until_shear_strain else {
                            return Err(
                                self.error(key("until_shear_strain"), "is required (or give cycles and amplitude)")
                            );
                        };
                        finite("until_shear_strain", g)?;
                        if !(g != 0.0 && g.signum() == shear_rate.signum() && g.abs() <= 100.0) {
                            return Err(self.error(
                                key("until_shear_strain"),
                                format!("= {}: must have the sign of shear_rate and |g| <= 100", Number(g)),
                            ));
                        }
                    }
                    if *constant_volume == Some(true) {
                        if normal_stress.is_some() {
                            return Err(self.error(
                                key("normal_stress"),
                                "cannot be combined with constant_volume = true (the normal length is held)",
                            ));
                        }
                    } else {
                        inherited("normal_stress", *normal_stress)?;
                    }
                    self.positive(key("servo_max_rate"), *servo_max_rate)?;
                }
                StageSpec::Deformation { velocity_gradient, stress, duration, servo_max_rate, .. } => {
                    for x in velocity_gradient.iter().flatten() {
                        finite("velocity_gradient", *x)?;
                    }
                    self.require(key("duration"), Some(*duration))?;
                    for (ci, cj, v, name) in stress.map(|s| s.components()).unwrap_or_default() {
                        if !v.is_finite() {
                            return Err(self.error(key("stress"), format!("`{name}` must be a finite number")));
                        }
                        // cohesionless spheres carry no tension: a held normal stress is a
                        // compression (shear components take either sign)
                        if ci == cj && v <= 0.0 {
                            return Err(self.error(
                                key("stress"),
                                format!(
                                    "`{name}` = {}: a held normal stress must be > 0 (compression positive; cohesionless spheres carry no tension)",
                                    Number(v)
                                ),
                            ));
                        }
                    }
                    self.positive(key("servo_max_rate"), *servo_max_rate)?;
                }
                StageSpec::Relax { max_steps, ufr_below, .. } => {
                    self.ufr(i, *ufr_below)?;
                    if max_steps.is_none() && ufr_below.is_none() {
                        return Err(self.error(key("max_steps"), "is required for a relax stage (or give ufr_below)"));
                    }
                }
            }
        }
        Ok(())
    }

    /// The cyclic keys of stage `i`: `cycles` ≥ 1 with exactly one of `amplitude` and
    /// `stress_amplitude` (> 0), and no `until_*` strain; neither amplitude without `cycles`.
    fn check_cycles(
        &self,
        i: usize,
        (cycles, amp, samp): CyclicKeys,
        until: &str,
        has_until: bool,
    ) -> Result<(), InputError> {
        let key = |k| Key::stage(i, k);
        self.positive(key("amplitude"), amp)?;
        self.positive(key("stress_amplitude"), samp)?;
        match cycles {
            None => {
                for (k, set) in [("amplitude", amp.is_some()), ("stress_amplitude", samp.is_some())] {
                    if set {
                        return Err(self.error(key(k), "needs `cycles` (the number of full cycles)"));
                    }
                }
                Ok(())
            }
            Some(n) if !(1..=1_000_000).contains(&n) => {
                Err(self.error(key("cycles"), format!("= {n}: allowed 1 to 1000000")))
            }
            Some(_) => {
                if has_until {
                    return Err(self.error(key(until), "cannot be combined with `cycles` (the cycles end the stage)"));
                }
                match (amp, samp) {
                    (Some(_), Some(_)) => {
                        Err(self.error(key("stress_amplitude"), "cannot be combined with `amplitude`: give one"))
                    }
                    (None, None) => {
                        Err(self.error(key("amplitude"), "is required with `cycles` (or give stress_amplitude)"))
                    }
                    _ => Ok(()),
                }
            }
        }
    }

    /// The stage whose curve a run is judged by (0-based): the last axial shear stage (by q/p
    /// against ε_a), else the last simple shear stage (by τ/σ_n against γ), else the last
    /// stage.
    pub fn judged_stage(&self) -> usize {
        let st = &self.keys.stages;
        st.iter()
            .rposition(|s| s.kind().is_shear())
            .or_else(|| st.iter().rposition(|s| s.kind() == StageKind::SimpleShear))
            .unwrap_or(st.len().saturating_sub(1))
    }
    /// The kind of [`Self::judged_stage`] (isotropic for a scene without stages).
    pub fn judged_kind(&self) -> StageKind {
        self.keys.stages.get(self.judged_stage()).map_or(StageKind::Isotropic, StageSpec::kind)
    }

    /// The kernel's parameters this scene gives: ν, μ, ξ, the step (a fraction of the paper's
    /// Δt_c, or adaptive), the policy and the skin (the kernel resolves α̃ and Δt̃ from its
    /// particles).
    pub fn params(&self) -> Params {
        let n = &self.numerics;
        Params {
            material: self.material,
            damping: Damping::Ratio(n.damping_ratio),
            damp_rotations: n.damp_rotations,
            local_damping: n.local_damping,
            time_step: n.time_step,
            policy: n.stability,
            skin: n.skin,
            ..Params::default()
        }
    }

    /// The scales of an SI scene whose smallest radius is `r_min` (m): L0 = 2·R_min; `None`
    /// for a dimensionless scene.
    pub fn scales(&self, r_min: f64) -> Result<Option<Scales>, InputError> {
        match self.si {
            None => Ok(None),
            Some((rho, e)) => Scales::with_default_l0(KgPerM3(rho), Pascals(e), Meters(r_min))
                .map(Some)
                .map_err(|e| InputError::at(&self.source, None, None, e)),
        }
    }
}

fn is_default(o: &OutputKeys) -> bool {
    *o == OutputKeys::default()
}

/// The step budget of a stage that gives none.
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000;

/// A TOML or serde error as one line: `FILE:LINE: \`key\`: message` (the key when the line
/// holds one and the message does not already name it).
fn serde_error(text: &str, file: &str, e: &toml::de::Error) -> InputError {
    let msg = e.message().replace('\n', " ");
    let Some(span) = e.span() else { return InputError::at(file, None, None, msg) };
    let start = span.start.min(text.len());
    let line = text[..start].matches('\n').count() + 1;
    let key = text
        .lines()
        .nth(line - 1)
        .and_then(|l| l.split_once('='))
        .map(|(k, _)| k.trim().to_string())
        .filter(|k| !k.is_empty() && !k.starts_with('[') && !msg.contains(&format!("`{k}`")));
    InputError::at(file, Some(line), key.map(|k| format!("`{k}`:")), msg)
}

/// A serde error inside a `[[stage]]` table, at its own line: toml reports such errors at the
/// start of the stage array (a stage is an internally tagged enum, read from a buffered
/// table), so each stage is read again alone to find the one at fault and the key: the key
/// the message names (an unknown field), else the key without which the error goes away (a
/// wrong type). `None` when every stage reads alone (the error is elsewhere).
fn stage_error(text: &str, file: &str) -> Option<InputError> {
    let doc: toml::Table = toml::from_str(text).ok()?;
    for (i, st) in doc.get("stage")?.as_array()?.iter().enumerate() {
        let Err(e) = st.clone().try_into::<StageSpec>() else { continue };
        let msg = e.message().replace('\n', " ");
        let table = st.as_table()?;
        let named = table.keys().find(|k| msg.contains(&format!("`{k}`")));
        let culprit = named.or_else(|| {
            table.keys().filter(|k| *k != "kind").find(|k| {
                let mut t = table.clone();
                t.remove(*k);
                match toml::Value::Table(t).try_into::<StageSpec>() {
                    Ok(_) => true,
                    Err(e) => e.message().contains(&format!("missing field `{k}`")),
                }
            })
        })?;
        let key = Key::stage(i, culprit);
        return Some(InputError::at(file, locate(text, "stage", i, culprit), Some(format!("{}:", key.shown())), msg));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_in_a_later_stage_names_its_line_stage_and_key() {
        let text = "[particles]\ncount = 10\nradius_min = 0.5\nradius_max = 0.75\n\n[[stage]]\nkind = \"isotropic\"\n\
                    stress = 1e-4\n\n[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-5\nuntil_axial_strain = 0.1\n\
                    lateral_stres = 1e-4\n";
        let e = parse(text).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:14: [[stage]] #2 `lateral_stres`: unknown field `lateral_stres`"), "{e}");
        let e = parse(&text.replace("lateral_stres = 1e-4", "lateral_stress = \"1e-4\"")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:14: [[stage]] #2 `lateral_stress`: invalid type: string"), "{e}");
        let e = parse(&text.replace("lateral_stres = 1e-4", "cycles = 1.5")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:14: [[stage]] #2 `cycles`: invalid type"), "{e}");
    }

    fn parse(t: &str) -> Result<Scene, InputError> {
        Scene::parse(t, "s.toml", PathBuf::new())
    }

    const OK: &str = "units = \"dimensionless\"\n[particles]\ncount = 10\nradius_min = 0.5\nradius_max = 0.75\n[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n";

    #[test]
    fn default_scene_is_valid() {
        let s = Scene::default_scene();
        assert_eq!(s.keys.stages.len(), 2);
        assert!(matches!(s.particles, ParticleSource::Generate { count: 1000, .. }));
    }

    #[test]
    fn bad_inputs_name_the_file_line_and_key() {
        // (scene text, expected fragment of the one-line message)
        let shear = "[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-5\nuntil_axial_strain = 0.1\n";
        let table: &[(&str, &str)] = &[
            (
                "units = \"imperial\"\n[particles]\ncount=2\nradius_min=1\n[[stage]]\nkind=\"relax\"\nmax_steps=1",
                "s.toml:1: `units`: unknown variant `imperial`",
            ),
            (&OK.replace("radius_min = 0.5", "radius_min = -0.5"), "s.toml:4: [particles] `radius_min` = -0.5"),
            (
                &OK.replace("[particles]", "[material]\npoisson = 0.5\n[particles]"),
                "s.toml:3: [material] `poisson` = 0.5 is out of range: allowed -1 to 0.5",
            ),
            (
                &OK.replace("[particles]", "[material]\nfriction = -1\n[particles]"),
                "s.toml:3: [material] `friction` = -1 is out of range",
            ),
            (
                &OK.replace("[particles]", "[material]\nrolling_friction = -0.1\n[particles]"),
                "s.toml:3: [material] `rolling_friction` = -0.1 is out of range",
            ),
            (
                &OK.replace("[particles]", "[material]\nrestitution = 0\n[particles]"),
                "s.toml:3: [material] `restitution` = 0 is out of range: allowed 0 to 1",
            ),
            (
                &OK.replace("[particles]", "[material]\nrestitution = 1.5\n[particles]"),
                "s.toml:3: [material] `restitution` = 1.5 is out of range: allowed 0 to 1",
            ),
            (
                &OK.replace("[particles]", "[material]\nfriction = 0\nrolling_friction = 0.1\n[particles]"),
                "s.toml:4: [material] `rolling_friction` > 0 needs friction > 0",
            ),
            (&OK.replace("[particles]", "[material]\ndensity = 2500.0\n[particles]"), "`density` has no meaning"),
            (&OK.replace("stress = 1e-4", "stress = 0.0"), "s.toml:8: [[stage]] #1 `stress` = 0"),
            (&OK.replace("kind = \"isotropic\"", "kind = \"shear\""), "unknown variant `shear`"),
            (
                &(OK.to_string() + "[numerics]\ndt_over_dt_c = 1.5\n"),
                "s.toml:10: [numerics] `dt_over_dt_c` = 1.5: exceeds the paper's stability bound",
            ),
            (
                &(OK.to_string() + "[numerics]\ndamping_ratio = -0.1\n"),
                "s.toml:10: [numerics] `damping_ratio` = -0.1 is out of range",
            ),
            (
                &(OK.to_string() + "[numerics]\nskin = 0\n"),
                "s.toml:10: [numerics] `skin` must be a finite number greater than 0",
            ),
            (&(OK.to_string() + "[numerics]\nfoo = 1\n"), "s.toml:10: unknown field `foo`"),
            (&(OK.to_string() + "[numerics]\nprecision = \"f16\"\n"), "s.toml:10: `precision`: unknown variant `f16`"),
            (
                &OK.replace("radius_max = 0.75", "radius_max = 10.5"),
                "s.toml:5: [particles] `radius_max` gives a size ratio R_max/R_min = 21",
            ),
            ("[particles\n", "s.toml:1:"),
            (&(OK.to_string() + "[numerics]\nmath = \"micromath\"\n"), "needs precision = \"f32\""),
            (
                &(OK.to_string() + "[numerics]\nlocal_damping = 1.0\n"),
                "s.toml:10: [numerics] `local_damping` = 1: allowed 0 <= local_damping < 1",
            ),
            (
                &OK.replace("stress = 1e-4", "stress = 1e-4\nlocal_damping = -0.2"),
                "s.toml:9: [[stage]] #1 `local_damping` = -0.2: allowed 0 <= local_damping < 1",
            ),
            (
                &OK.replace("stress = 1e-4", "stress = 1e-4\nrestitution = 0"),
                "s.toml:9: [[stage]] #1 `restitution` = 0: allowed 0 < restitution <= 1",
            ),
            (
                &OK.replace("stress = 1e-4", "stress = 1e-4\nrestitution = 1.2"),
                "s.toml:9: [[stage]] #1 `restitution` = 1.2: allowed 0 < restitution <= 1",
            ),
            (&(OK.to_string() + &shear.replace("1e-5", "0.0")), "`strain_rate` = 0: a strain-controlled stage needs"),
            (&(OK.to_string() + &shear.replace("= 0.1", "= -0.1")), "`until_axial_strain` = -0.1: must have the sign"),
            (&(OK.to_string() + shear + "ufr_below = 0.01\n"), "unknown field `ufr_below`"),
            (
                &(OK.to_string() + &shear.replace("triaxial", "constant_volume") + "servo_max_rate = 1e-3\n"),
                "unknown field `servo_max_rate`",
            ),
            (&OK.replace("stress = 1e-4", "stress = 1e-4\nservo_max_rate = 1e-3"), "unknown field `servo_max_rate`"),
            (
                &OK.replace("[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n", shear),
                "s.toml: [[stage]] #1 `lateral_stress` is required",
            ),
            (
                &OK.replace("seed", "x").replace("count = 10", "count = 10\npacking = \"p.csv\""),
                "[particles] `count` cannot be combined with `packing`",
            ),
            (
                &OK.replace("count = 10\nradius_min = 0.5\nradius_max = 0.75", "packing = \"p.csv\"\nseed = 3"),
                "[particles] `seed` cannot be combined",
            ),
            (
                &OK.replace("count = 10", "count = 10\ncell = [10.0, 10.0, 10.0]"),
                "[particles] `cell` has a meaning only with",
            ),
            (
                &OK.replace("radius_max = 0.75", "radius_max = 0.75\nradii = [0.5]"),
                "[particles] `radii` has no meaning with distribution = \"uniform\"",
            ),
        ];
        for (text, want) in table {
            let e = parse(text).expect_err(text).to_string();
            assert!(e.contains(want), "{e:?} does not contain {want:?}");
            assert!(!e.contains('\n'), "one line: {e:?}");
        }
    }

    #[test]
    fn si_scene_keeps_its_units_until_resolved() {
        let t = "units = \"si\"\n[material]\ndensity = 2500.0\nyoungs_modulus = 70e9\n[particles]\ncount = 10\nradius_min = 0.5e-3\nradius_max = 0.75e-3\n[[stage]]\nkind = \"isotropic\"\nstress = 7e6\nstrain_rate = 5291.0\n";
        let s = parse(t).unwrap();
        assert_eq!(s.si, Some((2500.0, 70e9)));
        let ParticleSource::Generate { distribution: Distribution::Uniform { min, max }, .. } = s.particles else {
            panic!()
        };
        assert_eq!((min, max), (0.5e-3, 0.75e-3));
        let sc = s.scales(min).unwrap().unwrap();
        assert!((sc.l0().0 - 1e-3).abs() < 1e-18);
    }

    #[test]
    fn a_derived_scene_reads_back_as_written_and_names_its_origin() {
        let s = Scene::default_scene();
        let d = s.derive("unchanged", |_| {}).unwrap();
        assert_eq!(d.keys, s.keys);
        assert_eq!(d.source, "built-in default scene (unchanged)");
        let fast = s.derive("rates x 4", |k| k.stages.iter_mut().for_each(|st| st.map_rates(|r| 4.0 * r))).unwrap();
        let StageSpec::Triaxial { strain_rate, .. } = fast.keys.stages[1] else { panic!() };
        assert_eq!(strain_rate, 4.0 * 2e-5);
        // a derived value the checks refuse is reported in the derived scene, not the file
        let e = s.derive("zero stress", |k| k.stages[0].map_stresses(|_| 0.0)).unwrap_err().to_string();
        assert!(e.starts_with("built-in default scene (zero stress):"), "{e}");
    }
}
