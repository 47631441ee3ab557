//! Running a scene: the packing is made dimensionless, the kernel is picked for the scene's
//! precision, backend and size, and driven stage by stage; rows, checkpoints, the summary and
//! the chart are written as the run goes, so a failed run keeps everything it computed.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use dimdem_core::{
    dt_crit_paper_tilde, stability, AddError, Backend, Cell, Damping, Libm, Measures, Micromath, Number, Particle,
    Real, World,
};
use indicatif::{ProgressBar, ProgressStyle};

/// Set by the command line's Ctrl-C handler: every running simulation stops after its current
/// step, writes a checkpoint there and its outputs (status "interrupted …"), and returns.
pub static STOP: AtomicBool = AtomicBool::new(false);

use crate::checkpoint::{self, Header};
use crate::drive::{controlled, Action, Drive};
use crate::error::{Error, InputError};
use crate::output::{
    stress_path_chart, stress_strain_chart_with, History, Inputs, Row, Series, StageReport, Summary, Vtk, AXIAL, SHEAR,
};
use crate::packing::{generate, Packing};
use crate::resolve::{resolve, Door, Resolved};
use crate::scene::{Key, Math, ParticleSource, Precision, Scene, StageKind};
use crate::shim::Shim;

/// The largest overlap δ/min(R_i, R_j) accepted in a starting packing (10 %: a packing
/// stressed to σ̃ ≈ 1e-2 has overlaps of a few per cent; beyond that it is not a packing).
pub const MAX_INITIAL_OVERLAP: f64 = 0.1;

/// The largest cell side of a packing file, in sphere diameters (2·R_max).
pub const MAX_CELL_DIAMETERS: f64 = 1e6;

/// How far outside its cell a sphere of a packing file may lie (in cell sides; positions are
/// wrapped into the cell, and beyond this the wrapped position has lost its precision).
pub const MAX_CELLS_AWAY: f64 = 1e3;

/// Particle capacities the host is compiled for; the pair capacity is 8 per particle.
pub const CAPACITIES: [usize; 4] = [1024, 8192, 32768, 131072];

/// Pair slots per particle slot.
pub const PAIRS_PER_PARTICLE: usize = 8;

/// Options of `dimdem run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// output directory
    pub out: PathBuf,
    /// draw a progress bar on stderr
    pub progress: bool,
    /// write a checkpoint every K steps
    pub checkpoint_every: Option<u64>,
    /// print the kernel's warnings (stability margin, heuristic unsafe) on stderr
    pub warnings: bool,
    /// how many of the run's newest checkpoints are kept (older ones are removed)
    pub keep_checkpoints: usize,
    /// when stderr is not a terminal, the interval between progress lines
    pub progress_every: std::time::Duration,
    /// VTK snapshots every K steps (overrides the scene's `[output] vtk_every`)
    pub vtk_every: Option<u64>,
    /// VTK positions continuous across the periodic boundary (else wrapped into the cell)
    pub vtk_unwrapped: bool,
    /// write the packing at the end of every stage (`packing-stageK.csv`, `.txt`)
    pub save_packing: bool,
}

impl RunOptions {
    /// Options for a run into `out` with no checkpoints and nothing printed (sweeps, tests).
    pub fn quiet(out: PathBuf) -> Self {
        Self {
            out,
            progress: false,
            checkpoint_every: None,
            warnings: false,
            keep_checkpoints: 1,
            progress_every: PROGRESS_EVERY,
            vtk_every: None,
            vtk_unwrapped: false,
            save_packing: false,
        }
    }
}

/// A scene resolved with its particles, ready to run (or to continue from a checkpoint).
#[derive(Debug, Clone)]
pub struct Job {
    /// the scene as written
    pub scene: Scene,
    /// what the run uses, dimensionless
    pub resolved: Resolved,
    /// particles (dimensionless; empty when resuming: they are in the checkpoint)
    pub particles: Vec<Particle>,
    /// cell (L0) when the run started
    pub cell: [f64; 3],
    /// the cell matrix (L0) when the run started from a packing of a sheared cell
    pub matrix: Option<dimdem_core::Mat3>,
    /// checkpoint to continue from
    pub resume: Option<Resume>,
}

/// What a run continues from: a checkpoint's header and kernel state, and the history rows
/// written before it (from the `history.csv` beside the checkpoint, checked against the
/// checkpoint's digest of them).
#[derive(Debug, Clone)]
pub struct Resume {
    /// the host's side of the checkpoint
    pub header: Header,
    /// the kernel's state
    pub words: Vec<u64>,
    /// the history text up to the checkpoint
    pub history: String,
    /// the directory of the checkpoint (its run's outputs)
    pub dir: PathBuf,
}

/// How a run ended when it did not end well: the error, and the summary of what was computed
/// when the run had started (its outputs are on disk).
#[derive(Debug)]
pub struct Failure {
    /// why
    pub error: Error,
    /// the summary written, when the run got as far as stepping
    pub summary: Option<Box<Summary>>,
}

impl<E: Into<Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Self { error: e.into(), summary: None }
    }
}

/// The particles of a scene (generated, or read and scaled), made dimensionless, and the
/// scene resolved for them: the fresh path of every run.
pub fn prepare(scene: Scene) -> Result<Job, InputError> {
    let key = |k| Key::of("particles", k);
    let largest = CAPACITIES[CAPACITIES.len() - 1];
    let (door, packing) = match &scene.particles {
        ParticleSource::Generate { count, distribution, seed, solid_fraction } => {
            if *count > largest {
                return Err(scene.error(key("count"), format!("= {count}: exceeds the largest capacity {largest}")));
            }
            let door = Door::new(&scene, distribution.r_min())?;
            let dist = distribution.scaled(door.length_factor());
            let p = generate(*count, &dist, *solid_fraction, *seed, scene.numerics.skin)
                .map_err(|e| scene.error(key("count"), e))?;
            (door, p)
        }
        ParticleSource::File { path, cell, scale } => {
            let full = if path.is_absolute() { path.clone() } else { scene.dir.join(path) };
            let name = full.display().to_string();
            let mut p = Packing::read(&full)?;
            if p.particles.len() > largest {
                return Err(InputError::at(
                    &name,
                    None,
                    None,
                    format!("{} spheres exceed the largest capacity {largest}", p.particles.len()),
                ));
            }
            match (p.cell, cell) {
                (Some(_), Some(_)) => {
                    return Err(scene.error(
                        key("cell"),
                        format!("cannot be combined with a packing that states its own `# cell` line ({name})"),
                    ))
                }
                (None, Some(c)) => p.cell = Some(*c),
                _ => {}
            }
            let Some(h) = p.cell else {
                return Err(InputError::at(
                    &name,
                    None,
                    None,
                    format!(
                        "the packing states no `# cell LX LY LZ` line: give `cell = [lx, ly, lz]` in [particles] of {}",
                        scene.source
                    ),
                ));
            };
            // sizes a granular sample cannot mean, refused before anything is built from them
            let r_max = p.r_max();
            if let Some(k) = (0..3).find(|&k| h[k] > MAX_CELL_DIAMETERS * 2.0 * r_max) {
                let msg = format!(
                    "the cell's side {} = {} is more than {} sphere diameters (2·R_max = {}): no granular sample needs it",
                    ["x", "y", "z"][k],
                    Number(h[k]),
                    Number(MAX_CELL_DIAMETERS),
                    Number(2.0 * r_max)
                );
                return Err(InputError::at(&name, None, None, msg));
            }
            for (i, q) in p.particles.iter().enumerate() {
                if let Some(k) = (0..3).find(|&k| q.position[k].abs() > MAX_CELLS_AWAY * h[k]) {
                    let msg = format!(
                        "sphere {} (from 1): {} = {} lies more than {} cells outside the cell (side {})",
                        i + 1,
                        ["x", "y", "z"][k],
                        Number(q.position[k]),
                        Number(MAX_CELLS_AWAY),
                        Number(h[k])
                    );
                    return Err(InputError::at(&name, None, None, msg));
                }
            }
            if let Some((r, i, j)) = p.max_overlap_ratio() {
                if r > MAX_INITIAL_OVERLAP {
                    return Err(InputError::at(&name, None, None, format!(
                        "spheres {} and {} (rows of the file, from 1) overlap by {:.3} of the smaller radius: at most {MAX_INITIAL_OVERLAP} is accepted",
                        i + 1,
                        j + 1,
                        r
                    )));
                }
            }
            let ratio = p.r_max() / p.r_min();
            if ratio > dimdem_core::MAX_SIZE_RATIO {
                return Err(InputError::at(
                    &name,
                    None,
                    None,
                    format!(
                        "size ratio R_max/R_min = {} exceeds the supported {}",
                        Number(ratio),
                        dimdem_core::MAX_SIZE_RATIO
                    ),
                ));
            }
            if *scale != 1.0 {
                p = p.scaled(*scale);
                for q in &mut p.particles {
                    q.velocity = q.velocity.map(|v| v * scale);
                }
            }
            let door = Door::new(&scene, p.r_min())?;
            let mut d = p.scaled(door.length_factor());
            for q in &mut d.particles {
                q.velocity = q.velocity.map(|v| door.velocity(v));
            }
            (door, d)
        }
    };
    let r_min = packing.r_min();
    let resolved = resolve(&scene, door, r_min)?;
    let cell = packing.cell.unwrap_or([1.0; 3]);
    Ok(Job { scene, resolved, particles: packing.particles, cell, matrix: packing.matrix, resume: None })
}

/// The job that continues the run a checkpoint was written by: its scene, resolved with the
/// same inputs as when the run started (the file's R_min, stored in the checkpoint, and the
/// particles' R̃_min, in its state), so the continuation is the same, bit for bit.
pub fn resume(path: &Path) -> Result<Job, InputError> {
    let (header, words) = checkpoint::read(path)?;
    let history = checkpoint::history_before(path, &header)?;
    let dir = PathBuf::from(&header.scene_dir);
    let scene = Scene::parse_text(&header.scene_text, &header.scene_source, dir, header.scene_derived)?;
    let door = Door::new(&scene, header.source_r_min)?;
    let resolved = resolve(&scene, door, header.r_min)?;
    let cell = header.cell;
    let dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let resume = Some(Resume { header, words, history, dir });
    Ok(Job { scene, resolved, particles: Vec::new(), cell, matrix: None, resume })
}

/// Runs a job to the end (in a thread of its own; the world is on the heap).
pub fn execute(job: Job, opts: &RunOptions) -> Result<Summary, Failure> {
    match (job.resolved.precision, job.resolved.math) {
        (Precision::F64, Math::Libm) => by_size::<f64, Libm>(job, opts),
        (Precision::F32, Math::Libm) => by_size::<f32, Libm>(job, opts),
        (Precision::F32, Math::Micromath) => by_size::<f32, Micromath>(job, opts),
        // the scene's checks refuse it; a typed error all the same
        (Precision::F64, Math::Micromath) => {
            Err(InputError::new("math = \"micromath\" needs precision = \"f32\"").into())
        }
    }
}

fn by_size<R: Real, B: Backend<R>>(job: Job, opts: &RunOptions) -> Result<Summary, Failure> {
    let n = job.resume.as_ref().map_or(job.particles.len(), |r| r.header.count);
    const C: [usize; 4] = CAPACITIES;
    if n <= C[0] {
        with_rolling::<R, { C[0] }, { C[0] * PAIRS_PER_PARTICLE }, B>(job, opts)
    } else if n <= C[1] {
        with_rolling::<R, { C[1] }, { C[1] * PAIRS_PER_PARTICLE }, B>(job, opts)
    } else if n <= C[2] {
        with_rolling::<R, { C[2] }, { C[2] * PAIRS_PER_PARTICLE }, B>(job, opts)
    } else if n <= C[3] {
        with_rolling::<R, { C[3] }, { C[3] * PAIRS_PER_PARTICLE }, B>(job, opts)
    } else {
        let msg = format!("{n} particles exceed the largest capacity {}", C[3]);
        Err(InputError::at(&job.resolved.source, None, None, msg).into())
    }
}

/// A world with room for the pairs' rolling histories only when the material has rolling
/// resistance (`PR` = `P`; otherwise nothing is stored for it).
fn with_rolling<R: Real, const N: usize, const P: usize, B: Backend<R>>(
    job: Job,
    opts: &RunOptions,
) -> Result<Summary, Failure> {
    if job.resolved.params.material.has_rolling_resistance() {
        on_thread::<R, N, P, B, P>(job, opts)
    } else {
        on_thread::<R, N, P, B, 0>(job, opts)
    }
}

fn on_thread<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    job: Job,
    opts: &RunOptions,
) -> Result<Summary, Failure> {
    // The world is built in place on the heap (`simulate`), so the run needs no large stack:
    // the thread only keeps the driver's modest frames off the caller's stack.
    let opts = opts.clone();
    std::thread::Builder::new()
        .name("dimdem-run".into())
        .stack_size(RUN_STACK)
        .spawn(move || simulate::<R, N, P, B, PR>(job, &opts))
        .map_err(|e| Failure::from(InputError::new(format!("cannot start the run thread: {e}"))))?
        .join()
        .unwrap_or_else(|_| Err(InputError::new("the run thread panicked").into()))
}

/// How often a run whose stderr is not a terminal prints a progress line, by default.
pub const PROGRESS_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

/// Stack of the run thread: the same whatever the capacity (the world lives on the heap).
pub const RUN_STACK: usize = 1 << 20;

fn inputs(job: &Job, count: usize, r_max: f64, alpha: f64) -> Inputs {
    let r = &job.resolved;
    let p = &r.params;
    let stages: Vec<serde_json::Value> =
        r.stages.iter().map(|st| serde_json::to_value(st).unwrap_or_default()).collect();
    let dimensionless = serde_json::json!({
        "count": count,
        "radius_min": r.r_min,
        "radius_max": r_max,
        "cell": job.cell,
        "poisson": p.material.poisson,
        "friction": p.material.friction,
        "rolling_friction": p.material.rolling_friction,
        "damping_ratio": job.scene.numerics.damping_ratio,
        "damp_rotations": p.damp_rotations,
        "alpha": alpha,
        "dt": r.dt,
        "dt_over_dt_c": r.dt_over_dt_c,
        "dt_c": dt_crit_paper_tilde(r.r_min),
        "stability": p.policy.name(),
        "precision": r.precision.name(),
        "math": r.math.name(),
        "skin": p.skin,
        "stages": stages,
    });
    let physical = r.door.scales.map(|sc| {
        let st: Vec<serde_json::Value> = r
            .stages
            .iter()
            .map(|st| {
                serde_json::json!({
                    "kind": st.kind.name(),
                    "stress_pa": sc.stress_si(st.stress).0,
                    "lateral_stress_pa": sc.stress_si(st.lateral_stress).0,
                    "strain_rate_per_s": sc.rate_si(st.strain_rate).0,
                    "until_axial_strain": st.until_axial_strain,
                })
            })
            .collect();
        serde_json::json!({
            "density_kg_m3": sc.density().0,
            "youngs_modulus_pa": sc.youngs_modulus().0,
            "l0_m": sc.l0().0,
            "t0_s": sc.t0().0,
            "radius_min_m": sc.length_si(r.r_min).0,
            "radius_max_m": sc.length_si(r_max).0,
            "cell_m": job.cell.map(|x| sc.length_si(x).0),
            "dt_s": sc.time_si(r.dt).0,
            "dt_c_s": sc.time_si(dt_crit_paper_tilde(r.r_min)).0,
            "alpha_per_s": sc.rate_si(alpha).0,
            "stages": st,
        })
    });
    Inputs { dimensionless, physical }
}

/// Writes the world's spheres as `packing-stageK.csv` (dimdem CSV with `# cell`, positions,
/// radii and velocities) and `packing-stageK.txt` (Yade's text: `x y z r`, and a `# cell`
/// comment), in the scene's units (m and m/s for an SI scene), so that a prepared sample can
/// start another scene, here or in another code. Tangential contact histories are not part of
/// a packing: a frictional sample read back starts with none.
fn save_packing<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    out: &Path,
    stage: usize,
    w: &World<R, N, P, B, PR>,
    door: &Door,
) -> Result<(), Error> {
    let (length, velocity) = match door.scales {
        None => (1.0, 1.0),
        Some(s) => (s.l0().0, s.velocity_unit().0),
    };
    let particles: Vec<Particle> = (0..w.len())
        .filter_map(|i| w.particle(i))
        .map(|p| Particle {
            position: p.position.map(|x| x * length),
            radius: p.radius * length,
            velocity: p.velocity.map(|v| v * velocity),
            spin: p.spin,
        })
        .collect();
    let (cell, matrix) = cell_of(w, length);
    let packing = Packing { cell: Some(cell), matrix, particles };
    let csv = out.join(format!("packing-stage{stage}.csv"));
    std::fs::write(&csv, crate::packing::write_csv(&packing)).map_err(|e| Error::io(&csv, e))?;
    // Yade's text packing knows boxes only: a sheared cell's packing is in the CSV
    if matrix.is_some() {
        return Ok(());
    }
    let txt = out.join(format!("packing-stage{stage}.txt"));
    std::fs::write(&txt, crate::packing::write_yade(&packing)).map_err(|e| Error::io(&txt, e))
}

/// The cell of a packing written from `w` with lengths times `length`: the sides, and the
/// matrix when the cell is not a box.
fn cell_of<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    w: &World<R, N, P, B, PR>,
    length: f64,
) -> ([f64; 3], Option<dimdem_core::Mat3>) {
    let c = w.cell();
    let matrix = (!dimdem_core::mat3::is_diagonal(&c.h)).then(|| c.h.map(|r| r.map(|x| x * length)));
    (c.sides().map(|x| x * length), matrix)
}

/// The peak of the shear stages so far: the q/p of largest magnitude, with its sign (an
/// extension stage peaks at a negative q/p), and the ε_a where it was.
fn larger_peak(peak: Option<[f64; 2]>, q_over_p: f64, eps_a: f64) -> [f64; 2] {
    match peak {
        Some(p) if p[0].abs() >= q_over_p.abs() => p,
        _ => [q_over_p, eps_a],
    }
}

fn report(kind: StageKind, steps: u64, status: &str, m: &Measures) -> StageReport {
    StageReport {
        kind: kind.name().into(),
        steps,
        status: status.into(),
        p: m.p,
        q_over_p: m.q_over_p,
        ufr: m.ufr,
        eps_a: m.eps_a,
        eps_v: m.eps_v,
        solid_fraction: m.solid_fraction,
    }
}

fn measures_json(m: &Measures) -> serde_json::Value {
    let f = |x: f64| {
        if x.is_finite() {
            serde_json::json!(x)
        } else {
            serde_json::Value::Null
        }
    };
    serde_json::json!({
        "step": m.step, "t": m.time, "stress": m.stress, "p": m.p, "q": m.q, "q_over_p": m.q_over_p,
        "strain": m.strain, "eps_a": m.eps_a, "eps_v": m.eps_v, "ufr": m.ufr, "z": m.z, "z_mech": m.z_mech,
        "contacts": m.contacts, "sliding": m.sliding, "solid_fraction": m.solid_fraction, "cell": m.cell,
        "rates": m.rates, "ke": m.kinetic, "elastic": m.elastic, "boundary_work": m.boundary_work,
        "damping_loss": m.damping_loss, "friction_loss": m.friction_loss, "mindlin_loss": m.mindlin_loss,
        "rolling_loss": m.rolling_loss,
        "dt": m.dt, "dt_crit_paper": m.dt_crit_paper, "dt_crit_rigorous": f(m.dt_crit_rigorous), "pairs": m.pairs,
    })
}

fn simulate<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    job: Job,
    opts: &RunOptions,
) -> Result<Summary, Failure> {
    let res = &job.resolved;
    let src = &res.source;
    // an output directory that cannot be made is bad input, found before any step
    std::fs::create_dir_all(&opts.out).map_err(|e| crate::error::cannot_write(&opts.out, e))?;
    // built in place on the heap: no world-sized value on the stack, whatever the capacity
    let mut slot = Box::<World<R, N, P, B, PR>>::new_uninit();
    let cell = match job.matrix {
        Some(m) => Cell::from_matrix(m),
        None => Cell::new(job.cell),
    }
    .map_err(|e| InputError::at(src, None, None, e))?;
    let w =
        World::new_in_place_with_cell(&mut slot, res.params, cell).map_err(|e| InputError::at(src, None, None, e))?;
    for (i, q) in job.particles.iter().enumerate() {
        match w.add_particle(*q) {
            Ok(_) => {}
            Err(AddError::Full(e)) => {
                let msg = format!("particle {}: capacity {} reached", i + 1, e.capacity);
                return Err(InputError::at(src, None, None, msg).into());
            }
            Err(e) => return Err(InputError::at(src, None, None, format!("particle {}: {e}", i + 1)).into()),
        }
    }
    let (mut stage0, mut stage_start, mut peak, mut wall0, mut done): (
        usize,
        u64,
        Option<[f64; 2]>,
        f64,
        Vec<StageReport>,
    ) = (0, 0, None, 0.0, Vec::new());
    let mut previous_history = None;
    let mut shim = Shim::default();
    let mut drive = Drive::default();
    if let Some(Resume { header: h, words, history, .. }) = &job.resume {
        w.load(words).map_err(|e| InputError::new(format!("checkpoint does not fit this scene's kernel: {e}")))?;
        stage0 = h.stage;
        stage_start = h.stage_start;
        peak = h.peak;
        wall0 = h.wall_s;
        done = h.stages_done.clone();
        previous_history = Some(history.clone());
        shim.counts = h.events.clone();
        drive = h.drive;
    } else {
        w.prepare().map_err(|e| InputError::at(src, None, None, e))?;
        // refused before any step: the policy's bound at the starting contacts
        if let Err(e) = stability::check(res.params.policy, w.dt(), w.dt_crit_paper(), w.omega_bound()) {
            return Err(InputError::at(src, None, None, format!("refused before any step: {e}")).into());
        }
    }
    // the kernel resolved the step from the same particles as the scene was: the same number
    let adaptive = res.params.time_step.is_adaptive();
    if (!adaptive && w.dt().to_bits() != res.dt.to_bits()) || w.r_min().to_bits() != res.r_min.to_bits() {
        let msg = format!(
            "the kernel's step {} (R_min {}) is not the scene's {} (R_min {})",
            Number(w.dt()),
            Number(w.r_min()),
            Number(res.dt),
            Number(res.r_min)
        );
        return Err(InputError::at(src, None, None, msg).into());
    }
    let dt = res.dt;
    if opts.warnings {
        for msg in &res.warnings {
            eprintln!("warning: {src}: {msg}");
        }
    }
    let inputs = inputs(&job, w.len(), w.r_max(), w.alpha());
    // on a terminal a progress bar; in a log, a line every few seconds
    let log_progress = opts.progress && !std::io::stderr().is_terminal();
    let mut last_line = Instant::now();
    let hist_path = opts.out.join("history.csv");
    let mut history = History::create(&hist_path, previous_history.as_deref()).map_err(|e| Error::io(&hist_path, e))?;
    let vtk_every = opts.vtk_every.or(job.scene.numerics.vtk_every);
    let t0_s = res.door.scales.map(|s| s.t0().0);
    let vtk_state = job.resume.as_ref().and_then(|r| r.header.vtk.clone());
    let mut vtk = match vtk_every {
        Some(_) => Some(
            Vtk::create(&opts.out, opts.vtk_unwrapped, t0_s, vtk_state)
                .map_err(|e| Error::io(opts.out.join("vtk"), e))?,
        ),
        None => None,
    };
    // a run resumed into another directory takes the snapshots written before its checkpoint
    if let (Some(v), Some(r)) = (&vtk, &job.resume) {
        v.adopt(&r.dir).map_err(|e| Error::io(r.dir.join("vtk"), e))?;
    }
    let started = Instant::now();
    let kernel = format!("{}/{}", R::NAME, B::NAME);
    let mut status: Result<(), Error> = Ok(());
    let mut stage_reports = done;
    let mut written = std::collections::VecDeque::new();

    'stages: for (si, st) in res.stages.iter().enumerate().skip(stage0) {
        let resuming_here = job.resume.is_some() && si == stage0;
        if !resuming_here {
            drive = Drive::starting_at(w.time());
            let damping = Damping::Ratio(st.damping_ratio);
            if let Err(e) = w.set_control(st.control()).and_then(|()| w.set_damping(damping, res.params.damp_rotations))
            {
                status =
                    Err(InputError::at(src, None, None, format!("stage {} ({}): {e}", si + 1, st.kind.name())).into());
                break;
            }
            w.reset_strain_reference();
            stage_start = w.steps();
            if let Err(e) = history.push(Row::of(si, st, &drive, w.measure())) {
                status = Err(Error::io(&hist_path, e));
                break;
            }
            if let Some(v) = &mut vtk {
                v.stage_started(w);
            }
        }
        let pb = if opts.progress && !log_progress {
            let pb = if st.cyclic.is_none() && (st.kind.is_shear() || st.kind == StageKind::SimpleShear) {
                let steps = (st.until_axial_strain / (st.strain_rate * dt)).abs().ceil() as u64;
                ProgressBar::new(steps)
            } else if st.kind == StageKind::Deformation {
                let steps = (st.duration / dt).ceil() as u64;
                ProgressBar::new(steps)
            } else {
                ProgressBar::new_spinner()
            };
            pb.set_style(
                ProgressStyle::with_template("{spinner} stage {prefix} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            pb.set_prefix(format!("{} {}", si + 1, st.kind.name()));
            pb
        } else {
            ProgressBar::hidden()
        };
        let check_every = res.output_every.min(10);
        let (stage_clock, clock_step) = (Instant::now(), w.steps());
        let (stage_no, kind) = (si + 1, st.kind.name());
        let outcome: Result<(), Error> = 'steps: loop {
            let k = w.steps() - stage_start;
            // stage end conditions
            if st.kind.is_shear() || matches!(st.kind, StageKind::SimpleShear | StageKind::Deformation) {
                match drive.update(st, w.stress_now(), w.cell(), w.time()) {
                    Action::Done => break Ok(()),
                    Action::Reverse => {
                        if let Err(e) = w.adjust_control(st.control_in(drive.direction)) {
                            break Err(
                                InputError::at(src, None, None, format!("stage {stage_no} ({kind}): {e}")).into()
                            );
                        }
                    }
                    Action::Continue => {}
                }
            } else if k > 0 && k % check_every == 0 {
                let m = w.measure();
                let stress_ok = st.kind != StageKind::Isotropic
                    || (0..3).all(|a| (m.stress[a][a] - st.stress).abs() <= 0.01 * st.stress);
                if stress_ok && st.ufr_below.is_some_and(|u| m.ufr < u) {
                    break Ok(());
                }
            }
            if k >= st.max_steps {
                if st.kind == StageKind::Relax && st.ufr_below.is_none() {
                    break Ok(());
                }
                let m = w.measure();
                let what = match st.kind {
                    StageKind::Isotropic => format!(
                        "the servo did not reach stress {} with UFR < {} within max_steps = {} (p = {:.5e}, UFR = {:.4})",
                        Number(st.stress),
                        Number(st.ufr_below.unwrap_or(0.01)),
                        st.max_steps,
                        m.p,
                        m.ufr
                    ),
                    StageKind::Relax => format!("UFR did not fall below {} within max_steps = {} (UFR = {:.4})", Number(st.ufr_below.unwrap_or(0.0)), st.max_steps, m.ufr),
                    StageKind::Deformation => format!("duration {} T0 not reached within max_steps = {}", Number(st.duration), st.max_steps),
                    _ if st.cyclic.is_some() => format!("{} cycles not completed within max_steps = {} ({} done)", st.cyclic.map_or(0, |c| c.cycles), st.max_steps, drive.cycles_done),
                    StageKind::SimpleShear => format!("shear strain {} not reached within max_steps = {} (gamma = {:.5})", Number(st.until_axial_strain), st.max_steps, controlled(st, w.stress_now(), w.cell()).0),
                    _ => format!("axial strain {} not reached within max_steps = {} (eps_a = {:.5})", Number(st.until_axial_strain), st.max_steps, m.eps_a),
                };
                break Err(Error::Budget { stage: stage_no, kind, step: w.steps(), what });
            }
            if let Err(error) = w.step_with(&mut shim) {
                break Err(Error::Step { stage: stage_no, kind, step: w.steps(), error });
            }
            shim.margin(w.dt_over_dt_crit());
            shim.step_taken(w.dt_prev());
            if log_progress && last_line.elapsed() >= opts.progress_every {
                let per_s = (w.steps() - clock_step) as f64 / stage_clock.elapsed().as_secs_f64().max(1e-9);
                let m = w.measure();
                eprintln!(
                    "progress: stage {stage_no} ({kind}) step {} ({} in the stage, {per_s:.0} steps/s): eps_a = {:.5}, p = {:.4e}, q/p = {:.4}, ufr = {:.4}",
                    w.steps(),
                    w.steps() - stage_start,
                    m.eps_a,
                    m.p,
                    m.q_over_p,
                    m.ufr
                );
                last_line = Instant::now();
            }
            for msg in shim.messages.drain(..) {
                if opts.warnings {
                    pb.suspend(|| eprintln!("{msg}"));
                }
            }
            let step = w.steps();
            if step % res.output_every == 0 {
                let m = w.measure();
                if st.kind.is_shear() {
                    peak = Some(larger_peak(peak, m.q_over_p, m.eps_a));
                }
                if let Err(e) = history.push(Row::of(si, st, &drive, m)) {
                    break Err(Error::io(&hist_path, e));
                }
                pb.set_position(step - stage_start);
                pb.set_message(format!("p={:.4e} q/p={:.4} eps_a={:.4} ufr={:.4}", m.p, m.q_over_p, m.eps_a, m.ufr));
            }
            if let (Some(v), Some(k)) = (&mut vtk, vtk_every) {
                if step % k == 0 {
                    if let Err(e) = v.snapshot(w) {
                        break Err(Error::io(opts.out.join("vtk"), e));
                    }
                }
            }
            let stop = STOP.load(Ordering::Relaxed);
            if stop || opts.checkpoint_every.is_some_and(|kc| step % kc == 0) {
                let hdr = Header {
                    scene_text: job.scene.text.clone(),
                    scene_source: job.scene.source.clone(),
                    scene_dir: job.scene.dir.display().to_string(),
                    scene_derived: job.scene.derived,
                    source_r_min: res.door.source_r_min,
                    r_min: res.r_min,
                    count: w.len(),
                    cell: job.cell,
                    stage: si,
                    stage_start,
                    peak,
                    wall_s: wall0 + started.elapsed().as_secs_f64(),
                    history_len: history.text.len() as u64,
                    history_digest: checkpoint::digest(history.text.as_bytes()),
                    stages_done: stage_reports.clone(),
                    events: shim.counts.clone(),
                    vtk: vtk.as_ref().map(|v| v.state.clone()),
                    drive,
                };
                let mut buf = vec![0u64; w.state_words()];
                let path = opts.out.join(format!("checkpoint-{step:09}.bin"));
                if w.save(&mut buf).is_none() {
                    break Err(Error::io(&path, std::io::Error::other("the state did not fit its own size")));
                }
                if let Err(e) = checkpoint::write(&path, &hdr, &buf) {
                    break Err(Error::io(&path, e));
                }
                // only the newest `keep_checkpoints` of this run stay
                written.push_back(path.clone());
                while written.len() > opts.keep_checkpoints.max(1) {
                    if let Some(old) = written.pop_front() {
                        if let Err(e) = std::fs::remove_file(&old) {
                            break 'steps Err(Error::io(&old, e));
                        }
                    }
                }
                if stop {
                    let resume = format!("dimdem run --resume {} --out {}", path.display(), opts.out.display());
                    break Err(Error::Interrupted { checkpoint: path, resume });
                }
            }
        };
        pb.finish_and_clear();
        let m = w.measure();
        if st.kind.is_shear() {
            peak = Some(larger_peak(peak, m.q_over_p, m.eps_a));
        }
        if history.points.last().is_none_or(|r| r.step != m.step) && w.steps() != stage_start {
            let _ = history.push(Row::of(si, st, &drive, m));
        }
        // the end of every stage: a snapshot and, when asked, the packing
        if let Some(v) = &mut vtk {
            if v.state.snapshots.last().is_none_or(|s| s.0 != w.steps()) {
                if let Err(e) = v.snapshot(w) {
                    status = Err(Error::io(opts.out.join("vtk"), e));
                    break 'stages;
                }
            }
        }
        if opts.save_packing && outcome.is_ok() {
            if let Err(e) = save_packing(&opts.out, si + 1, w, &res.door) {
                status = Err(e);
                break 'stages;
            }
        }
        let steps = w.steps() - stage_start;
        match outcome {
            Ok(()) => stage_reports.push(report(st.kind, steps, "ok", &m)),
            Err(e) => {
                stage_reports.push(report(st.kind, steps, e.status(), &m));
                status = Err(e);
                break 'stages;
            }
        }
    }

    let m = w.measure();
    let c = &shim.counts;
    let paper_03 = 0.3 * w.dt_crit_paper();
    let step_stats = serde_json::json!({
        "time_step": match res.params.time_step {
            dimdem_core::TimeStep::Adaptive { safety } => serde_json::json!({ "kind": "adaptive", "safety": safety }),
            _ => serde_json::json!({ "kind": "fixed", "dt_over_dt_c": res.dt_over_dt_c }),
        },
        "dt_min": c.dt_min,
        "dt_mean": if w.steps() > 0 { Some(w.time() / w.steps() as f64) } else { None },
        "dt_max": c.dt_max,
        "dt_paper": w.dt_crit_paper(),
        "steps_at_0_3_dt_c": (w.time() / paper_03).ceil(),
    });
    let summary = Summary {
        scene: src.clone(),
        status: status.as_ref().map_or_else(|e| e.status(), |()| "ok").into(),
        error: status.as_ref().err().map(ToString::to_string),
        steps: w.steps(),
        wall_s: wall0 + started.elapsed().as_secs_f64(),
        dt_over_dt_c: res.dt_over_dt_c,
        dt,
        dt_c: w.dt_crit_paper(),
        peak_q_over_p: peak.map(|p| p[0]),
        eps_a_at_peak: peak.map(|p| p[1]),
        kernel,
        capacity: [N, P],
        inputs,
        gradation: {
            let to_scene = 2.0 / res.door.length_factor();
            let d: Vec<f64> = (0..w.len()).filter_map(|i| w.particle(i)).map(|q| q.radius * to_scene).collect();
            crate::packing::Characteristic::of(&d)
        },
        step: step_stats,
        warnings: res.warnings.clone(),
        stages: stage_reports,
        events: shim.to_json(),
        final_state: measures_json(&m),
    };
    let spath = opts.out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    std::fs::write(&spath, text).map_err(|e| Error::io(&spath, e))?;
    // chart: every axial shear stage's rows (q/p against eps_a) or, with none, every simple
    // shear stage's (tau/sigma_n against gamma), or the whole history
    let mut series = Vec::new();
    let simple = !res.stages.iter().any(|st| st.kind.is_shear());
    for (si, st) in res.stages.iter().enumerate() {
        let charted = if simple { st.kind == StageKind::SimpleShear } else { st.kind.is_shear() };
        if !charted {
            continue;
        }
        let pts: Vec<(f64, f64, f64)> = history
            .points
            .iter()
            .filter(|r| r.stage == si)
            .map(|r| if simple { (r.gamma, r.tau_over_sigma_n, r.eps_v) } else { (r.eps_a, r.q_over_p, r.eps_v) })
            .collect();
        if !pts.is_empty() {
            series.push(Series { label: format!("stage {} {}", si + 1, st.kind.name()), points: pts });
        }
    }
    let axes = if simple && !series.is_empty() { SHEAR } else { AXIAL };
    if series.is_empty() {
        // no shear stage: chart the whole history against step-wise eps_a anyway
        series.push(Series {
            label: "all stages".into(),
            points: history.points.iter().map(|r| (r.eps_a, r.q_over_p, r.eps_v)).collect(),
        });
    }
    // the stress path of every stage
    let path_series: Vec<(String, Vec<(f64, f64)>)> = res
        .stages
        .iter()
        .enumerate()
        .map(|(si, st)| {
            let pts = history.points.iter().filter(|r| r.stage == si).map(|r| (r.p, r.q)).collect();
            (format!("stage {} {}", si + 1, st.kind.name()), pts)
        })
        .filter(|(_, pts): &(String, Vec<(f64, f64)>)| !pts.is_empty())
        .collect();
    // the final state as a packing (dimensionless: lengths in L0, velocities in L0/T0), so a
    // run can start from where this one ended
    let (cell, matrix) = cell_of(w, 1.0);
    let final_packing =
        Packing { cell: Some(cell), matrix, particles: (0..w.len()).filter_map(|i| w.particle(i)).collect() };
    let ppath = opts.out.join("final_packing.csv");
    std::fs::write(&ppath, crate::packing::write_csv(&final_packing)).map_err(|e| Error::io(&ppath, e))?;
    let cpath = opts.out.join("stress_strain.svg");
    if let Err(e) = stress_strain_chart_with(&cpath, &format!("dimdem: {src}"), &series, axes) {
        eprintln!("warning: {}: chart not written: {e}", cpath.display());
    }
    let qpath = opts.out.join("stress_path.svg");
    if let Err(e) = stress_path_chart(&qpath, &format!("dimdem: {src}: stress path"), &path_series) {
        eprintln!("warning: {}: chart not written: {e}", qpath.display());
    }
    match status {
        Ok(()) => Ok(summary),
        Err(error) => Err(Failure { error, summary: Some(Box::new(summary)) }),
    }
}
