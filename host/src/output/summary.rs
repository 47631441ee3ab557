//! `summary.json`: inputs in physical and dimensionless form, status, cost and results.

use serde::{Deserialize, Serialize};

/// The inputs of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Inputs {
    /// dimensionless inputs (always present)
    pub dimensionless: serde_json::Value,
    /// physical inputs (SI scenes only)
    pub physical: Option<serde_json::Value>,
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
    /// solid fraction at the end
    pub solid_fraction: f64,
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
    pub step: serde_json::Value,
    /// what the scene asks for that is probably not meant ([`crate::resolve::warnings`])
    pub warnings: Vec<String>,
    /// stage by stage
    pub stages: Vec<StageReport>,
    /// kernel events seen
    pub events: serde_json::Value,
    /// final state (every measure)
    #[serde(rename = "final")]
    pub final_state: serde_json::Value,
}
