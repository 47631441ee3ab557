//! [`Setting`]: the numerical choices of a shear run that a sweep varies (the step, the
//! precision and backend, the strain rate, the damping of the shear stages, the sample size),
//! and how they are written into a scene ([`Setting::apply`]).

use crate::error::InputError;
use crate::scene::{Math, Precision, Scene, Stability, StepKind, DEFAULT_MAX_STEPS};
use dimdem_core::{StabilityPolicy, TimeStep};

/// How the step of a run is chosen: a fixed fraction of the paper's Δt_c under a policy, or
/// adaptive at a safety.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Δt = f·Δt_c, checked against the policy
    Fixed(f64, Stability),
    /// Δt = safety·Δt_crit of the current contacts
    Adaptive(f64),
}

impl Step {
    /// The step as a fraction of the paper's Δt_c it is budgeted as (an adaptive step as a
    /// quarter of the paper's, the smallest it is likely to take).
    pub fn budgeted_as(self) -> f64 {
        match self {
            Self::Fixed(dt, _) => dt,
            Self::Adaptive(_) => 0.25,
        }
    }
}

/// The numerical choices of the shear stages of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// the step
    pub step: Step,
    /// the kernel's precision
    pub precision: Precision,
    /// the square-root backend
    pub math: Math,
    /// every rate of the shear stages times this (what density scaling by f², size scaling by
    /// f or stiffness scaling by f² with its raised stress buy, in the dimensionless scale)
    pub rates: f64,
    /// ξ of every shear stage (`None`: as the scene gives it, stage by stage)
    pub damping_ratio: Option<f64>,
    /// the damping acts on the spins too
    pub damp_rotations: bool,
    /// Cundall's local damping α_l of every shear stage (`None`: as the scene gives it)
    pub local_damping: Option<f64>,
    /// the ramp strain of every strain-controlled shear stage (`None`: as the scene gives it;
    /// 0: none)
    pub ramp_strain: Option<f64>,
    /// the restitution e of the contact dashpots in the shear (`[material] restitution`;
    /// `None`: the scene's; 1: no dashpots)
    pub restitution: Option<f64>,
    /// the number of spheres times this (the packings are prepared for it)
    pub sample: f64,
}

impl Setting {
    /// The scene's own choices.
    pub fn of_scene(s: &Scene) -> Self {
        let n = &s.numerics;
        let step = match n.time_step {
            TimeStep::Adaptive { safety } => Step::Adaptive(safety),
            _ => Step::Fixed(
                n.dt_over_dt_c,
                if n.stability == StabilityPolicy::Rigorous { Stability::Rigorous } else { Stability::Paper },
            ),
        };
        Self {
            step,
            precision: n.precision,
            math: n.math,
            rates: 1.0,
            damping_ratio: None,
            damp_rotations: n.damp_rotations,
            local_damping: None,
            ramp_strain: None,
            restitution: None,
            sample: 1.0,
        }
    }

    /// The quasi-static reference at `rates` of the scene's (1/8, and 1/4 for its check): no
    /// damping (mass, local or dashpots), Δt = 0.1·Δt_c, f64; the scene's ramps, if any.
    pub fn reference(s: &Scene, rates: f64) -> Self {
        Self {
            step: Step::Fixed(0.1, Stability::Paper),
            precision: Precision::F64,
            math: Math::Libm,
            rates,
            damping_ratio: Some(0.0),
            local_damping: Some(0.0),
            restitution: Some(1.0),
            ..Self::of_scene(s)
        }
    }

    /// `shear` (a scene of shear stages) with these choices. A stage's budget is a simulated
    /// time: `max_steps` of the scene's step and rate, so a smaller step or a slower rate gets
    /// proportionally more steps. `scene_dt` is the scene's Δt/Δt_c.
    pub fn apply(&self, shear: &Scene, scene_dt: f64) -> Result<Scene, InputError> {
        let f = (scene_dt / self.step.budgeted_as()) / self.rates.min(1.0);
        let how = self.describe();
        shear.derive(&how, |k| {
            for st in &mut k.stages {
                if f > 1.0 {
                    let m = st.max_steps().map_or(DEFAULT_MAX_STEPS, |m| m as u64);
                    *st.max_steps_mut() = Some(((m as f64) * f).ceil() as i64);
                }
                if self.rates != 1.0 {
                    st.map_rates(|r| r * self.rates);
                }
                if self.damping_ratio.is_some() {
                    *st.damping_ratio_mut() = None;
                }
                if self.local_damping.is_some() {
                    *st.local_damping_mut() = None;
                }
                if let (Some(r), Some(slot)) = (self.ramp_strain, st.ramp_strain_mut()) {
                    *slot = (r > 0.0).then_some(r);
                }
            }
            let n = &mut k.numerics;
            if let Some(xi) = self.damping_ratio {
                n.damping_ratio = Some(xi);
            }
            if let Some(a) = self.local_damping {
                n.local_damping = Some(a);
            }
            n.damp_rotations = Some(self.damp_rotations);
            // (the shear scene starts from the prepared packing: its material is the shear's)
            if let Some(e) = self.restitution {
                k.material.restitution = Some(e);
            }
            match self.step {
                Step::Fixed(dt, policy) => {
                    n.time_step = None;
                    n.safety = None;
                    n.dt_over_dt_c = Some(dt);
                    n.stability = Some(policy);
                }
                Step::Adaptive(safety) => {
                    n.time_step = Some(StepKind::Adaptive);
                    n.safety = Some(safety);
                    n.dt_over_dt_c = None;
                    n.stability = None;
                }
            }
            n.precision = Some(self.precision);
            n.math = Some(self.math);
        })
    }

    /// One line: every choice.
    pub fn describe(&self) -> String {
        let step = match self.step {
            Step::Fixed(dt, Stability::Paper) => format!("dt = {dt} dt_c"),
            Step::Fixed(dt, Stability::Rigorous) => format!("dt = {dt} dt_c (rigorous policy)"),
            Step::Adaptive(s) => format!("adaptive step, safety {s}"),
        };
        let xi = self.damping_ratio.map_or("the scene's damping".to_string(), |x| format!("xi = {x}"));
        let local = self.local_damping.map_or(String::new(), |a| format!(", local damping {a}"));
        let dashpots = match self.restitution {
            Some(e) if e < 1.0 => format!(", restitution {e}"),
            _ => String::new(),
        };
        let ramp = match self.ramp_strain {
            Some(r) if r > 0.0 => format!(", ramp over {r}"),
            _ => String::new(),
        };
        format!(
            "{step}, {}, {}, rates x {}, {xi}{}{local}{dashpots}{ramp}, sample x {}",
            self.precision.name(),
            self.math.name(),
            self.rates,
            if self.damp_rotations { " (spins too)" } else { "" },
            self.sample
        )
    }
}
