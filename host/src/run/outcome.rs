//! What a run returns: its history, its summary and its final packing, in memory
//! ([`Outcome`]), and how the summary is put together from the run's inputs and its end.

use dimdem_core::{dt_crit_paper_tilde, Measures, TimeStep};

use crate::error::Error;
use crate::output::{
    Dimensionless, FinalState, History, Inputs, Physical, PhysicalStage, StageReport, StepStats, Summary,
    TimeStepRecord,
};
use crate::packing::Packing;
use crate::resolve::Stage;
use crate::shim::Counts;
use crate::view::View;

use super::Job;

/// A finished run (or what a failed one computed up to its last good step).
#[derive(Debug, Clone)]
pub struct Outcome {
    /// every history row: the columns of `history.csv`
    pub history: History,
    /// what `summary.json` holds
    pub summary: Summary,
    /// the spheres at the end (dimensionless: lengths in L0, velocities in L0/T0) and the cell
    pub final_packing: Packing,
}

/// The inputs of `job` as its world resolved them: `count` spheres from R̃_min `r_min` to R̃_max
/// `r_max`. α̃ is the scene's (`[numerics]`), whatever the stage a resumed world is in.
pub(super) fn inputs(job: &Job, count: usize, [r_min, r_max]: [f64; 2]) -> Inputs {
    let r = &job.resolved;
    let p = &r.params;
    let alpha = p.damping.alpha(r_min);
    let dimensionless = Dimensionless {
        alpha,
        cell: job.cell,
        count,
        damp_rotations: p.damp_rotations,
        damping_ratio: job.scene.numerics.damping_ratio,
        dt: r.dt,
        dt_c: dt_crit_paper_tilde(r.r_min),
        dt_over_dt_c: r.dt_over_dt_c,
        friction: p.material.friction,
        local_damping: job.scene.numerics.local_damping,
        math: r.math.name(),
        poisson: p.material.poisson,
        precision: r.precision.name(),
        radius_max: r_max,
        radius_min: r.r_min,
        restitution: p.material.restitution,
        rolling_friction: p.material.rolling_friction,
        skin: p.skin,
        stability: p.policy.name(),
        stages: r.stages.clone(),
    };
    let physical = r.door.scales.map(|sc| Physical {
        alpha_per_s: sc.rate_si(alpha).0,
        cell_m: job.cell.map(|x| sc.length_si(x).0),
        density_kg_m3: sc.density().0,
        dt_c_s: sc.time_si(dt_crit_paper_tilde(r.r_min)).0,
        dt_s: sc.time_si(r.dt).0,
        l0_m: sc.l0().0,
        radius_max_m: sc.length_si(r_max).0,
        radius_min_m: sc.length_si(r.r_min).0,
        stages: r.stages.iter().map(|st| physical_stage(st, &sc)).collect(),
        t0_s: sc.t0().0,
        youngs_modulus_pa: sc.youngs_modulus().0,
    });
    Inputs { dimensionless, physical }
}

/// How stage `kind` ended after `steps` steps, at `m`.
pub(super) fn report(kind: &str, steps: u64, status: &str, m: &Measures, plane: Option<(usize, usize)>) -> StageReport {
    StageReport {
        shear: plane.map(|p| crate::output::ShearReport::of(m, p)),
        kind: kind.into(),
        steps,
        status: status.into(),
        p: m.p,
        q_over_p: m.q_over_p,
        ufr: m.ufr,
        eps_a: m.eps_a,
        eps_v: m.eps_v,
        solid_fraction: m.solid_fraction,
        held_stress_drift: None,
    }
}

/// The steps a run took to t̃ = `time` in `steps` steps under `time_step` (Δt/Δt_c `dt_over_dt_c`
/// when fixed), with the paper's Δt̃_c `dt_paper` and the extremes counted in `c`.
fn step_stats(time_step: TimeStep, dt_over_dt_c: f64, time: f64, steps: u64, dt_paper: f64, c: &Counts) -> StepStats {
    let time_step = match time_step {
        TimeStep::Adaptive { safety } => TimeStepRecord { dt_over_dt_c: None, kind: "adaptive", safety: Some(safety) },
        _ => TimeStepRecord { dt_over_dt_c: Some(dt_over_dt_c), kind: "fixed", safety: None },
    };
    StepStats {
        dt_max: c.dt_max,
        dt_mean: (steps > 0).then(|| time / steps as f64),
        dt_min: c.dt_min,
        dt_paper,
        steps_at_0_3_dt_c: (time / (0.3 * dt_paper)).ceil(),
        time_step,
    }
}

/// What a run's end gives the summary besides its inputs.
pub(super) struct End<'a> {
    pub inputs: Inputs,
    pub status: &'a Result<(), Error>,
    pub wall_s: f64,
    pub peak: Option<[f64; 2]>,
    pub shear_peak: Option<[f64; 2]>,
    pub kernel: String,
    pub capacity: [usize; 2],
    pub dt_paper: f64,
    pub stages: Vec<StageReport>,
    pub events: Counts,
}

/// The outcome of `job` ended at `w` with `history`.
pub(super) fn outcome(job: &Job, w: &dyn View, history: History, end: End<'_>) -> Outcome {
    let res = &job.resolved;
    let m = w.measure();
    let to_scene = 2.0 / res.door.length_factor();
    let diameters: Vec<f64> = (0..w.len()).filter_map(|i| w.particle(i)).map(|q| q.radius * to_scene).collect();
    let summary = Summary {
        scene: res.source.clone(),
        status: end.status.as_ref().map_or_else(|e| e.status(), |()| "ok").into(),
        error: end.status.as_ref().err().map(ToString::to_string),
        steps: w.steps(),
        wall_s: end.wall_s,
        dt_over_dt_c: res.dt_over_dt_c,
        dt: res.dt,
        dt_c: end.dt_paper,
        peak_q_over_p: end.peak.map(|p| p[0]),
        eps_a_at_peak: end.peak.map(|p| p[1]),
        peak_tau_over_sigma_n: end.shear_peak.map(|p| p[0]),
        gamma_at_peak: end.shear_peak.map(|p| p[1]),
        kernel: end.kernel,
        capacity: end.capacity,
        inputs: end.inputs,
        gradation: crate::packing::Characteristic::of(&diameters),
        step: step_stats(res.params.time_step, res.dt_over_dt_c, w.time(), w.steps(), end.dt_paper, &end.events),
        warnings: res.warnings.clone(),
        stages: end.stages,
        events: end.events,
        final_state: FinalState::of(
            &m,
            res.stages.last().filter(|st| crate::drive::shears_a_plane(st)).map(crate::drive::plane),
        ),
    };
    Outcome { history, summary, final_packing: crate::view::packing_of(w, 1.0, 1.0) }
}

/// A resolved stage in SI units: what its kind drives or holds, each under its scene key.
fn physical_stage(st: &Stage, sc: &dimdem_core::Scales) -> PhysicalStage {
    let mut p = PhysicalStage { kind: st.kind.name(), ..PhysicalStage::default() };
    for (key, s) in st.controlled_stresses() {
        let pa = sc.stress_si(s).0;
        match key {
            "stress" => p.stress_pa = Some(pa),
            "lateral_stress" => p.lateral_stress_pa = Some(pa),
            "mean_stress" => p.mean_stress_pa = Some(pa),
            "normal_stress" => p.normal_stress_pa = Some(pa),
            held => {
                p.held_stress_pa.insert(held.trim_start_matches("stress."), pa);
            }
        }
    }
    match st.controlled_rate() {
        Some(("shear_rate", r)) => p.shear_rate_per_s = Some(sc.rate_si(r).0),
        Some(("velocity_gradient", _)) => {
            p.velocity_gradient_per_s = Some(st.velocity_gradient.map(|row| row.map(|x| sc.rate_si(x).0)));
            p.duration_s = Some(sc.time_si(st.duration).0);
        }
        Some((_, r)) => p.strain_rate_per_s = Some(sc.rate_si(r).0),
        None => {}
    }
    match st.target_strain() {
        Some(("until_shear_strain", g)) => p.until_shear_strain = Some(g),
        Some((_, e)) => p.until_axial_strain = Some(e),
        None => {}
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn si_stages_name_what_their_kind_controls() {
        // glass beads (E = 70 GPa, T0 = 1.8898e-7 s) sheared simply, then deformed holding yy
        let base = include_str!("../../../scenes/glass_beads_si.toml").split("[[stage]]").next().unwrap();
        let text = base.to_string()
            + "[[stage]]\nkind = \"isotropic\"\nstress = 7e6\n"
            + "[[stage]]\nkind = \"simple_shear\"\nnormal_stress = 7e5\nshear_rate = 100.0\nuntil_shear_strain = 0.01\n"
            + "[[stage]]\nkind = \"deformation\"\nvelocity_gradient = [[0, 50.0, 0], [0, 0, 0], [0, 0, 0]]\n"
            + "duration = 1e-4\nstress = { yy = 7e5 }\n";
        let job = crate::run::prepare(Scene::parse(&text, "si.toml", std::path::PathBuf::from(".")).unwrap()).unwrap();
        let stages = inputs(&job, 1000, [0.5, 0.75]).physical.unwrap().stages;
        let json: Vec<serde_json::Value> = stages.iter().map(|s| serde_json::to_value(s).unwrap()).collect();
        let close = |v: &serde_json::Value, x: f64| (v.as_f64().unwrap() / x - 1.0).abs() < 1e-12;
        let (iso, shear, def) = (&json[0], &json[1], &json[2]);
        assert!(close(&iso["stress_pa"], 7e6) && iso.get("lateral_stress_pa").is_none(), "{iso}");
        assert!(close(&shear["normal_stress_pa"], 7e5), "{shear}");
        assert!(close(&shear["shear_rate_per_s"], 100.0) && close(&shear["until_shear_strain"], 0.01), "{shear}");
        for absent in ["lateral_stress_pa", "until_axial_strain", "strain_rate_per_s", "stress_pa"] {
            assert!(shear.get(absent).is_none(), "simple shear has no {absent}: {shear}");
        }
        assert!(close(&def["velocity_gradient_per_s"][0][1], 50.0) && close(&def["duration_s"], 1e-4), "{def}");
        assert!(close(&def["held_stress_pa"]["yy"], 7e5) && def["held_stress_pa"].get("xx").is_none(), "{def}");
    }
}
