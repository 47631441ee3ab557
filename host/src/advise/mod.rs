//! `dimdem advise`: the cheapest numerics whose errors against the quasi-static reference, at
//! two standard errors, all stay within a tolerance, verified on the replicas before they are
//! recommended.
//!
//! 1. The sweep ([`crate::sweep`]) measures every knob alone on K prepared packings (or a
//!    finished sweep is read back, `--from DIR`).
//! 2. Combinations of knobs are predicted from the single-knob errors ([`model`]): the step,
//!    the precision and the damping of the spins add their errors; the strain rate and the
//!    damping ratio of the shear stages interact, because the mass-damping force against the
//!    contact forces scales with α·v ∝ ξ·ε̇̃: e(f, ξ) = E_ξ(ξ·f) + E_f(f) − E_ξ(ξ_s·f), E_ξ the
//!    error against ξ at the scene's rate, E_f against the rate at the scene's ξ_s.
//! 3. The cheapest predicted combinations (at most [`MAX_VERIFIED`]) are run on the replicas,
//!    cheapest first, and the first whose measured errors meet the tolerance is the advice; a
//!    single-knob setting is its sweep runs. When none meets it, the closest measured one is
//!    shown, and said to miss.
//! 4. Only a step that cannot be refused on another packing of the scene is advised: the
//!    adaptive step, or a fixed one whose replicas all kept Δt̃ ≤ 0.8·Δt̃_crit
//!    ([`dimdem_core::ADAPTIVE_SAFETY`], [`model::safe_step`]).
//!
//! The sample size is not a knob of the advice: it changes what is modelled, not how (the
//! sweep reports what N/2 and 2N cost and scatter).

mod model;
pub mod sizes;
mod write;

use std::path::Path;

use serde_json::json;

use crate::error::{Error, InputError};
use crate::scene::Scene;
use crate::sweep::ensemble::Stat;
use crate::sweep::{self, errors_against, Options, Outcome, RunResult, Setting};

pub use model::{candidates, Candidate};

/// How many predicted combinations are run to verify them, at most.
pub const MAX_VERIFIED: usize = 3;

/// The measured errors of a setting and what it costs.
#[derive(Debug, Clone)]
pub struct Measured {
    /// the setting
    pub setting: Setting,
    /// q/p at the small strains, q/p over the window, ε_v at the end (config − reference)
    pub errors: [Stat; 3],
    /// mean wall seconds of one replica's shear
    pub wall_s: f64,
    /// replicas that failed
    pub failed: usize,
    /// where it was measured: the sweep's knob, or "verification"
    pub by: String,
    /// the largest Δt̃/Δt̃_crit (rigorous bound) any replica took (NaN when unknown)
    pub worst_dt_over_dt_crit: f64,
}

impl Measured {
    /// The largest |error| + 2·SE of the three (∞ when one is unknown or a replica failed).
    pub fn worst(&self) -> f64 {
        if self.failed > 0 {
            return f64::INFINITY;
        }
        model::worst(&self.errors)
    }
    /// Whether its step may be advised ([`model::safe_step`]: adaptive, or a fixed step that
    /// kept Δt̃ ≤ 0.8·Δt̃_crit on every replica).
    pub fn advisable(&self) -> bool {
        model::safe_step(self.setting.step, self.worst_dt_over_dt_crit)
    }
    fn of(o: &Outcome) -> Option<Self> {
        Some(Self {
            setting: o.setting?,
            errors: o.errors,
            wall_s: o.wall_s(),
            failed: o.failed(),
            by: format!("{} = {}", o.knob, o.value),
            worst_dt_over_dt_crit: model::worst_ratio(&o.runs),
        })
    }
}

/// What `advise` decided.
#[derive(Debug, Clone)]
pub struct Advice {
    /// the tolerance T
    pub tolerance: f64,
    /// the advised setting, measured (or the closest, when `met` is false)
    pub chosen: Measured,
    /// the user's own setting, measured the same way
    pub scene: Measured,
    /// the chosen setting meets the tolerance
    pub met: bool,
    /// replicas per configuration
    pub replicas: usize,
}

/// The scene a finished sweep in `dir` was run on (`scene.toml`, written by the sweep).
pub fn swept_scene(dir: &Path) -> Result<Scene, InputError> {
    let path = dir.join(sweep::SCENE_RECORD);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        InputError::at(
            &path.display().to_string(),
            None,
            None,
            format!("cannot read ({e}): --from needs the directory of a finished `dimdem sweep` or `dimdem advise`"),
        )
    })?;
    Scene::parse_text(&text, &path.display().to_string(), dir.to_path_buf(), true)
}

/// The tolerance of `dimdem advise --tolerance` (and `dimdem.advise`): a finite number > 0.
pub fn check_tolerance(tolerance: f64) -> Result<(), InputError> {
    if tolerance.is_finite() && tolerance > 0.0 {
        Ok(())
    } else {
        Err(InputError::new(format!("--tolerance = {tolerance}: must be a finite number > 0")))
    }
}

/// Runs (or, `from`, reads) the sweep of `base`, picks and verifies the advice, and writes
/// `advice.toml` and `advice.json` into `out`; the sweep's warnings and each verification's
/// line go to `say`.
pub fn advise(
    base: &Scene,
    from: Option<&Path>,
    out: &Path,
    tolerance: f64,
    opts: Options,
    batch: &dyn sweep::Batch,
    say: &dyn Fn(&str),
) -> Result<Advice, Error> {
    let (swept, outcomes, dir) = swept_outcomes(base, from, out, opts, batch, say)?;
    let reference: Vec<RunResult> = outcomes.first().map(|o| o.runs.clone()).unwrap_or_default();
    if reference.is_empty() || reference.iter().all(|r| r.status != "ok") {
        return Err(Error::NoReference);
    }
    let k = reference.len();
    let bench = Bench {
        shear: sweep::shear_scenes(&swept, &dir, k),
        dt0: sweep::scene_dt(&swept),
        reference: &reference,
        out,
        batch,
        say,
    };
    let scene = users_setting(base, &swept, &outcomes, from.is_some(), &bench);
    // every setting the sweep measured alone, then the predicted combinations, cheapest first
    let measured: Vec<Measured> = outcomes
        .iter()
        .filter(|o| !o.map && !o.knob.starts_with("reference") && o.knob != "sample_size")
        .filter_map(Measured::of)
        .chain(std::iter::once(scene.clone()))
        .collect();
    let chosen = choose(&swept, &outcomes, &measured, tolerance, &bench).unwrap_or_else(|| scene.clone());
    let met = chosen.worst() <= tolerance;
    let advice = Advice { tolerance, chosen, scene, met, replicas: k };
    write::advice_toml(&out.join("advice.toml"), base, &swept, &advice)?;
    write::advice_json(&out.join("advice.json"), &advice)?;
    Ok(advice)
}

/// The sweep of `base` run into `out`, or (`from`) the finished one read back: the scene it
/// swept, its outcomes and its directory.
fn swept_outcomes(
    base: &Scene,
    from: Option<&Path>,
    out: &Path,
    opts: Options,
    batch: &dyn sweep::Batch,
    say: &dyn Fn(&str),
) -> Result<(Scene, Vec<Outcome>, std::path::PathBuf), Error> {
    match from {
        Some(dir) => {
            let swept = swept_scene(dir)?;
            sweep::same_sample(&swept, base)
                .map_err(|why| InputError::at(&base.source, None, None, format!("--from {}: {why}", dir.display())))?;
            let outcomes =
                sweep::load(&swept, dir).map_err(|e| InputError::at(&dir.display().to_string(), None, None, e))?;
            Ok((swept, outcomes, dir.to_path_buf()))
        }
        None => {
            let rep = sweep::sweep(base, out, opts, batch)?;
            for w in &rep.warnings {
                say(&format!("warning: {w}"));
            }
            Ok((base.clone(), rep.outcomes, out.to_path_buf()))
        }
    }
}

/// What a setting is measured with: the replicas' shear scenes, the scene's Δt̃, the reference
/// runs, the output directory, the batch that runs them and where progress lines go.
struct Bench<'a> {
    shear: Vec<Result<Scene, sweep::Unprepared>>,
    dt0: f64,
    reference: &'a [RunResult],
    out: &'a Path,
    batch: &'a dyn sweep::Batch,
    say: &'a dyn Fn(&str),
}

impl Bench<'_> {
    /// `setting` run on every replica (into `out/name/rK`), against the reference.
    fn measure(&self, setting: &Setting, name: &str) -> Measured {
        let jobs = (0..self.shear.len()).map(|r| {
            sweep::replica_job(setting, &self.shear[r], self.dt0, self.out.join(name).join(format!("r{r}")), None)
        });
        let runs = sweep::run_replicas(self.batch, jobs.collect());
        let runs: Vec<RunResult> = runs.into_iter().map(|r| r.unwrap_or_else(RunResult::interrupted)).collect();
        let failed = runs.iter().filter(|r| r.status != "ok").count();
        let wall = crate::sweep::ensemble::stat(&runs.iter().map(|r| r.wall_s).collect::<Vec<_>>()).mean;
        Measured {
            setting: *setting,
            errors: errors_against(&runs, self.reference, true),
            wall_s: wall,
            failed,
            by: name.into(),
            worst_dt_over_dt_crit: model::worst_ratio(&runs),
        }
    }
}

/// The user's own setting, measured: the sweep's "scene" runs when the user's scene is the
/// swept one; else (`read_back`, --from) its numerics, rate, shear ξ, α_l and ramp on the
/// swept packings.
fn users_setting(base: &Scene, swept: &Scene, outcomes: &[Outcome], read_back: bool, bench: &Bench<'_>) -> Measured {
    match outcomes.iter().find(|o| o.knob == "scene").and_then(Measured::of) {
        Some(m) if !read_back => m,
        _ => {
            let s = Setting {
                rates: sweep::rate_factor(swept, base),
                damping_ratio: Some(sweep::shear_xi(base)),
                local_damping: Some(sweep::shear_local_damping(base)),
                ramp_strain: Some(sweep::shear_ramp(base)),
                restitution: Some(base.keys.material.restitution.unwrap_or(1.0)),
                ..Setting::of_scene(base)
            };
            bench.measure(&s, "scene")
        }
    }
}

/// The cheapest advisable setting within the tolerance when anything measured is, else as
/// close as the closest measured (within 5 % of it: a cheaper setting as close within the
/// noise is as good): among the `measured`, or the first of the predicted combinations
/// cheaper than those that its verification on the replicas confirms. `None` when nothing
/// measured is advisable and no prediction verifies.
fn choose(
    swept: &Scene,
    outcomes: &[Outcome],
    measured: &[Measured],
    tolerance: f64,
    bench: &Bench<'_>,
) -> Option<Measured> {
    let closest = measured.iter().filter(|m| m.advisable()).map(Measured::worst).fold(f64::INFINITY, f64::min);
    let aim = if closest <= tolerance { tolerance } else { 1.05 * closest };
    let chosen = measured
        .iter()
        .filter(|m| m.worst() <= aim && m.advisable())
        .min_by(|a, b| a.wall_s.total_cmp(&b.wall_s))
        .cloned();
    let predicted = candidates(swept, outcomes, aim);
    let mut verified = 0;
    for c in predicted
        .iter()
        .filter(|c| chosen.as_ref().is_none_or(|m| c.wall_s < m.wall_s))
        .filter(|c| !measured.iter().any(|m| m.setting == c.setting))
        .take(MAX_VERIFIED)
    {
        verified += 1;
        let m = bench.measure(&c.setting, &format!("verify-{verified}"));
        (bench.say)(&format!(
            "advise: verified {} -> worst |error| + 2 SE = {:.4} (predicted {:.4}), {:.2} s a replica",
            c.setting.describe(),
            m.worst(),
            c.worst,
            m.wall_s
        ));
        if m.worst() <= aim && m.advisable() && chosen.as_ref().is_none_or(|x| m.wall_s < x.wall_s) {
            return Some(m);
        }
    }
    chosen
}

/// The keys of `advice.json`.
pub fn to_json(a: &Advice) -> serde_json::Value {
    let errs = |m: &Measured| json!({ "qp_small": m.errors[0].mean, "qp_window": m.errors[1].mean, "ev_end": m.errors[2].mean });
    let ses =
        |m: &Measured| json!({ "qp_small": m.errors[0].se, "qp_window": m.errors[1].se, "ev_end": m.errors[2].se });
    json!({
        "tolerance": a.tolerance,
        "met": a.met,
        "replicas": a.replicas,
        "chosen": write::setting_json(&a.chosen.setting),
        "measured_by": a.chosen.by,
        "errors": errs(&a.chosen),
        "standard_errors": ses(&a.chosen),
        "wall_s": a.chosen.wall_s,
        "scene_wall_s": a.scene.wall_s,
        "speedup_vs_scene": a.scene.wall_s / a.chosen.wall_s,
        "scene_errors": errs(&a.scene),
        "scene_standard_errors": ses(&a.scene),
        "worst_dt_over_dt_crit": a.chosen.worst_dt_over_dt_crit,
        "scene_worst_dt_over_dt_crit": a.scene.worst_dt_over_dt_crit,
    })
}

/// The short table `advise` prints.
pub fn table(a: &Advice) -> String {
    let row = |name: &str, m: &Measured| {
        let e = |k: usize| format!("{:+.4} ± {:.4}", m.errors[k].mean, m.errors[k].se);
        format!("{name:<16} {:>18} {:>18} {:>18} {:>9.2}\n", e(0), e(1), e(2), m.wall_s)
    };
    let mut s = format!(
        "{:<16} {:>18} {:>18} {:>18} {:>9}\n",
        "against the quasi-static reference", "q/p (eps_a<=0.02)", "q/p (last 20 %)", "eps_v (end)", "wall (s)"
    );
    s.push_str(&row("your settings", &a.scene));
    s.push_str(&row(if a.met { "advised" } else { "closest" }, &a.chosen));
    s.push_str(&format!("advice: {}\n", a.chosen.setting.describe()));
    if !a.scene.advisable() {
        s.push_str(&format!(
            "your step came to {:.3} of the rigorous stability bound: a fixed step closer than {} may be refused on another packing (the adaptive step never is)\n",
            a.scene.worst_dt_over_dt_crit,
            dimdem_core::ADAPTIVE_SAFETY
        ));
    }
    if a.met {
        s.push_str(&format!(
            "every error within {} at 2 SE over {} replicas; speed-up {:.2} against your settings\n",
            a.tolerance,
            a.replicas,
            a.scene.wall_s / a.chosen.wall_s
        ));
    } else {
        s.push_str(&format!(
            "no setting the sweep measured or verified stays within {} at 2 SE over {} replicas (the closest: {:.4}); more replicas shrink the standard errors\n",
            a.tolerance,
            a.replicas,
            a.chosen.worst()
        ));
    }
    s
}
