//! The keys of a scene file as serde reads and writes them: units, `[material]`,
//! `[particles]`, `[numerics]`, `[output]` and the `[[stage]]` kinds, with their defaults.

use super::*;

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

/// The axes (i, j) of a simple-shear plane written "ij" (v_i = γ̇·x_j).
pub fn parse_plane(p: &str) -> Option<(usize, usize)> {
    let axis = |c: char| "xyz".find(c);
    let mut ch = p.chars();
    let (i, j) = (axis(ch.next()?)?, axis(ch.next()?)?);
    (ch.next().is_none() && i != j).then_some((i, j))
}

/// Δt/Δt_c of a fixed step when the scene gives none (`[numerics] dt_over_dt_c`), the paper's.
pub const DEFAULT_DT_OVER_DT_C: f64 = 0.3;

/// The solid fraction of a generated loose packing when the scene gives none.
pub const DEFAULT_SOLID_FRACTION: f64 = 0.3;

/// Steps between history rows when the scene gives none (`[numerics] output_every`).
pub const DEFAULT_OUTPUT_EVERY: u64 = 100;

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

fn is_default(o: &OutputKeys) -> bool {
    *o == OutputKeys::default()
}

/// The step budget of a stage that gives none.
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000;
