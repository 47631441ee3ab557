//! `dimdem sweep`: the knobs that trade accuracy for speed, each run against the most accurate
//! one, in parallel over the cores; `sweep.csv`, `speed_accuracy.svg` and `stability_map.svg`.
//!
//! Knobs: the strain rate (×2, ×4, ×8: what density scaling by 4, 16, 64, size scaling by 2, 4, 8
//! or stiffness scaling by 4, 16, 64 with its raised stress buy), Δt/Δt_c from 0.05 up to and past
//! 1 (past 1 only the rigorous policy accepts it), precision f32, the micromath backend. Error is
//! measured against the reference run (the scene's rate, Δt/Δt_c = 0.05, f64): the largest
//! |Δ(q/p)| over ε_a of the last shear stage, and the errors in peak q/p and final ε_v. Failed runs
//! stay in the CSV and on the charts as failures.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Mutex;

use plotters::prelude::*;

use crate::error::InputError;
use crate::output::{shear_curve, ShearCurve};
use crate::run::{execute, prepare, RunOptions, STOP};
use crate::scale::{curve_difference, scale_scene, Technique};
use crate::scene::{Math, Precision, Scene, Stability, StageKind, StepKind, DEFAULT_MAX_STEPS};

/// One run of the sweep.
#[derive(Debug, Clone)]
pub struct Case {
    /// knob name
    pub knob: &'static str,
    /// knob value
    pub value: f64,
    /// the scene to run, or why it could not be made
    pub scene: Result<Scene, InputError>,
    /// which chart it belongs to
    pub map: bool,
}

/// What one run gave.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// the case
    pub knob: &'static str,
    /// knob value
    pub value: f64,
    /// stability-map run
    pub map: bool,
    /// wall seconds
    pub wall_s: f64,
    /// steps
    pub steps: u64,
    /// max |Δ(q/p)|, |Δ peak q/p|, |Δ ε_v(end)| against the reference
    pub errors: [f64; 3],
    /// largest UFR in the shear stage
    pub max_ufr: f64,
    /// "ok", or how the run failed in one word ([`crate::error::Error::status`]), or
    /// "not run" (interrupted before it started)
    pub status: &'static str,
    /// the failure's message (empty when "ok")
    pub message: String,
    /// Δt/Δt_c
    pub dt_over_dt_c: f64,
    /// σ̃0 of the first stage
    pub sigma: f64,
    /// the rigorous Δt̃_crit/Δt̃_c of the run's last state
    pub rigorous_over_paper: f64,
    /// the run's shear curve
    pub curve: Vec<(f64, f64, f64)>,
}

/// How the step of a case is chosen: a fixed fraction of the paper's Δt_c under a policy, or
/// adaptive at a safety.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    Fixed(f64, Stability),
    Adaptive(f64),
}

/// The scene with other numerics. Step budgets follow the step: a budget is a simulated time,
/// `max_steps` at the scene's Δt/Δt_c, so a smaller step gets more steps (an adaptive one is
/// budgeted as a fixed step of a quarter of the paper's, the smallest it is likely to take).
fn with_numerics(s: &Scene, step: Step, precision: Precision, math: Math, rates: f64) -> Result<Scene, InputError> {
    let dt = match step {
        Step::Fixed(dt, _) => dt,
        Step::Adaptive(_) => 0.25,
    };
    let f = s.numerics.dt_over_dt_c / dt;
    let how = format!("{step:?}, precision = {}, math = {}, rates x {rates}", precision.name(), math.name());
    s.derive(&how, |k| {
        for st in &mut k.stages {
            if f > 1.0 {
                let m = st.max_steps().map_or(DEFAULT_MAX_STEPS, |m| m as u64);
                *st.max_steps_mut() = Some(((m as f64) * f).ceil() as i64);
            }
            if rates != 1.0 {
                st.map_rates(|r| r * rates);
            }
        }
        let n = &mut k.numerics;
        match step {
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
        n.precision = Some(precision);
        n.math = Some(math);
    })
}

/// The cases of a sweep of `base`; the first is the reference. A case the scene's checks refuse
/// (a rate beyond the kernel's limit at its step) is kept, as refused.
pub fn cases(base: &Scene) -> Vec<Case> {
    let (p, r) = (Stability::Paper, Stability::Rigorous);
    let (f64_, libm) = (Precision::F64, Math::Libm);
    let mut v = Vec::new();
    let mut push = |knob, value, scene, map| v.push(Case { knob, value, scene, map });
    push("reference", 0.05, with_numerics(base, Step::Fixed(0.05, p), f64_, libm, 1.0), false);
    let dt0 = base.numerics.dt_over_dt_c;
    let fixed = Step::Fixed(dt0, p);
    for f in [2.0, 4.0, 8.0] {
        push("strain_rate", f, with_numerics(base, fixed, f64_, libm, f), false);
    }
    for dt in [0.1, 0.2, 0.3, 0.5, 0.8, 1.0] {
        push("dt_over_dt_c", dt, with_numerics(base, Step::Fixed(dt, p), f64_, libm, 1.0), false);
    }
    for dt in [1.2, 1.5, 2.0] {
        push("rigorous_policy", dt, with_numerics(base, Step::Fixed(dt, r), f64_, libm, 1.0), false);
    }
    for safety in [0.5, 0.8] {
        push("adaptive", safety, with_numerics(base, Step::Adaptive(safety), f64_, libm, 1.0), false);
    }
    push("precision_f32", dt0, with_numerics(base, fixed, Precision::F32, libm, 1.0), false);
    push("math_micromath", dt0, with_numerics(base, fixed, Precision::F32, Math::Micromath, 1.0), false);
    // the stability map: stiffness scaling raises σ̃; isotropic stage only, rigorous policy;
    // the servo's largest rate is a numerical knob, not a physical rate: the scene's (in
    // dimensionless terms: stiffness scaling by s multiplied it by √s). Every case gets the
    // same simulated time, MAP_TIME T0 at Δt/Δt_c = 1: a small step is never failed for
    // running out of steps.
    for s in [1.0, 10.0, 100.0, 300.0] {
        let map = scale_scene(base, Technique::Stiffness(s)).and_then(|sc| {
            sc.derive("isotropic stages only", |k| {
                k.stages.retain(|st| st.kind() == StageKind::Isotropic);
                for st in &mut k.stages {
                    st.map_rates(|r| r / s.sqrt());
                }
            })
        });
        let Ok(sc) = map else { continue };
        let budget = |sc: &Scene, dt: f64| {
            sc.derive("the map's budget", |k| {
                for st in &mut k.stages {
                    let m = st.max_steps().unwrap_or(i64::MAX).min((MAP_TIME / dt).ceil() as i64);
                    *st.max_steps_mut() = Some(m);
                }
            })
        };
        for dt in [0.25, 0.5, 1.0, 1.5, 2.0] {
            let case = budget(&sc, dt).and_then(|b| with_numerics(&b, Step::Fixed(dt, r), f64_, libm, 1.0));
            push("stability_map", s, case, true);
        }
        // the adaptive step on the map, drawn at the mean Δt/Δt_c it took
        let case = budget(&sc, 0.25).and_then(|b| with_numerics(&b, Step::Adaptive(0.8), f64_, libm, 1.0));
        push("stability_map_adaptive", s, case, true);
    }
    v
}

/// The simulated time (T0 at Δt/Δt_c = 1) every case of the stability map may take.
pub const MAP_TIME: f64 = 20_000.0;

/// The output directory of one case. The map's cases share a knob value (the stiffness
/// scale) and differ in the step: each needs its own directory, or runs in parallel would read
/// each other's history.
fn case_dir(c: &Case, out: &Path) -> PathBuf {
    if c.map {
        let dt = c.scene.as_ref().map_or(f64::NAN, |s| s.numerics.dt_over_dt_c);
        out.join(format!("{}-{}-dt{}", c.knob, c.value, dt))
    } else {
        out.join(format!("{}-{}", c.knob, c.value))
    }
}

fn run_case(c: &Case, out: &Path) -> Outcome {
    let dir = case_dir(c, out);
    let opts = RunOptions::quiet(dir.clone());
    let job = c.scene.clone().and_then(prepare);
    // σ̃0 of the first stage, as the run uses it
    let sigma = job.as_ref().ok().and_then(|j| j.resolved.stages.first()).map_or(0.0, |st| {
        if st.kind == StageKind::Triaxial {
            st.lateral_stress
        } else {
            st.stress
        }
    });
    let (status, message, summary) = match job.map_err(Into::into).and_then(|j| execute(j, &opts)) {
        Ok(s) => ("ok", String::new(), Some(Box::new(s))),
        Err(f) => (f.error.status(), f.error.to_string(), f.summary),
    };
    let (wall, steps) = summary.as_ref().map_or((0.0, 0), |s| (s.wall_s, s.steps));
    let hist = std::fs::read_to_string(dir.join("history.csv")).unwrap_or_default();
    let o = outcome(c, status, message, wall, steps, &hist);
    // an adaptive step is placed at the mean Δt/Δt_c it took
    let adaptive = c.scene.as_ref().is_ok_and(|s| s.numerics.time_step.is_adaptive());
    let mean = summary.as_ref().and_then(|s| Some(s.step["dt_mean"].as_f64()? / s.step["dt_paper"].as_f64()?));
    match mean.filter(|_| adaptive) {
        Some(dt) => {
            Outcome { sigma, dt_over_dt_c: dt, rigorous_over_paper: o.rigorous_over_paper * dt / o.dt_over_dt_c, ..o }
        }
        None => Outcome { sigma, ..o },
    }
}

/// The row of one case from how its run ended and its history text.
fn outcome(c: &Case, status: &'static str, message: String, wall: f64, steps: u64, hist: &str) -> Outcome {
    let stage = c.scene.as_ref().map_or(0, Scene::judged_stage);
    let ShearCurve { points: curve, max_ufr, last_dt_over_dt_crit: worst } = shear_curve(hist, stage);
    let dt = c.scene.as_ref().map_or(f64::NAN, |s| s.numerics.dt_over_dt_c);
    Outcome {
        knob: c.knob,
        value: c.value,
        map: c.map,
        wall_s: wall,
        steps,
        errors: [f64::NAN; 3],
        max_ufr,
        status,
        message,
        dt_over_dt_c: dt,
        sigma: 0.0,
        rigorous_over_paper: if worst > 0.0 { dt / worst } else { f64::INFINITY },
        curve,
    }
}

/// A sweep measures the q/p–ε_a curve of a shear stage against the reference's: a scene
/// without one has nothing to measure (every knob would score the isotropic stage's noise).
pub fn check(base: &Scene) -> Result<(), InputError> {
    if base.keys.stages.iter().any(|s| s.kind().is_shear()) {
        return Ok(());
    }
    let kinds: Vec<&str> = base.keys.stages.iter().map(|s| s.kind().name()).collect();
    Err(InputError::at(
        &base.source,
        None,
        None,
        format!(
            "`sweep` measures the q/p-eps_a curve of a shear stage (triaxial, constant_volume, oedometric); this scene has none (its stages: {})",
            kinds.join(", ")
        ),
    ))
}

/// Runs every case on `threads` workers and writes the CSV and the charts into `out`, which
/// the caller has made (the command line refuses one it cannot make as bad input).
pub fn sweep(base: &Scene, out: &Path, threads: usize) -> Result<Vec<Outcome>, String> {
    let all = cases(base);
    // popped from the end: the reference (the longest run) first
    let queue = Mutex::new((0..all.len()).rev().collect::<Vec<_>>());
    let results = Mutex::new(vec![None; all.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                // after a Ctrl-C no case is started (the running ones stop after their step)
                while let Some(k) =
                    queue.lock().ok().filter(|_| !STOP.load(Ordering::Relaxed)).and_then(|mut q| q.pop())
                {
                    let o = run_case(&all[k], out);
                    eprintln!("sweep: {} = {} -> {} ({:.1} s)", o.knob, o.value, o.status, o.wall_s);
                    if let Ok(mut r) = results.lock() {
                        r[k] = Some(o);
                    }
                }
            });
        }
    });
    // cases never started are kept as such, not dropped
    let mut res: Vec<Outcome> = results
        .into_inner()
        .map_err(|e| e.to_string())?
        .into_iter()
        .zip(&all)
        .map(|(r, c)| {
            r.unwrap_or_else(|| outcome(c, "not run", "interrupted (Ctrl-C) before it started".into(), 0.0, 0, ""))
        })
        .collect();
    let reference = res.first().filter(|r| r.status == "ok").map(|r| r.curve.clone());
    for r in res.iter_mut().filter(|r| !r.map) {
        if let (Some(refc), true) = (&reference, r.status == "ok") {
            let c = curve_difference(refc, &r.curve);
            r.errors = [c.max_dq, c.d_peak, c.d_eps_v_end];
        }
    }
    write_csv(&out.join("sweep.csv"), &res)?;
    speed_accuracy(&out.join("speed_accuracy.svg"), &res)?;
    stability_map(&out.join("stability_map.svg"), &res)?;
    Ok(res)
}

fn write_csv(path: &PathBuf, res: &[Outcome]) -> Result<(), String> {
    let mut s = String::from("knob,value,wall_s,steps,max_dq_over_p,d_peak_q_over_p,d_eps_v_end,max_ufr,dt_over_dt_c,sigma,rigorous_dt_crit_over_dt_c_end,status,error\n");
    for r in res {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
            r.knob,
            r.value,
            r.wall_s,
            r.steps,
            r.errors[0],
            r.errors[1],
            r.errors[2],
            r.max_ufr,
            r.dt_over_dt_c,
            r.sigma,
            r.rigorous_over_paper,
            r.status,
            r.message.replace('"', "'")
        ));
    }
    std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
}

fn speed_accuracy(path: &Path, res: &[Outcome]) -> Result<(), String> {
    let pts: Vec<&Outcome> = res.iter().filter(|r| !r.map && r.knob != "reference").collect();
    let ok: Vec<&&Outcome> = pts.iter().filter(|r| r.status == "ok" && r.errors[0].is_finite()).collect();
    let e = |r: &Outcome| r.errors[0].max(1e-6);
    let (mut x0, mut x1) = (f64::INFINITY, 0.0f64);
    let (mut y0, mut y1) = (f64::INFINITY, 0.0f64);
    for r in &ok {
        x0 = x0.min(e(r));
        x1 = x1.max(e(r));
        y0 = y0.min(r.wall_s.max(1e-3));
        y1 = y1.max(r.wall_s.max(1e-3));
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (1e-4, 1.0, 0.1, 10.0);
    }
    let root = SVGBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut ch = ChartBuilder::on(&root)
        .caption("speed against accuracy (failed runs on the right edge)", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 / 2.0..x1 * 4.0).log_scale(), (y0 / 2.0..y1 * 2.0).log_scale())
        .map_err(|e| e.to_string())?;
    ch.configure_mesh()
        .x_desc("max |d(q/p)| against the reference")
        .y_desc("wall time (s)")
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.2}"))
        .draw()
        .map_err(|e| e.to_string())?;
    let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    let knobs = ["strain_rate", "dt_over_dt_c", "rigorous_policy", "adaptive", "precision_f32", "math_micromath"];
    for (k, knob) in knobs.iter().enumerate() {
        let c = colors[k % colors.len()];
        let good: Vec<(f64, f64)> = ok.iter().filter(|r| r.knob == *knob).map(|r| (e(r), r.wall_s.max(1e-3))).collect();
        ch.draw_series(good.iter().map(|&p| Circle::new(p, 5, c.filled())))
            .map_err(|e| e.to_string())?
            .label(*knob)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        let bad: Vec<(f64, f64)> =
            pts.iter().filter(|r| r.knob == *knob && r.status != "ok").map(|r| (x1 * 3.0, r.wall_s.max(y0))).collect();
        ch.draw_series(bad.iter().map(|&p| Cross::new(p, 6, c.stroke_width(2)))).map_err(|e| e.to_string())?;
    }
    // Pareto front: no other run both faster and more accurate
    let mut front: Vec<(f64, f64)> = ok
        .iter()
        .filter(|a| !ok.iter().any(|b| (e(b) < e(a) && b.wall_s <= a.wall_s) || (e(b) <= e(a) && b.wall_s < a.wall_s)))
        .map(|r| (e(r), r.wall_s.max(1e-3)))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    ch.draw_series(LineSeries::new(front, BLACK.stroke_width(1)))
        .map_err(|e| e.to_string())?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

fn stability_map(path: &Path, res: &[Outcome]) -> Result<(), String> {
    // (a case refused before it ran has no dimensionless σ0: it is listed in the CSV only)
    let map: Vec<&Outcome> = res.iter().filter(|r| r.map && r.sigma > 0.0).collect();
    let (mut s0, mut s1) = (f64::INFINITY, 0.0f64);
    for r in &map {
        s0 = s0.min(r.sigma);
        s1 = s1.max(r.sigma);
    }
    if !s0.is_finite() || s0 <= 0.0 {
        (s0, s1) = (1e-4, 1e-1);
    }
    let root = SVGBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut ch = ChartBuilder::on(&root)
        .caption("stability map: o accepted, x refused by the kernel", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((s0 / 2.0..s1 * 2.0).log_scale(), 0.0..3.0)
        .map_err(|e| e.to_string())?;
    ch.configure_mesh()
        .x_desc("sigma0/E (stiffness scaling raises it)")
        .y_desc("dt/dt_c (paper)")
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .draw()
        .map_err(|e| e.to_string())?;
    let (adaptive, map): (Vec<&Outcome>, Vec<&Outcome>) =
        map.into_iter().partition(|r| r.knob == "stability_map_adaptive");
    ch.draw_series(
        adaptive
            .iter()
            .filter(|r| r.status == "ok")
            .map(|r| TriangleMarker::new((r.sigma, r.dt_over_dt_c), 8, GREEN.filled())),
    )
    .map_err(|e| e.to_string())?
    .label("adaptive step, safety 0.8: its mean dt")
    .legend(|(x, y)| TriangleMarker::new((x + 10, y), 8, GREEN.filled()));
    ch.draw_series(
        map.iter().filter(|r| r.status == "ok").map(|r| Circle::new((r.sigma, r.dt_over_dt_c), 6, BLUE.filled())),
    )
    .map_err(|e| e.to_string())?
    .label("accepted")
    .legend(|(x, y)| Circle::new((x + 10, y), 6, BLUE.filled()));
    let other = |r: &&&Outcome| r.status != "ok" && r.status != "unstable";
    ch.draw_series(
        map.iter().filter(other).map(|r| TriangleMarker::new((r.sigma, r.dt_over_dt_c), 7, MAGENTA.filled())),
    )
    .map_err(|e| e.to_string())?
    .label("failed otherwise (servo, step budget)")
    .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, MAGENTA.filled()));
    ch.draw_series(
        map.iter()
            .filter(|r| r.status == "unstable")
            .map(|r| Cross::new((r.sigma, r.dt_over_dt_c), 7, RED.stroke_width(2))),
    )
    .map_err(|e| e.to_string())?
    .label("refused (instability)")
    .legend(|(x, y)| Cross::new((x + 10, y), 7, RED.stroke_width(2)));
    ch.draw_series(LineSeries::new(vec![(s0 / 2.0, 1.0), (s1 * 2.0, 1.0)], BLACK.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("paper's bound dt = 2 R_min sqrt(rho/E)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    // the rigorous bound of the packing at each stress level: the last state of the accepted run
    // with the smallest step
    let mut levels: Vec<f64> = map.iter().map(|r| r.sigma).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let rig: Vec<(f64, f64)> = levels
        .iter()
        .filter_map(|&s| {
            map.iter()
                .filter(|r| r.sigma == s && r.status == "ok" && r.rigorous_over_paper.is_finite())
                .min_by(|a, b| a.dt_over_dt_c.total_cmp(&b.dt_over_dt_c))
                .map(|r| (s, r.rigorous_over_paper.min(3.0)))
        })
        .collect();
    ch.draw_series(LineSeries::new(rig, GREEN.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("kernel's rigorous bound at the end of the stage")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN.stroke_width(2)));
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_writes_to_its_own_directory() {
        // runs go in parallel: two cases sharing a directory would read each other's history
        let base = Scene::default_scene();
        let all = cases(&base);
        let dirs: std::collections::BTreeSet<PathBuf> = all.iter().map(|c| case_dir(c, Path::new("out"))).collect();
        assert_eq!(dirs.len(), all.len());
    }
}
