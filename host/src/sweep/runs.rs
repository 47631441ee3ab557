//! The runs of a sweep, in parallel: the preparation of the replicas
//! ([`prepare_replicas`]), every configuration on every replica ([`run_configs`]), one run and
//! what it gave ([`run_scene`], [`RunResult`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Mutex;

use super::batch::{in_place, run_all, Batch, Job};
use super::{replicas, Config, CurveMeasures, Setting, Step, ROW_STRAIN};
use crate::error::InputError;
use crate::output::ShearCurve;
use crate::run::{execute, prepare, RunOptions, STOP};
use crate::scene::{Scene, StageKind};
use serde::{Deserialize, Serialize};

/// What one run gave; kept beside its outputs as `run.toml`, so that a finished sweep can be
/// read back ([`RunResult::load`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// "ok", or how the run failed in one word ([`crate::error::Error::status`]), or "not run"
    pub status: String,
    /// the failure's message (empty when "ok")
    pub message: String,
    /// wall seconds
    pub wall_s: f64,
    /// steps
    pub steps: u64,
    /// the measures of its judged shear curve
    pub measures: CurveMeasures,
    /// largest UFR in the judged stage past ε_a = 0.005
    pub max_ufr: f64,
    /// the mean Δt/Δt_c it took (its fixed one, or an adaptive step's mean)
    pub dt_over_dt_c: f64,
    /// the rigorous Δt̃_crit/Δt̃_c of the run's last state
    pub rigorous_over_paper: f64,
    /// the largest Δt̃/Δt̃_crit (rigorous bound) after any step of the run: how close it came
    /// to being refused (NaN when unknown: not run, or a record older than this field)
    #[serde(default = "unknown")]
    pub worst_dt_over_dt_crit: f64,
    /// σ̃0 of the first stage
    pub sigma: f64,
}

impl RunResult {
    /// The record of the run in `dir` (`None` when it has none: never run, or interrupted).
    pub fn load(dir: &Path) -> Option<Self> {
        toml::from_str(&std::fs::read_to_string(dir.join(RECORD)).ok()?).ok()
    }

    /// A run never started: the sweep was interrupted (Ctrl-C) first.
    pub fn interrupted() -> Self {
        Self::not_run("interrupted (Ctrl-C) before it started")
    }

    /// A run that did not take place, and why.
    pub fn not_run(message: &str) -> Self {
        Self {
            status: "not run".into(),
            message: message.into(),
            wall_s: 0.0,
            steps: 0,
            measures: CurveMeasures::NONE,
            max_ufr: 0.0,
            dt_over_dt_c: f64::NAN,
            rigorous_over_paper: f64::NAN,
            worst_dt_over_dt_crit: f64::NAN,
            sigma: 0.0,
        }
    }
}

/// Runs `scene` into `dir`, its history rows [`ROW_STRAIN`] apart in the judged stage.
pub fn run_scene(scene: Result<Scene, InputError>, dir: &Path, save_packing: bool) -> RunResult {
    let (stage, kind) = scene.as_ref().map_or((0, StageKind::Isotropic), |s| (s.judged_stage(), s.judged_kind()));
    let opts = RunOptions { save_packing, ..RunOptions::quiet(dir.to_path_buf()) };
    let job = scene.and_then(prepare).map(|mut j| {
        if let Some(st) = j.resolved.stages.get(stage).filter(|st| st.kind.is_sheared()) {
            let per_step = (st.strain_rate * j.resolved.dt).abs();
            if per_step > 0.0 {
                j.resolved.output_every = ((ROW_STRAIN / per_step).floor() as u64).clamp(1, j.resolved.output_every);
            }
        }
        j
    });
    let sigma = job.as_ref().ok().and_then(|j| j.resolved.stages.first()).map_or(0.0, |st| {
        if st.kind == StageKind::Triaxial {
            st.lateral_stress
        } else {
            st.stress
        }
    });
    let dt_fixed = job.as_ref().map_or(f64::NAN, |j| j.resolved.dt_over_dt_c);
    let adaptive = job.as_ref().is_ok_and(|j| j.resolved.params.time_step.is_adaptive());
    let (status, message, outcome) = match job.map_err(Into::into).and_then(|j| execute(j, &opts)) {
        Ok(o) => ("ok".to_string(), String::new(), Some(Box::new(o))),
        Err(f) => (f.error.status().to_string(), f.error.to_string(), f.outcome),
    };
    let (wall_s, steps) = outcome.as_ref().map_or((0.0, 0), |o| (o.summary.wall_s, o.summary.steps));
    let ShearCurve { points, max_ufr, last_dt_over_dt_crit: worst } =
        outcome.as_ref().map(|o| o.history.curve(stage, kind)).unwrap_or_default();
    // an adaptive step is placed at the mean Δt/Δt_c it took
    let mean = outcome.as_ref().and_then(|o| Some(o.summary.step.dt_mean? / o.summary.step.dt_paper));
    let dt_over_dt_c = mean.filter(|_| adaptive).unwrap_or(dt_fixed);
    let r = RunResult {
        measures: if status == "ok" { CurveMeasures::of(&points) } else { CurveMeasures::NONE },
        status,
        message,
        wall_s,
        steps,
        max_ufr,
        dt_over_dt_c,
        rigorous_over_paper: if worst > 0.0 { dt_over_dt_c / worst } else { f64::INFINITY },
        worst_dt_over_dt_crit: outcome.as_ref().map_or(f64::NAN, |o| o.summary.events.worst_dt_over_dt_crit),
        sigma,
    };
    // the record is what a later `advise --from` reads; a run that cannot keep it is measured
    // all the same
    if let Ok(text) = toml::to_string(&r) {
        let _ = std::fs::create_dir_all(dir).and_then(|()| std::fs::write(dir.join(RECORD), text));
    }
    r
}

fn unknown() -> f64 {
    f64::NAN
}

/// The record of a run in its directory.
pub const RECORD: &str = "run.toml";

/// Runs `tasks` on `threads` workers, the first of the list first; a task never started (after
/// a Ctrl-C) gives `None`.
pub fn parallel<T: Sync, R: Send>(tasks: &[T], threads: usize, f: impl Fn(&T) -> R + Sync) -> Vec<Option<R>> {
    let queue = Mutex::new((0..tasks.len()).rev().collect::<Vec<_>>());
    let results = Mutex::new((0..tasks.len()).map(|_| None).collect::<Vec<Option<R>>>());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                while let Some(k) =
                    queue.lock().ok().filter(|_| !STOP.load(Ordering::Relaxed)).and_then(|mut q| q.pop())
                {
                    let r = f(&tasks[k]);
                    if let Ok(mut v) = results.lock() {
                        v[k] = Some(r);
                    }
                }
            });
        }
    });
    results.into_inner().unwrap_or_default()
}

/// Why a replica's shear scene is not there.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Unprepared {
    /// the sweep was interrupted (Ctrl-C) before the replica was prepared
    #[error("not prepared (interrupted)")]
    Interrupted,
    /// the replica's preparation run failed
    #[error("preparation {status}: {message}")]
    Preparation {
        /// its status ([`crate::error::Error::status`])
        status: String,
        /// its error
        message: String,
    },
    /// the replica's shear scene could not be made
    #[error("{0}")]
    Scene(InputError),
}

/// The shear scenes of every replica, prepared: for each sample size of `samples`, K scenes
/// (or why a replica could not be prepared). The preparations run on `batch`, the larger
/// samples first.
pub fn prepare_replicas(
    base: &Scene,
    samples: &[f64],
    k: usize,
    out: &Path,
    batch: &dyn Batch,
) -> Vec<Vec<Result<Scene, Unprepared>>> {
    let tasks: Vec<(usize, usize)> = (0..samples.len()).flat_map(|s| (0..k).map(move |r| (s, r))).collect();
    // the larger samples first
    let mut order: Vec<usize> = (0..tasks.len()).collect();
    order.sort_by(|&a, &b| samples[tasks[b].0].total_cmp(&samples[tasks[a].0]));
    let ordered: Vec<(usize, usize)> = order.iter().map(|&i| tasks[i]).collect();
    let prep_dir = |s: usize, r: usize| out.join("prepared").join(format!("n{}-r{r}", samples[s]));
    let mut sets: Vec<Vec<Result<Scene, Unprepared>>> =
        samples.iter().map(|_| (0..k).map(|_| Err(Unprepared::Interrupted)).collect()).collect();
    // a replica with no preparation stage is sheared from its scene's own packing
    let mut preps: Vec<(usize, usize, Result<Scene, InputError>)> = Vec::new();
    for &(s, r) in &ordered {
        match replicas::preparation(base, r, samples[s]) {
            Some(prep) => preps.push((s, r, prep)),
            None => sets[s][r] = replicas::shear_scene(base, None, r, samples[s]).map_err(Unprepared::Scene),
        }
    }
    let (places, jobs): (Vec<(usize, usize)>, Vec<Job>) = preps
        .into_iter()
        .map(|(s, r, prep)| {
            let label = format!("prepared replica {r} (sample x {})", samples[s]);
            ((s, r), (prep, prep_dir(s, r), true, Some(label)))
        })
        .unzip();
    let runs = run_all(batch, jobs);
    for ((s, r), run) in places.into_iter().zip(runs) {
        sets[s][r] = match run {
            None => Err(Unprepared::Interrupted),
            Some(run) if run.status != "ok" => {
                Err(Unprepared::Preparation { status: run.status, message: run.message })
            }
            Some(_) => {
                let packing = replicas::prepared_packing(base, &prep_dir(s, r));
                replicas::shear_scene(base, Some(&packing), r, samples[s]).map_err(Unprepared::Scene)
            }
        };
    }
    sets
}

/// The shear of one replica (`shear`, or why it could not be prepared) with `setting`, into
/// `dir`, labelled `label`; `dt0` the scene's Δt/Δt_c ([`Setting::apply`]): the run to make,
/// or the failure to record without one.
pub fn replica_job(
    setting: &Setting,
    shear: &Result<Scene, Unprepared>,
    dt0: f64,
    dir: PathBuf,
    label: Option<String>,
) -> Result<Job, Box<RunResult>> {
    match shear {
        Ok(sc) => Ok((setting.apply(sc, dt0), dir, false, label)),
        Err(e) => Err(Box::new(RunResult { status: "failed".into(), ..RunResult::not_run(&e.to_string()) })),
    }
}

/// The shears of `jobs` (each [`replica_job`]) run on `batch`, in order; `None` for the ones
/// not run.
pub fn run_replicas(batch: &dyn Batch, jobs: Vec<Result<Job, Box<RunResult>>>) -> Vec<Option<RunResult>> {
    in_place(jobs, |jobs| run_all(batch, jobs))
}

/// The scene's Δt/Δt_c that budgets are scaled from.
pub fn scene_dt(base: &Scene) -> f64 {
    Setting::of_scene(base).step.budgeted_as()
}

/// Runs `configs` on the prepared replicas `sets` (indexed by sample size in `samples`),
/// every configuration on every replica, on `batch`, the longest first; the directory of
/// configuration c, replica k is `out/runs/KNOB-VALUE/rK`.
pub fn run_configs(
    base: &Scene,
    configs: &[Config],
    samples: &[f64],
    sets: &[Vec<Result<Scene, Unprepared>>],
    out: &Path,
    batch: &dyn Batch,
) -> Vec<Vec<RunResult>> {
    let dt0 = scene_dt(base);
    let k = sets.first().map_or(0, Vec::len);
    let mut tasks: Vec<(usize, usize, f64)> = Vec::new();
    for (c, cfg) in configs.iter().enumerate() {
        let dt = match cfg.setting.step {
            Step::Fixed(dt, _) => dt,
            Step::Adaptive(_) => dt0,
        };
        let cost = cfg.setting.sample * (dt0 / dt) / cfg.setting.rates;
        tasks.extend((0..k).map(|r| (c, r, cost)));
    }
    tasks.sort_by(|a, b| b.2.total_cmp(&a.2));
    let jobs = tasks
        .iter()
        .map(|&(c, r, _)| {
            let cfg = &configs[c];
            let s = samples.iter().position(|&x| x == cfg.setting.sample).unwrap_or(0);
            let label = format!("{} = {} replica {r}", cfg.knob, cfg.value);
            replica_job(&cfg.setting, &sets[s][r], dt0, run_dir(out, cfg, r), Some(label))
        })
        .collect();
    let done = run_replicas(batch, jobs);
    let mut res: Vec<Vec<RunResult>> =
        configs.iter().map(|_| (0..k).map(|_| RunResult::interrupted()).collect()).collect();
    for ((c, r, _), run) in tasks.into_iter().zip(done) {
        if let Some(run) = run {
            res[c][r] = run;
        }
    }
    res
}

/// Where replica `replica` of configuration `c` runs.
pub fn run_dir(out: &Path, c: &Config, replica: usize) -> PathBuf {
    out.join("runs").join(format!("{}-{}", c.knob, c.value)).join(format!("r{replica}"))
}
