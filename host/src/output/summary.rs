//! `summary.json`: inputs in physical and dimensionless form, status, cost and results.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

// Every struct below whose docs say so declares its fields in alphabetical order: that is the
// key order `summary.json` has had since its first version (its nested objects were maps).

/// The inputs of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Inputs {
    /// dimensionless inputs (always present)
    pub dimensionless: Dimensionless,
    /// physical inputs (SI scenes only)
    pub physical: Option<Physical>,
}

/// The inputs as the run uses them, dimensionless (fields in alphabetical order).
#[derive(Debug, Clone, Serialize)]
pub struct Dimensionless {
    /// α̃ of the first stage's mass damping, α = 2·ξ·ω_max (paper eq. 6), 1/T0
    pub alpha: f64,
    /// cell sides when the run started (L0)
    pub cell: [f64; 3],
    /// particles
    pub count: usize,
    /// the spins are damped too
    pub damp_rotations: bool,
    /// ξ of `[numerics]`
    pub damping_ratio: f64,
    /// Δt̃ (an adaptive step's first), T0
    pub dt: f64,
    /// the paper's Δt̃_c = 2·R̃_min (eqs. 7–10), T0
    pub dt_c: f64,
    /// Δt/Δt_c as given
    pub dt_over_dt_c: f64,
    /// μ
    pub friction: f64,
    /// Cundall's local damping α_l of `[numerics]` (each stage's in `stages`)
    pub local_damping: f64,
    /// the square-root backend
    pub math: &'static str,
    /// ν
    pub poisson: f64,
    /// the kernel's precision
    pub precision: &'static str,
    /// R̃_max (L0)
    pub radius_max: f64,
    /// e, the restitution of the contact dashpots (1: none)
    pub restitution: f64,
    /// R̃_min (L0)
    pub radius_min: f64,
    /// μ_r
    pub rolling_friction: f64,
    /// the Verlet skin (L0)
    pub skin: f64,
    /// the stability policy, `"paper"` or `"rigorous"`
    pub stability: &'static str,
    /// the stages as resolved
    pub stages: Vec<crate::resolve::Stage>,
}

/// The inputs of an SI scene in SI units (fields in alphabetical order).
#[derive(Debug, Clone, Serialize)]
pub struct Physical {
    /// α of the first stage, 1/s
    pub alpha_per_s: f64,
    /// cell sides when the run started, m
    pub cell_m: [f64; 3],
    /// ρ, kg/m³
    pub density_kg_m3: f64,
    /// the paper's Δt_c, s
    pub dt_c_s: f64,
    /// Δt, s
    pub dt_s: f64,
    /// L0, m
    pub l0_m: f64,
    /// R_max, m
    pub radius_max_m: f64,
    /// R_min, m
    pub radius_min_m: f64,
    /// the stages
    pub stages: Vec<PhysicalStage>,
    /// T0 = L0·√(ρ/E), s
    pub t0_s: f64,
    /// E, Pa
    pub youngs_modulus_pa: f64,
}

/// A stage of an SI scene in SI units (fields in alphabetical order): what its kind drives or
/// holds, named by the scene key with its unit (`lateral_stress_pa`, `shear_rate_per_s`, …);
/// a key the kind does not have is absent, not zero ([`crate::resolve::Stage`]'s
/// `controlled_stresses`, `controlled_rate`, `target_strain`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct PhysicalStage {
    /// a deformation stage's duration, s
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// the stress components a deformation stage holds (xx, yy, zz, yz, xz, xy), Pa
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub held_stress_pa: BTreeMap<&'static str, f64>,
    /// the stage kind
    pub kind: &'static str,
    /// a triaxial stage's lateral stress, Pa
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_stress_pa: Option<f64>,
    /// the mean stress of constant_p and true_triaxial, Pa
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_stress_pa: Option<f64>,
    /// a drained simple shear's normal stress, Pa
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_stress_pa: Option<f64>,
    /// a simple shear's γ̇, 1/s
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shear_rate_per_s: Option<f64>,
    /// the axial rate (isotropic: the servo's largest rate), 1/s
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strain_rate_per_s: Option<f64>,
    /// an isotropic stage's target, Pa
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stress_pa: Option<f64>,
    /// the target ε_a of an axial stage
    #[serde(skip_serializing_if = "Option::is_none")]
    pub until_axial_strain: Option<f64>,
    /// the target γ of a simple shear
    #[serde(skip_serializing_if = "Option::is_none")]
    pub until_shear_strain: Option<f64>,
    /// a deformation stage's velocity gradient L, 1/s
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_gradient_per_s: Option<[[f64; 3]; 3]>,
}

/// How the step was chosen and what it was (fields in alphabetical order).
#[derive(Debug, Clone, Serialize)]
pub struct StepStats {
    /// the largest Δt̃ taken (none before a step)
    pub dt_max: Option<f64>,
    /// t̃/steps (none before a step)
    pub dt_mean: Option<f64>,
    /// the smallest Δt̃ taken (none before a step)
    pub dt_min: Option<f64>,
    /// the paper's Δt̃_c
    pub dt_paper: f64,
    /// the steps 0.3·Δt̃_c would have taken to the same time
    pub steps_at_0_3_dt_c: f64,
    /// the step's rule
    pub time_step: TimeStepRecord,
}

/// The step's rule: `{"dt_over_dt_c": x, "kind": "fixed"}` or `{"kind": "adaptive", "safety":
/// s}` (fields in alphabetical order).
#[derive(Debug, Clone, Serialize)]
pub struct TimeStepRecord {
    /// Δt/Δt_c of a fixed step
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_over_dt_c: Option<f64>,
    /// `"fixed"` or `"adaptive"`
    pub kind: &'static str,
    /// the safety factor of an adaptive step
    #[serde(skip_serializing_if = "Option::is_none")]
    pub safety: Option<f64>,
}

/// Every measure of the final state (fields in alphabetical order; units as
/// [`dimdem_core::Measures`]).
#[derive(Debug, Clone, Serialize)]
#[allow(missing_docs)]
pub struct FinalState {
    pub boundary_work: f64,
    pub cell: [f64; 3],
    pub contacts: usize,
    pub damping_loss: f64,
    pub dt: f64,
    pub dt_crit_paper: f64,
    /// null when infinite (no contact)
    pub dt_crit_rigorous: Option<f64>,
    pub elastic: f64,
    pub eps_a: f64,
    pub eps_v: f64,
    pub friction_loss: f64,
    pub ke: f64,
    pub mindlin_loss: f64,
    pub p: f64,
    pub pairs: usize,
    pub q: f64,
    pub q_over_p: f64,
    pub rates: [f64; 3],
    pub rolling_loss: f64,
    /// the shear in the last stage's plane, when it is driven in one (absent otherwise)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shear: Option<ShearReport>,
    pub sliding: usize,
    pub solid_fraction: f64,
    pub step: u64,
    pub strain: [f64; 3],
    pub stress: [[f64; 3]; 3],
    pub t: f64,
    pub ufr: f64,
    pub z: f64,
    pub z_mech: f64,
}

impl FinalState {
    /// The final state `m`, with the shear of `plane` when the last stage is driven in one.
    pub fn of(m: &dimdem_core::Measures, plane: Option<(usize, usize)>) -> Self {
        Self { shear: plane.map(|p| ShearReport::of(m, p)), ..Self::from(m) }
    }
}

impl From<&dimdem_core::Measures> for FinalState {
    fn from(m: &dimdem_core::Measures) -> Self {
        Self {
            boundary_work: m.boundary_work,
            cell: m.cell,
            contacts: m.contacts,
            damping_loss: m.damping_loss,
            dt: m.dt,
            dt_crit_paper: m.dt_crit_paper,
            dt_crit_rigorous: m.dt_crit_rigorous.is_finite().then_some(m.dt_crit_rigorous),
            elastic: m.elastic,
            eps_a: m.eps_a,
            eps_v: m.eps_v,
            friction_loss: m.friction_loss,
            ke: m.kinetic,
            mindlin_loss: m.mindlin_loss,
            p: m.p,
            pairs: m.pairs,
            q: m.q,
            q_over_p: m.q_over_p,
            rates: m.rates,
            rolling_loss: m.rolling_loss,
            shear: None,
            sliding: m.sliding,
            solid_fraction: m.solid_fraction,
            step: m.step,
            strain: m.strain,
            stress: m.stress,
            t: m.time,
            ufr: m.ufr,
            z: m.z,
            z_mech: m.z_mech,
        }
    }
}

/// The shear of a stage driven in a plane (simple shear; a deformation with an off-diagonal
/// velocity gradient): the plane and γ, τ, τ/σ_n there (fields in alphabetical order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShearReport {
    /// γ = F_ij since the stage's start
    pub gamma: f64,
    /// the plane "ij", v_i = γ̇·x_j ("xy", "xz", …)
    pub plane: String,
    /// τ = −σ_ij (positive when it resists the shearing)
    pub tau: f64,
    /// τ/σ_jj
    pub tau_over_sigma_n: f64,
}

impl ShearReport {
    /// The shear of plane (i, j) in state `m`.
    pub fn of(m: &dimdem_core::Measures, plane: (usize, usize)) -> Self {
        let [gamma, tau, tau_over_sigma_n] = crate::output::shear_of(m, plane);
        let axis = |k: usize| ["x", "y", "z"][k];
        Self { gamma, plane: format!("{}{}", axis(plane.0), axis(plane.1)), tau, tau_over_sigma_n }
    }
}

/// How one stage went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageReport {
    /// stage kind
    pub kind: String,
    /// steps taken in the stage
    pub steps: u64,
    /// `"ok"` or how the stage failed, in one word
    pub status: String,
    /// p̃ at the end
    pub p: f64,
    /// q/p at the end
    pub q_over_p: f64,
    /// UFR at the end
    pub ufr: f64,
    /// ε_a at the end (from the stage start)
    pub eps_a: f64,
    /// ε_v at the end (from the stage start)
    pub eps_v: f64,
    /// the shear at the end, of a stage driven in a plane (absent otherwise)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear: Option<ShearReport>,
    /// solid fraction at the end
    pub solid_fraction: f64,
    /// the largest departure |σ − σ_t|/|σ_t| of a stress the stage holds from its target,
    /// once reached ([`crate::held`]; absent for a stage that holds none)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_stress_drift: Option<f64>,
}

/// The whole summary.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// scene file
    pub scene: String,
    /// `"ok"`, or how the run failed in one word ([`crate::error::Error::status`])
    pub status: String,
    /// the failure's message (absent when the status is "ok")
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// steps taken in all
    pub steps: u64,
    /// wall-clock seconds of the stepping (including a resumed run's earlier part)
    pub wall_s: f64,
    /// Δt/Δt_c (paper)
    pub dt_over_dt_c: f64,
    /// Δt̃
    pub dt: f64,
    /// the paper's Δt̃_c
    pub dt_c: f64,
    /// the q/p of largest magnitude in the shear stages, with its sign (null without one)
    pub peak_q_over_p: Option<f64>,
    /// ε_a at that peak
    pub eps_a_at_peak: Option<f64>,
    /// the τ/σ_n of largest magnitude in the simple shear stages, with its sign (null without
    /// one)
    pub peak_tau_over_sigma_n: Option<f64>,
    /// γ at that peak
    pub gamma_at_peak: Option<f64>,
    /// precision and math backend
    pub kernel: String,
    /// particle capacity and pair capacity used
    pub capacity: [usize; 2],
    /// inputs
    pub inputs: Inputs,
    /// D10, D30, D50, D60, Cu and Cc of the spheres by mass, sizes in the scene's length units
    /// (null without spheres)
    pub gradation: Option<crate::packing::Characteristic>,
    /// the steps taken: how Δt̃ was chosen, its smallest, mean and largest value, the paper's
    /// Δt̃_c and the steps 0.3·Δt̃_c would have taken to the same time
    pub step: StepStats,
    /// what the scene asks for that is probably not meant ([`crate::resolve::warnings`])
    pub warnings: Vec<String>,
    /// stage by stage
    pub stages: Vec<StageReport>,
    /// kernel events seen
    pub events: crate::shim::Counts,
    /// final state (every measure)
    #[serde(rename = "final")]
    pub final_state: FinalState,
}
