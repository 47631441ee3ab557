//! `dimdem sweep`: what each numerical knob costs in accuracy, measured against noise.
//!
//! - **Replicas** ([`replicas`]): K packings from the seeds seed, seed + 1, …, each prepared
//!   once by the scene's preparation stages; every configuration runs its shear stages from
//!   the same K packings (paired).
//! - **The reference is the quasi-static limit, checked**: the shear at ε̇̃/8 with ξ = 0 and
//!   Δt = 0.1·Δt_c in f64, and beside it the same at ε̇̃/4. The difference of the two is the
//!   reference's own convergence; a warning is printed when it exceeds the smallest error the
//!   sweep reports as significant.
//! - **Errors** ([`ensemble`]), each with its standard error over the replicas: q/p at
//!   ε_a = 0.005, 0.01 and 0.02 (the largest of the three), q/p averaged over the last 20 % of
//!   the shear strain, ε_v at the end; significant when beyond twice the standard error.
//! - **Knobs** ([`Setting`]): ε̇̃ × ¼, ½, 2, 4, 8 (what density scaling by f², size scaling by
//!   f or stiffness scaling by f² with its raised stress buy); ξ of the shear stages 0, 0.01,
//!   0.02, 0.05, 0.1, 0.2; `damp_rotations` the other way; Cundall's local damping α_l 0.05,
//!   0.1, 0.2, 0.4 alone (ξ = 0, as Yade and PFC damp); contact dashpots of restitution
//!   e = 0.1, 0.5, 0.9 alone (ξ = 0, as LIGGGHTS and EDEM damp); an undamped shear ramped up over
//!   ε_r = 0.001 and 0.004 (`ramp_strain`); Δt/Δt_c 0.1 … 1.0; the rigorous
//!   policy past 1; the adaptive step; f32; micromath; the sample size N/2 and 2N (different
//!   packings: unpaired errors).
//! - **Outputs**: `sweep.csv` (one row per configuration with all its replicas; failed
//!   replicas counted and kept), `speed_accuracy.svg` (wall time against error with ±2 SE bars,
//!   the reference's own standard error as a band, the Pareto front) and `stability_map.svg`
//!   (the isotropic stage under stiffness scaling at steps up to twice the paper's bound, one
//!   packing).

pub mod batch;
mod chart;
pub mod ensemble;
pub mod replicas;
pub mod runs;
pub mod setting;

use std::path::{Path, PathBuf};

pub use batch::{run_all, Batch, Task, Threads};
pub use ensemble::{CurveMeasures, Stat};
pub use runs::{
    parallel, prepare_replicas, replica_job, run_configs, run_dir, run_replicas, run_scene, scene_dt, RunResult,
    Unprepared,
};
pub use setting::{Setting, Step};

use crate::error::{Error, InputError};
use crate::scale::{scale_scene, Technique};
use crate::scene::{Math, Precision, Scene, Stability, StageKind};
use ensemble::{largest, paired, significant, stat, unpaired};

/// How a sweep runs.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// replicas (packings) per configuration, at least 1
    pub replicas: usize,
    /// parallel runs, at least 1
    pub threads: usize,
    /// the knobs run beside the reference, its check and the scene's own setting (default all)
    pub knobs: Knobs,
}

/// Every knob of a sweep, in its order ([`configs`]; `stability_map` the map's cases).
pub const KNOB_NAMES: [&str; 13] = [
    "strain_rate",
    "damping_ratio",
    "damp_rotations",
    "local_damping",
    "restitution",
    "ramp_strain",
    "dt_over_dt_c",
    "rigorous_policy",
    "adaptive",
    "precision_f32",
    "math_micromath",
    "sample_size",
    "stability_map",
];

/// A set of the knobs of [`KNOB_NAMES`] (`--knobs damping_ratio,local_damping,...`); the
/// reference, its check and the scene's own setting always run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Knobs(u32);

impl Knobs {
    /// Every knob.
    pub const ALL: Self = Self((1 << KNOB_NAMES.len()) - 1);

    /// The knobs named in `list`, comma-separated; an unknown name is refused with the names
    /// allowed, as a bad value of `key` (`--knobs` on the command line, `knobs` in Python).
    pub fn parse(list: &str, key: &str) -> Result<Self, InputError> {
        let mut bits = 0u32;
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let Some(k) = KNOB_NAMES.iter().position(|&n| n == name) else {
                let msg = format!("= {name}: not a knob; allowed (comma-separated): {}", KNOB_NAMES.join(", "));
                return Err(InputError { file: None, line: None, key: Some(key.into()), message: msg });
            };
            bits |= 1 << k;
        }
        if bits == 0 {
            let msg = format!("is empty; allowed (comma-separated): {}", KNOB_NAMES.join(", "));
            return Err(InputError { file: None, line: None, key: Some(key.into()), message: msg });
        }
        Ok(Self(bits))
    }

    /// Whether configuration `knob` runs: the reference, its check and the scene always do.
    pub fn runs(self, knob: &str) -> bool {
        KNOB_NAMES.iter().position(|&n| n == knob).is_none_or(|k| self.0 & (1 << k) != 0)
    }
}

impl Options {
    /// The options of a sweep of `scene`: `threads` (default the cores) and `replicas`
    /// (default [`replicas::default_replicas`]) as given on the command line.
    pub fn for_scene(scene: &Scene, threads: Option<usize>, replicas: Option<usize>) -> Self {
        Self {
            replicas: replicas.unwrap_or_else(|| replicas::default_replicas(scene)),
            threads: threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
            knobs: Knobs::ALL,
        }
    }

    /// These options with only `knobs` run.
    pub fn with_knobs(self, knobs: Knobs) -> Self {
        Self { knobs, ..self }
    }
}

/// The strain between history rows of a measured run: q/p at ε_a = 0.005 is read between rows
/// 1e-4 apart at most (the rows of the scene itself may be far coarser at a high rate).
pub const ROW_STRAIN: f64 = 1e-4;

/// The simulated time (T0 at Δt/Δt_c = 1) every case of the stability map may take.
pub const MAP_TIME: f64 = 20_000.0;

/// One configuration of the sweep.
#[derive(Debug, Clone)]
pub struct Config {
    /// knob name
    pub knob: &'static str,
    /// knob value
    pub value: f64,
    /// what the shear stages run with
    pub setting: Setting,
}

/// What one configuration gave over its replicas.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// knob name
    pub knob: &'static str,
    /// knob value
    pub value: f64,
    /// a case of the stability map (one packing, isotropic stage only)
    pub map: bool,
    /// what the shear stages ran with (`None` for the stability map)
    pub setting: Option<Setting>,
    /// the runs, one per replica
    pub runs: Vec<RunResult>,
    /// errors against the reference (config − reference): q/p at the small strains (the
    /// largest of the three), q/p over the last 20 % of the strain, ε_v at the end
    pub errors: [Stat; 3],
    /// any of the errors beyond twice its standard error (`None`: unknown, one replica)
    pub significant: Option<bool>,
}

impl Outcome {
    /// Replicas that did not end "ok".
    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| r.status != "ok").count()
    }
    /// "ok" when every replica ran through; else the first failure's status.
    pub fn status(&self) -> &str {
        self.runs.iter().find(|r| r.status != "ok").map_or("ok", |r| &r.status)
    }
    /// The first failure's message.
    pub fn message(&self) -> &str {
        self.runs.iter().find(|r| r.status != "ok").map_or("", |r| &r.message)
    }
    /// The mean over the replicas that ran of `f`.
    fn mean_of(&self, f: impl Fn(&RunResult) -> f64) -> f64 {
        let v: Vec<f64> = self.runs.iter().filter(|r| r.status != "not run").map(f).collect();
        stat(&v).mean
    }
    /// Mean wall seconds of one replica.
    pub fn wall_s(&self) -> f64 {
        self.mean_of(|r| r.wall_s)
    }
    /// Mean steps of one replica.
    pub fn steps(&self) -> f64 {
        self.mean_of(|r| r.steps as f64)
    }
}

/// What a sweep found.
#[derive(Debug, Clone)]
pub struct Report {
    /// every configuration: the reference first, then its check, the scene's own settings, the
    /// knobs, the stability map
    pub outcomes: Vec<Outcome>,
    /// the reference's own standard error of q/p at the small strains (the largest of the
    /// three): the noise floor of the chart
    pub noise_floor: f64,
    /// what the user should know: the reference not converged, replicas that failed
    pub warnings: Vec<String>,
}

/// The configurations of a sweep of `base`: the reference and its check first.
pub fn configs(base: &Scene, sample_knob: bool) -> Vec<Config> {
    let s = Setting::of_scene(base);
    let mut v = Vec::new();
    let mut push = |knob, value, setting| v.push(Config { knob, value, setting });
    push("reference", 0.125, Setting::reference(base, 0.125));
    push("reference_check", 0.25, Setting::reference(base, 0.25));
    push("scene", 1.0, s);
    for f in [0.25, 0.5, 2.0, 4.0, 8.0] {
        push("strain_rate", f, Setting { rates: f, ..s });
    }
    for xi in [0.0, 0.01, 0.02, 0.05, 0.1, 0.2] {
        push("damping_ratio", xi, Setting { damping_ratio: Some(xi), ..s });
    }
    let other = !s.damp_rotations;
    push("damp_rotations", f64::from(u8::from(other)), Setting { damp_rotations: other, ..s });
    // Cundall's local damping alone (no mass damping), over the range Yade's scripts use
    for a in [0.05, 0.1, 0.2, 0.4] {
        push("local_damping", a, Setting { local_damping: Some(a), damping_ratio: Some(0.0), ..s });
    }
    // the contact dashpots alone (no mass damping), over the range LIGGGHTS and EDEM studies use
    for e in [0.1, 0.5, 0.9] {
        push("restitution", e, Setting { restitution: Some(e), damping_ratio: Some(0.0), ..s });
    }
    // an undamped shear started gently, against the ringing of an abrupt start
    for r in [0.001, 0.004] {
        push("ramp_strain", r, Setting { ramp_strain: Some(r), damping_ratio: Some(0.0), ..s });
    }
    for dt in [0.1, 0.2, 0.3, 0.5, 0.8, 1.0] {
        push("dt_over_dt_c", dt, Setting { step: Step::Fixed(dt, Stability::Paper), ..s });
    }
    for dt in [1.2, 1.5, 2.0] {
        push("rigorous_policy", dt, Setting { step: Step::Fixed(dt, Stability::Rigorous), ..s });
    }
    for safety in [0.5, 0.8] {
        push("adaptive", safety, Setting { step: Step::Adaptive(safety), ..s });
    }
    push("precision_f32", 1.0, Setting { precision: Precision::F32, math: Math::Libm, ..s });
    push("math_micromath", 1.0, Setting { precision: Precision::F32, math: Math::Micromath, ..s });
    if sample_knob {
        for f in [0.5, 2.0] {
            push("sample_size", f, Setting { sample: f, ..s });
        }
    }
    v
}

/// The cases of the stability map: stiffness scaling raises σ̃; isotropic stages only, rigorous
/// policy, steps 0.25–2 Δt_c and the adaptive step; one packing. The servo's largest rate is a
/// numerical knob, not a physical rate: the scene's (stiffness scaling by s multiplied it by
/// √s in dimensionless terms). Every case gets the same simulated time, [`MAP_TIME`].
fn map_cases(base: &Scene) -> Vec<(&'static str, f64, Result<Scene, InputError>)> {
    let mut v = Vec::new();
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
        let base_setting = Setting::of_scene(&sc);
        for dt in [0.25, 0.5, 1.0, 1.5, 2.0] {
            let st = Setting { step: Step::Fixed(dt, Stability::Rigorous), ..base_setting };
            let case = budget(&sc, dt).and_then(|b| st.apply(&b, b.numerics.dt_over_dt_c.min(dt)));
            v.push(("stability_map", s, case));
        }
        // the adaptive step on the map, drawn at the mean Δt/Δt_c it took
        let st = Setting { step: Step::Adaptive(dimdem_core::ADAPTIVE_SAFETY), ..base_setting };
        let case = budget(&sc, 0.25).and_then(|b| st.apply(&b, 0.25));
        v.push(("stability_map_adaptive", s, case));
    }
    v
}

/// A sweep measures the curve of a shear stage against the reference's (q/p against ε_a, or
/// τ/σ_n against γ for a scene whose only shear is simple shear: [`Scene::judged_stage`]): a
/// scene without one has nothing to measure (every knob would score the isotropic stage's
/// noise).
///
/// The judged stage must be monotonic: a cyclic one has no stress ratio at small strain nor a
/// peak of one loading to compare (its measures would all be NaN).
pub fn check(base: &Scene) -> Result<(), InputError> {
    let i = base.judged_stage();
    if let Some(st) = base.keys.stages.get(i).filter(|s| s.kind().is_sheared()) {
        if let Some((Some(cycles), ..)) = st.cyclic() {
            let (curve, target) = if st.kind() == StageKind::SimpleShear {
                ("tau/sigma_n-gamma curve (tau/sigma_n at gamma <= 0.02", "until_shear_strain")
            } else {
                ("q/p-eps_a curve (q/p at eps_a <= 0.02", "until_axial_strain")
            };
            let msg = format!(
                "= {cycles}: `sweep` judges a monotonic {curve} and its peak), and the judged shear stage ({}) is cyclic; give it `{target}` instead",
                st.kind().name()
            );
            return Err(base.error(crate::scene::Key::stage(i, "cycles"), msg));
        }
        return Ok(());
    }
    let kinds: Vec<&str> = base.keys.stages.iter().map(|s| s.kind().name()).collect();
    Err(InputError::at(
        &base.source,
        None,
        None,
        format!(
            "`sweep` measures the stress-strain curve of a shear stage (triaxial, constant_volume, oedometric, constant_p, true_triaxial, simple_shear); this scene has none (its stages: {})",
            kinds.join(", ")
        ),
    ))
}

/// The errors of `runs` against `reference` (paired on the same replicas, or unpaired).
pub fn errors_against(runs: &[RunResult], reference: &[RunResult], pair: bool) -> [Stat; 3] {
    let diff = |f: &dyn Fn(&CurveMeasures) -> f64| {
        let a: Vec<f64> = runs.iter().map(|r| f(&r.measures)).collect();
        let b: Vec<f64> = reference.iter().map(|r| f(&r.measures)).collect();
        if pair {
            paired(&a, &b)
        } else {
            unpaired(&a, &b)
        }
    };
    let small: Vec<Stat> = (0..3).map(|j| diff(&|m: &CurveMeasures| m.qp_at[j])).collect();
    [largest(&small), diff(&|m| m.qp_window), diff(&|m| m.ev_end)]
}

/// Whether any of `errors` is significant (`None` when none is known either way).
pub fn any_significant(errors: &[Stat; 3]) -> Option<bool> {
    let s: Vec<bool> = errors.iter().filter_map(|e| significant(*e)).collect();
    if s.is_empty() {
        None
    } else {
        Some(s.iter().any(|&x| x))
    }
}

/// Runs the whole sweep of `base` and writes the CSV and the charts into `out`, which the
/// caller has made (the command line refuses one it cannot make as bad input); its runs on
/// `batch` (`opts.threads` of [`Threads`] on the command line).
pub fn sweep(base: &Scene, out: &Path, opts: Options, batch: &dyn Batch) -> Result<Report, Error> {
    let generated = replicas::seeded(base);
    let k = if generated { opts.replicas.max(1) } else { 1 };
    let mut warnings = Vec::new();
    if !generated && opts.replicas > 1 {
        warnings.push(
            "the scene reads its packing from a file: one replica (there is no seed to vary), no standard errors"
                .to_string(),
        );
    }
    let sample_knob = generated && opts.knobs.runs("sample_size");
    let samples: Vec<f64> = if sample_knob { vec![1.0, 0.5, 2.0] } else { vec![1.0] };
    let path = out.join(SCENE_RECORD);
    let text = record(base).map_err(|e| Error::io(&path, std::io::Error::other(e)))?;
    std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
    let sets = prepare_replicas(base, &samples, k, out, batch);
    let mut all = configs(base, sample_knob);
    all.retain(|c| opts.knobs.runs(c.knob));
    let runs = run_configs(base, &all, &samples, &sets, out, batch);
    // the stability map, one packing each
    let maps = if opts.knobs.runs("stability_map") { map_cases(base) } else { Vec::new() };
    let map_jobs = maps
        .iter()
        .map(|(knob, value, scene)| {
            let dt = scene.as_ref().map_or(f64::NAN, |s| s.numerics.dt_over_dt_c);
            (scene.clone(), out.join("map").join(format!("{knob}-{value}-dt{dt}")), false, None)
        })
        .collect();
    let map_runs = run_all(batch, map_jobs);
    let mut outcomes = outcomes_of(&all, runs);
    for ((knob, value, _), run) in maps.iter().zip(map_runs) {
        let run = run.unwrap_or_else(RunResult::interrupted);
        let none = [Stat::NONE; 3];
        let o =
            Outcome { knob, value: *value, map: true, setting: None, runs: vec![run], errors: none, significant: None };
        outcomes.push(o);
    }
    let reference = &outcomes[0].runs;
    let noise_floor = (0..3)
        .map(|j| stat(&reference.iter().map(|r| r.measures.qp_at[j]).collect::<Vec<_>>()).se)
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max);
    warnings.extend(convergence_warnings(&outcomes));
    for o in outcomes.iter().filter(|o| !o.map && o.failed() > 0) {
        warnings.push(format!(
            "{} = {}: {} of {} replicas failed ({}: {})",
            o.knob,
            o.value,
            o.failed(),
            o.runs.len(),
            o.status(),
            o.message()
        ));
    }
    let csv = out.join("sweep.csv");
    write_csv(&csv, &outcomes).map_err(|e| Error::io(&csv, e))?;
    let (speed, map) = (out.join("speed_accuracy.svg"), out.join("stability_map.svg"));
    chart::speed_accuracy(&speed, &outcomes, noise_floor).map_err(|source| Error::Chart { path: speed, source })?;
    chart::stability_map(&map, &outcomes).map_err(|source| Error::Chart { path: map, source })?;
    Ok(Report { outcomes, noise_floor, warnings })
}

/// The record of the scene a sweep ran on, in its directory (for `advise --from`).
pub const SCENE_RECORD: &str = "scene.toml";

/// `scene` as TOML that stands on its own: a relative packing path made absolute.
fn record(scene: &Scene) -> Result<String, toml::ser::Error> {
    let mut keys = scene.keys.clone();
    if let Some(p) = &keys.particles.packing {
        keys.particles.packing = Some(scene.dir.join(p).display().to_string());
    }
    toml::to_string(&keys)
}

/// ξ of the judged shear stage of `scene`: its own, or `[numerics]`'s.
pub fn shear_xi(scene: &Scene) -> f64 {
    let st = scene.keys.stages.get(scene.judged_stage());
    st.and_then(|s| s.damping_ratio()).unwrap_or(scene.numerics.damping_ratio)
}

/// α_l of the judged shear stage of `scene` (its own, or `[numerics]`').
pub fn shear_local_damping(scene: &Scene) -> f64 {
    let st = scene.keys.stages.get(scene.judged_stage());
    st.and_then(|s| s.local_damping()).unwrap_or(scene.numerics.local_damping)
}

/// The ramp strain of the judged shear stage of `scene` (0: none).
pub fn shear_ramp(scene: &Scene) -> f64 {
    scene.keys.stages.get(scene.judged_stage()).and_then(|s| s.ramp_strain()).unwrap_or(0.0)
}

/// The strain rate of the judged shear stage of `scene`, in its file's units.
fn judged_rate(scene: &Scene) -> f64 {
    // the stage's first rate (its strain or shear rate: map_rates visits it first)
    let r = std::cell::Cell::new(f64::NAN);
    if let Some(st) = scene.keys.stages.get(scene.judged_stage()) {
        st.clone().map_rates(|x| {
            if r.get().is_nan() {
                r.set(x);
            }
            x
        });
    }
    r.get()
}

/// How much faster `scene` shears than `swept` (the ratio of their judged stages' rates).
pub fn rate_factor(swept: &Scene, scene: &Scene) -> f64 {
    judged_rate(scene) / judged_rate(swept)
}

/// The scene's keys with every choice a sweep varies taken out: `[numerics]`, each stage's ξ,
/// rates and budget.
fn sample_keys(scene: &Scene) -> Result<String, toml::ser::Error> {
    let mut keys = scene.keys.clone();
    keys.numerics = Default::default();
    for st in &mut keys.stages {
        *st.damping_ratio_mut() = None;
        *st.local_damping_mut() = None;
        if let Some(r) = st.ramp_strain_mut() {
            *r = None;
        }
        *st.max_steps_mut() = None;
        st.map_rates(|_| 1.0);
    }
    if let Some(p) = &keys.particles.packing {
        keys.particles.packing = Some(scene.dir.join(p).display().to_string());
    }
    toml::to_string(&keys)
}

/// Why a finished sweep cannot stand for a scene, or cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// the scene's sample or loading path is not the swept one's
    #[error("was swept from a scene with other particles, material or stages (only [numerics], a stage's damping_ratio, local_damping, ramp_strain, rates and max_steps may differ)")]
    OtherSample,
    /// a scene's keys could not be written as TOML to be compared
    #[error("{0}")]
    Toml(#[from] toml::ser::Error),
    /// the directory holds no finished sweep: the record of its first run is missing
    #[error("no finished sweep here ({} is missing)", .0.display())]
    NotFinished(PathBuf),
}

/// `Ok` when `scene` has the sample and the loading path of `swept` (the same particles,
/// material and stages; its numerics, damping and rates may differ), so that the sweep's
/// packings and reference stand for it.
pub fn same_sample(swept: &Scene, scene: &Scene) -> Result<(), SweepError> {
    if sample_keys(swept)? == sample_keys(scene)? {
        Ok(())
    } else {
        Err(SweepError::OtherSample)
    }
}

/// The shear scenes of the `k` replicas a sweep of `swept` prepared in `dir`.
pub fn shear_scenes(swept: &Scene, dir: &Path, k: usize) -> Vec<Result<Scene, Unprepared>> {
    (0..k)
        .map(|r| {
            let packing = replicas::preparation(swept, r, 1.0)
                .map(|_| replicas::prepared_packing(swept, &dir.join("prepared").join(format!("n{}-r{r}", 1.0))));
            replicas::shear_scene(swept, packing.as_deref(), r, 1.0).map_err(Unprepared::Scene)
        })
        .collect()
}

/// The outcomes of a finished sweep of `swept` in `dir`, read back from the records of its runs
/// (the stability map is not read).
pub fn load(swept: &Scene, dir: &Path) -> Result<Vec<Outcome>, SweepError> {
    let generated = replicas::seeded(swept);
    let all = configs(swept, generated);
    let k = (0..).take_while(|&r| run_dir(dir, &all[0], r).join(runs::RECORD).exists()).count();
    if k == 0 {
        return Err(SweepError::NotFinished(run_dir(dir, &all[0], 0).join(runs::RECORD)));
    }
    let runs: Vec<Vec<RunResult>> = all
        .iter()
        .map(|c| {
            (0..k)
                .map(|r| {
                    RunResult::load(&run_dir(dir, c, r)).unwrap_or_else(|| RunResult::not_run("no record of this run"))
                })
                .collect()
        })
        .collect();
    // a knob the sweep did not run (`--knobs`) has no record at all: left out, not counted
    // as failed
    let mut outcomes = outcomes_of(&all, runs);
    outcomes.retain(|o| o.knob.starts_with("reference") || o.runs.iter().any(|r| r.status != "not run"));
    Ok(outcomes)
}

/// Each configuration's runs measured against the reference's (the first).
fn outcomes_of(all: &[Config], runs: Vec<Vec<RunResult>>) -> Vec<Outcome> {
    let reference = runs.first().cloned().unwrap_or_default();
    all.iter()
        .zip(runs)
        .map(|(c, runs)| {
            let errors = if c.knob == "reference" {
                [Stat::ZERO; 3]
            } else {
                errors_against(&runs, &reference, c.setting.sample == 1.0)
            };
            let significant = any_significant(&errors);
            Outcome { knob: c.knob, value: c.value, map: false, setting: Some(c.setting), significant, runs, errors }
        })
        .collect()
}

/// The names of the three error measures, as in the CSV.
pub const MEASURES: [&str; 3] = ["qp_small", "qp_window", "ev_end"];

/// A warning for each measure whose reference is less converged (ε̇̃/4 against ε̇̃/8) than the
/// smallest error the sweep reports as significant in it.
fn convergence_warnings(outcomes: &[Outcome]) -> Vec<String> {
    let Some(check) = outcomes.iter().find(|o| o.knob == "reference_check") else { return Vec::new() };
    let mut w = Vec::new();
    for (m, name) in MEASURES.iter().enumerate() {
        let smallest = outcomes
            .iter()
            .filter(|o| !o.map && !o.knob.starts_with("reference") && significant(o.errors[m]) == Some(true))
            .map(|o| o.errors[m].mean.abs())
            .fold(f64::INFINITY, f64::min);
        let c = check.errors[m].mean.abs();
        if c.is_finite() && c > smallest {
            w.push(format!(
                "the reference is not converged in {name}: shearing at rate/4 instead of rate/8 changes it by {c:.3e}, more than the smallest significant error {smallest:.3e} (errors below it are not resolved; slow the scene's shear)"
            ));
        }
    }
    w
}

fn write_csv(path: &Path, res: &[Outcome]) -> std::io::Result<()> {
    let mut s = String::from(
        "knob,value,replicas,failed,wall_s,steps,err_qp_small,se_qp_small,err_qp_window,se_qp_window,err_ev_end,se_ev_end,significant,status,max_ufr,dt_over_dt_c,sigma,rigorous_dt_crit_over_dt_c_end,error\n",
    );
    for o in res {
        let e = &o.errors;
        let sig = match o.significant {
            Some(true) => "true",
            Some(false) => "false",
            None => "unknown",
        };
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
            o.knob,
            o.value,
            o.runs.len(),
            o.failed(),
            o.wall_s(),
            o.steps(),
            e[0].mean,
            e[0].se,
            e[1].mean,
            e[1].se,
            e[2].mean,
            e[2].se,
            sig,
            o.status(),
            o.mean_of(|r| r.max_ufr),
            o.mean_of(|r| r.dt_over_dt_c),
            o.runs.first().map_or(0.0, |r| r.sigma),
            o.mean_of(|r| r.rigorous_over_paper),
            o.message().replace('"', "'")
        ));
    }
    std::fs::write(path, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cyclic_shear_stage_cannot_be_swept() {
        let text = crate::scene::DEFAULT_SCENE.replace("until_axial_strain = 0.10", "cycles = 2\namplitude = 0.005");
        let cyclic = Scene::parse(&text, "cyclic.toml", PathBuf::from(".")).unwrap();
        let e = check(&cyclic).unwrap_err().to_string();
        assert!(e.contains("[[stage]] #2 `cycles` = 2: `sweep` judges") && e.contains("(triaxial) is cyclic"), "{e}");
        assert!(e.starts_with("cyclic.toml:"), "names the line: {e}");
        assert!(check(&Scene::default_scene()).is_ok());
    }

    #[test]
    fn a_simple_shear_scene_is_swept_by_its_tau_over_sigma_n_against_gamma() {
        let iso =
            &crate::scene::DEFAULT_SCENE[..crate::scene::DEFAULT_SCENE.find("[[stage]]\nkind = \"triaxial\"").unwrap()];
        let shear = format!("{iso}[[stage]]\nkind = \"simple_shear\"\nnormal_stress = 1e-4\nshear_rate = 1e-4\nuntil_shear_strain = 0.05\n");
        let s = Scene::parse(&shear, "s.toml", PathBuf::from(".")).unwrap();
        assert!(check(&s).is_ok());
        assert_eq!((s.judged_stage(), s.judged_kind()), (1, StageKind::SimpleShear));
        assert_eq!(s.judged_kind().curve_columns(), ["gamma", "tau_over_sigma_n", "eps_v"]);
        // an axial stage after it is the one judged
        let both = format!("{shear}[[stage]]\nkind = \"triaxial\"\nlateral_stress = 1e-4\nstrain_rate = 1e-5\nuntil_axial_strain = 0.01\n");
        assert_eq!(Scene::parse(&both, "b.toml", PathBuf::from(".")).unwrap().judged_stage(), 2);
        let cyclic = shear.replace("until_shear_strain = 0.05", "cycles = 2\namplitude = 0.005");
        let e = check(&Scene::parse(&cyclic, "c.toml", PathBuf::from(".")).unwrap()).unwrap_err().to_string();
        assert!(
            e.contains("tau/sigma_n-gamma") && e.contains("(simple_shear) is cyclic; give it `until_shear_strain`"),
            "{e}"
        );
    }

    #[test]
    fn a_sweep_that_cannot_stand_for_a_scene_says_why_by_variant() {
        let base = Scene::default_scene();
        assert!(same_sample(&base, &base).is_ok());
        let other = base.keys.clone();
        let text = toml::to_string(&other).unwrap().replace("friction = 0.5", "friction = 0.3");
        let other = Scene::parse(&text, "other.toml", PathBuf::from(".")).unwrap();
        assert!(matches!(same_sample(&base, &other), Err(SweepError::OtherSample)));
        let dir = std::env::temp_dir().join(format!("dimdem-sweep-load-{}", std::process::id()));
        let e = load(&base, &dir).unwrap_err();
        assert!(matches!(e, SweepError::NotFinished(_)), "{e:?}");
        assert!(e.to_string().starts_with("no finished sweep here"), "{e}");
    }
    use std::path::PathBuf;

    #[test]
    fn the_damping_and_ramp_knobs_are_written_into_the_shear_scene() {
        // the shear stages of the default scene, with each knob applied: local damping alone
        // (ξ = 0 in [numerics], no stage's own), an undamped ramp on every strain-driven stage
        let base = Scene::default_scene();
        let shear = base.derive("shear only", |k| k.stages.retain(|st| st.kind().is_shear())).unwrap();
        let all = configs(&base, false);
        let pick = |knob, value| all.iter().find(|c| c.knob == knob && c.value == value).unwrap().setting;
        let local = pick("local_damping", 0.2).apply(&shear, 0.3).unwrap();
        assert_eq!((local.numerics.local_damping, local.numerics.damping_ratio), (0.2, 0.0));
        assert!(local.keys.stages.iter().all(|st| st.local_damping().is_none() && st.damping_ratio().is_none()));
        assert!(local.source.contains("local damping 0.2"), "{}", local.source);
        let ramp = pick("ramp_strain", 0.004).apply(&shear, 0.3).unwrap();
        assert_eq!(ramp.numerics.damping_ratio, 0.0);
        assert!(!ramp.keys.stages.is_empty() && ramp.keys.stages.iter().all(|st| st.ramp_strain() == Some(0.004)));
        // the dashpots alone: the shear's material, no mass damping; the reference has none
        for e in [0.1, 0.5, 0.9] {
            let d = pick("restitution", e).apply(&shear, 0.3).unwrap();
            assert_eq!((d.params().material.restitution, d.numerics.damping_ratio), (e, 0.0));
            assert!(d.source.contains(&format!("restitution {e}")), "{}", d.source);
        }
        let dashpots = shear.derive("with dashpots", |k| k.material.restitution = Some(0.3)).unwrap();
        let reference = pick("reference", 0.125).apply(&dashpots, 0.3).unwrap();
        assert!(!reference.params().material.has_dashpots(), "the reference is undamped");
    }

    #[test]
    fn knobs_are_chosen_by_name_and_every_knob_has_one() {
        let base = Scene::default_scene();
        let names: std::collections::BTreeSet<&str> = configs(&base, true)
            .iter()
            .map(|c| c.knob)
            .filter(|k| !k.starts_with("reference") && *k != "scene")
            // (the map's cases, fixed steps and adaptive, run together as `stability_map`)
            .chain(
                map_cases(&base)
                    .iter()
                    .map(|(k, _, _)| if k.starts_with("stability_map") { "stability_map" } else { k }),
            )
            .collect();
        assert_eq!(names, KNOB_NAMES.into_iter().collect(), "KNOB_NAMES lists every knob the sweep runs");
        let k = Knobs::parse("damping_ratio, restitution", "--knobs").unwrap();
        for (knob, runs) in [
            ("damping_ratio", true),
            ("restitution", true),
            ("local_damping", false),
            ("stability_map", false),
            ("reference", true),
            ("reference_check", true),
            ("scene", true),
        ] {
            assert_eq!(k.runs(knob), runs, "{knob}");
        }
        assert!(KNOB_NAMES.iter().all(|n| Knobs::ALL.runs(n)));
        for bad in ["bogus", "", " , "] {
            let e = Knobs::parse(bad, "--knobs").unwrap_err().to_string();
            assert!(
                e.contains("--knobs") && e.contains("allowed (comma-separated): strain_rate, damping_ratio"),
                "{e}"
            );
        }
    }

    #[test]
    fn every_run_writes_to_its_own_directory() {
        // runs go in parallel: two sharing a directory would read each other's history
        let base = Scene::default_scene();
        let all = configs(&base, true);
        let dirs: std::collections::BTreeSet<PathBuf> =
            all.iter().flat_map(|c| (0..4).map(move |r| run_dir(Path::new("out"), c, r))).collect();
        assert_eq!(dirs.len(), 4 * all.len());
        let maps = map_cases(&base);
        let map_dirs: std::collections::BTreeSet<String> = maps
            .iter()
            .map(|(k, v, s)| format!("{k}-{v}-dt{}", s.as_ref().map_or(f64::NAN, |s| s.numerics.dt_over_dt_c)))
            .collect();
        assert_eq!(map_dirs.len(), maps.len());
    }

    #[test]
    fn the_convergence_warning_fires_when_the_reference_moves_more_than_a_significant_error() {
        // (the reference's change from rate/8 to rate/4, a knob's error ± SE, warned)
        let cases = [
            (0.05, (0.03, 0.01), true),   // a reference too fast: 0.05 > the significant 0.03
            (0.02, (0.03, 0.01), false),  // converged well enough
            (0.05, (0.03, 0.02), false),  // 0.03 ± 0.02 is not significant: nothing to compare
            (-0.05, (-0.03, 0.01), true), // signs do not matter
        ];
        for (check, (e, se), warned) in cases {
            let o = |knob, mean, se| Outcome {
                knob,
                value: 1.0,
                map: false,
                setting: None,
                runs: Vec::new(),
                errors: [Stat { mean, se, n: 4 }, Stat::ZERO, Stat::ZERO],
                significant: None,
            };
            let w = convergence_warnings(&[
                o("reference", 0.0, 0.0),
                o("reference_check", check, 0.04),
                o("strain_rate", e, se),
            ]);
            assert_eq!(w.len(), usize::from(warned), "{check} vs {e} ± {se}: {w:?}");
            if warned {
                assert!(w[0].contains("not converged in qp_small"), "{w:?}");
            }
        }
    }

    #[test]
    fn the_reference_is_slow_undamped_and_fine_stepped() {
        let base = Scene::default_scene();
        let all = configs(&base, false);
        let (r, c) = (&all[0].setting, &all[1].setting);
        assert_eq!((all[0].knob, all[1].knob), ("reference", "reference_check"));
        assert_eq!((r.rates, c.rates), (0.125, 0.25));
        for s in [r, c] {
            assert_eq!((s.damping_ratio, s.local_damping), (Some(0.0), Some(0.0)));
            assert_eq!(s.step, Step::Fixed(0.1, Stability::Paper));
            assert_eq!(s.precision, Precision::F64);
        }
        assert!(!all.iter().any(|c| c.knob == "sample_size"));
    }
}
