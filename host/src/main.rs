//! The `dimdem` command line.
#![forbid(unsafe_code)]
#![allow(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

/// `println!` that does not panic when stdout is closed (`dimdem bench | head -2`): the lines
/// that cannot be written are dropped and the command goes on, so that files it writes and its
/// exit code are not lost to a closed pipe.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use dimdem::error::{Error, InputError};
use dimdem::packing::{generate, write_csv, Distribution, DistributionKeys};
use dimdem::run::{execute, prepare, resume, Failure, Job, RunOptions, KEEP_CHECKPOINTS};
use dimdem::scale::{curve_difference, report, scale_scene, Technique};
use dimdem::scene::Scene;
use dimdem::units::{compute, text, UnitsInput};

/// Discrete element method in the dimensionless form of Yousefi & Ng (2017).
#[derive(Debug, Parser)]
#[command(name = "dimdem", version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Run a scene (the built-in default scene without SCENE).
    Run(RunArgs),
    /// The paper's dimensionless calculator.
    Units(UnitsArgs),
    /// What a scaling technique does in the dimensionless scale (and, with --run, what it costs).
    Scale(ScaleArgs),
    /// Generate a random loose packing in a periodic cell (CSV with a `# cell` first line).
    Pack(PackArgs),
    /// The speed reference scene (bench/REFERENCE.md), timed per stage.
    Bench(BenchArgs),
    /// Run a scene over the knobs that trade accuracy for speed; sweep.csv and two charts.
    Sweep(SweepArgs),
    /// The cheapest numerics within a tolerance of the quasi-static answer, verified on the
    /// replicas: advice.toml, advice.json and a short table.
    Advise(AdviseArgs),
    /// Run several scenes and chart their q/p–ε_a curves together (e.g. the same dimensionless
    /// scene in different units: the paper's invariance).
    Compare(CompareArgs),
}

#[derive(Debug, Args)]
struct CompareArgs {
    /// scene files (TOML), at least two
    #[arg(required = true, num_args = 2..)]
    scenes: Vec<PathBuf>,
    /// output directory
    #[arg(long, default_value = "out/compare")]
    out: PathBuf,
}

#[derive(Debug, Args)]
struct SweepArgs {
    /// scene file (TOML); the built-in default scene when absent
    scene: Option<PathBuf>,
    /// output directory
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    /// parallel runs, at least 1 (default: the cores)
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    jobs: Option<usize>,
    /// packings per configuration, from the seeds seed, seed+1, ... (default 4 for at most
    /// 2,000 spheres, 2 above; 1 for a packing file)
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=64))]
    replicas: Option<usize>,
    /// only these knobs beside the reference, its check and the scene's setting
    /// (comma-separated, e.g. damping_ratio,local_damping,restitution,ramp_strain; default all)
    #[arg(long)]
    knobs: Option<String>,
}

#[derive(Debug, Args)]
struct AdviseArgs {
    /// scene file (TOML); the built-in default scene when absent
    scene: Option<PathBuf>,
    /// the largest error allowed, at 2 standard errors, in each of q/p at eps_a <= 0.02, q/p
    /// over the last 20 % of the strain and eps_v at the end (absolute)
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    tolerance: f64,
    /// output directory (the sweep's outputs too, unless --from)
    #[arg(long, default_value = "out/advise")]
    out: PathBuf,
    /// reuse the finished sweep (or advise) in this directory: its packings and reference
    #[arg(long)]
    from: Option<PathBuf>,
    /// parallel runs, at least 1 (default: the cores)
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    jobs: Option<usize>,
    /// packings per configuration (as for sweep; with --sizes, per size, default 8)
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=64))]
    replicas: Option<usize>,
    /// advise the sample size instead of the numerics: the scene run whole at N/4, N/2, N, 2N
    /// and 4N spheres, each size's bias against 4N and its scatter, and the size and replicas
    /// of least total cost within the tolerance (sizes.csv, size_advice.json)
    #[arg(long, conflicts_with = "from")]
    sizes: bool,
}

#[derive(Debug, Args)]
struct BenchArgs {
    /// particles, 64 to 125000 (rounded to a cube, at most 50³ within the largest capacity;
    /// default the reference's 16³ = 4096)
    #[arg(long, default_value_t = 4096,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(64..=125_000))]
    n: usize,
    /// divide both stages' step counts by this (same strains in fewer steps), for quick looks
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    shorten: u64,
    /// instruction set of the step: `auto` (the best this machine has) or one of the kernel's
    /// (`baseline`, `avx2`, `avx512`; bit-identical results either way)
    #[arg(long, default_value = "auto", value_parser = parse_isa)]
    isa: dimdem_core::Isa,
    /// a bidisperse mixture of diameters 1 and R instead of the lattice, R in [1, 20]; a
    /// comma-separated list runs each in turn (e.g. `1.25,4,10,20`) and compares the cost per
    /// contact with the first
    #[arg(long, value_delimiter = ',', value_parser = parse_size_ratio)]
    size_ratio: Vec<f64>,
    /// volume fraction of fines in the mixture, in [0, 1]
    #[arg(long, default_value_t = 0.3, requires = "size_ratio", value_parser = parse_fraction)]
    fines: f64,
    /// the mixture's spheres in memory: `spatial` (along a Z-order curve) or `drawn` (as
    /// placed, random in space: what the order costs); the same spheres and velocities
    #[arg(long, default_value = "spatial", requires = "size_ratio", value_parser = parse_order)]
    order: dimdem::packing::Order,
}

/// `--order`: `spatial` or `drawn`.
fn parse_order(s: &str) -> Result<dimdem::packing::Order, InputError> {
    dimdem::packing::Order::parse(s).ok_or_else(|| InputError::new("`spatial` or `drawn`"))
}

/// `--size-ratio`: a number in [1, MAX_SIZE_RATIO].
fn parse_size_ratio(s: &str) -> Result<f64, InputError> {
    let max = dimdem_core::MAX_SIZE_RATIO;
    match s.trim().parse::<f64>() {
        Ok(x) if (1.0..=max).contains(&x) => Ok(x),
        _ => Err(InputError::new(format!("a size ratio in [1, {max}]"))),
    }
}

/// `--fines`: a fraction in [0, 1].
fn parse_fraction(s: &str) -> Result<f64, InputError> {
    match s.parse::<f64>() {
        Ok(x) if (0.0..=1.0).contains(&x) => Ok(x),
        _ => Err(InputError::new("a fraction in [0, 1]")),
    }
}

/// `--progress-every`: a finite number of seconds > 0.
fn parse_seconds(s: &str) -> Result<f64, InputError> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 && x < 1e9 => Ok(x),
        _ => Err(InputError::new("a number of seconds > 0")),
    }
}

/// `--isa`: `auto`, or the name of one of the kernel's instruction sets (`Isa::ALL`).
fn parse_isa(s: &str) -> Result<dimdem_core::Isa, InputError> {
    use dimdem_core::Isa;
    if s == "auto" {
        return Ok(Isa::best());
    }
    Isa::ALL.into_iter().find(|i| i.name() == s).ok_or_else(|| {
        let names: Vec<&str> = Isa::ALL.iter().map(|i| i.name()).collect();
        InputError::new(format!("allowed: auto, {}", names.join(", ")))
    })
}

#[derive(Debug, Args)]
struct RunArgs {
    /// scene file (TOML); the built-in default scene when absent
    scene: Option<PathBuf>,
    /// output directory
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// write a checkpoint every K steps (DIR/checkpoint-STEP.bin)
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: Option<u64>,
    /// keep the newest N checkpoints of the run, at least 1 (older ones are removed) [default: 3]
    #[arg(long, value_name = "N",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    keep_checkpoints: Option<usize>,
    /// continue a run from a checkpoint (the scene is stored in it, and so are the run's output
    /// options: checkpoints, VTK, stage packings, unless given here)
    #[arg(long, value_name = "CHECKPOINT", conflicts_with = "scene")]
    resume: Option<PathBuf>,
    /// no progress bar (and no progress lines)
    #[arg(long)]
    quiet: bool,
    /// write VTK snapshots for ParaView every K steps and at the end of every stage
    /// (DIR/vtk/*.vtu, DIR/particles.pvd, contacts.pvd, cell.pvd); overrides `[output] vtk_every`
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    vtk_every: Option<u64>,
    /// VTK positions continuous across the periodic boundary (default: wrapped into the cell)
    #[arg(long)]
    vtk_unwrapped: bool,
    /// write the packing at the end of every stage (DIR/packing-stageK.csv and .txt, Yade's text)
    #[arg(long)]
    save_packing: bool,
    /// seconds between progress lines when stderr is not a terminal (a log)
    #[arg(long, value_name = "S", default_value_t = 5.0, value_parser = parse_seconds)]
    progress_every: f64,
}

#[derive(Debug, Args)]
struct UnitsArgs {
    /// particle density rho (kg/m^3)
    #[arg(long, allow_negative_numbers = true)]
    density: f64,
    /// Young's modulus E (Pa)
    #[arg(long, allow_negative_numbers = true)]
    youngs: f64,
    /// Poisson ratio
    #[arg(long, allow_negative_numbers = true, default_value_t = dimdem::units::DEFAULT_POISSON)]
    poisson: f64,
    /// smallest radius R_min (m)
    #[arg(long = "r-min", allow_negative_numbers = true)]
    r_min: f64,
    /// largest radius R_max (m): what the size ratio costs in steps
    #[arg(long = "r-max", allow_negative_numbers = true)]
    r_max: Option<f64>,
    /// characteristic length L0 (m), default 2 R_min
    #[arg(long, allow_negative_numbers = true)]
    l0: Option<f64>,
    /// strain rate (1/s; > 0 compresses, < 0 extends; not 0)
    #[arg(long = "strain-rate", allow_negative_numbers = true)]
    strain_rate: Option<f64>,
    /// confining stress (Pa)
    #[arg(long, allow_negative_numbers = true)]
    stress: Option<f64>,
    /// damping ratio xi
    #[arg(long, allow_negative_numbers = true, conflicts_with = "alpha")]
    xi: Option<f64>,
    /// mass-damping coefficient alpha (1/s)
    #[arg(long, allow_negative_numbers = true)]
    alpha: Option<f64>,
    /// target strain (to count steps)
    #[arg(long, allow_negative_numbers = true)]
    strain: Option<f64>,
    /// dt/dt_c (default 1)
    #[arg(long = "dt-fraction", allow_negative_numbers = true)]
    dt_fraction: Option<f64>,
    /// print one JSON object
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("technique").required(true).args(["density", "stiffness", "size"])))]
struct ScaleArgs {
    /// density scaling: rho -> S rho
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    density: Option<f64>,
    /// stiffness scaling: E -> E/S
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    stiffness: Option<f64>,
    /// size scaling: radii -> S radii
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    size: Option<f64>,
    /// scene file (TOML); the built-in default scene when absent
    scene: Option<PathBuf>,
    /// run the scene with and without the scaling and compare
    #[arg(long)]
    run: bool,
    /// output directory for --run
    #[arg(long, default_value = "out/scale")]
    out: PathBuf,
}

#[derive(Debug, Args)]
struct PackArgs {
    /// number of spheres
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..))]
    count: u64,
    /// size distribution: uniform, discrete, lognormal, gradation
    #[arg(long, default_value = "uniform")]
    distribution: String,
    /// smallest radius (uniform, lognormal truncation; default 0.5)
    #[arg(long = "radius-min", allow_negative_numbers = true)]
    radius_min: Option<f64>,
    /// largest radius (uniform, lognormal truncation; default 0.75)
    #[arg(long = "radius-max", allow_negative_numbers = true)]
    radius_max: Option<f64>,
    /// radii of a discrete distribution, comma-separated
    #[arg(long, allow_negative_numbers = true, value_delimiter = ',')]
    radii: Vec<f64>,
    /// number fractions of the discrete radii, comma-separated
    #[arg(long, allow_negative_numbers = true, value_delimiter = ',')]
    fractions: Vec<f64>,
    /// median radius (lognormal)
    #[arg(long, allow_negative_numbers = true)]
    median: Option<f64>,
    /// standard deviation of ln r (lognormal)
    #[arg(long = "log-sigma", allow_negative_numbers = true)]
    log_sigma: Option<f64>,
    /// sieve sizes (diameters, increasing) of a gradation, comma-separated
    #[arg(long, allow_negative_numbers = true, value_delimiter = ',')]
    sizes: Vec<f64>,
    /// percent passing by mass at each sieve size (gradation), comma-separated
    #[arg(long, allow_negative_numbers = true, value_delimiter = ',')]
    passing: Vec<f64>,
    /// solid fraction of the loose packing (at most 0.35)
    #[arg(long = "solid-fraction", allow_negative_numbers = true, default_value_t = 0.3)]
    solid_fraction: f64,
    /// seed
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// output file (stdout when absent)
    #[arg(long)]
    out: Option<PathBuf>,
}

fn load_scene(path: &Option<PathBuf>) -> Result<Scene, InputError> {
    match path {
        None => Ok(Scene::default_scene()),
        Some(p) => Scene::from_file(p),
    }
}

/// A failure as the command line reports it: the message (with where the outputs are, for a
/// run that had started) and the exit code of its kind.
struct Exit {
    code: u8,
    message: String,
}

impl From<Error> for Exit {
    fn from(e: Error) -> Self {
        Self { code: e.exit_code(), message: e.to_string() }
    }
}

impl From<InputError> for Exit {
    fn from(e: InputError) -> Self {
        Error::from(e).into()
    }
}

impl From<Failure> for Exit {
    fn from(f: Failure) -> Self {
        f.error.into()
    }
}

fn cmd_run(a: RunArgs) -> Result<(), Exit> {
    let opts = RunOptions {
        out: a.out.clone(),
        progress: !a.quiet,
        checkpoint_every: a.checkpoint_every,
        warnings: true,
        keep_checkpoints: a.keep_checkpoints.unwrap_or(KEEP_CHECKPOINTS),
        progress_every: std::time::Duration::from_secs_f64(a.progress_every),
        vtk_every: a.vtk_every,
        vtk_unwrapped: a.vtk_unwrapped,
        save_packing: a.save_packing,
    };
    let job = match &a.resume {
        Some(ck) => resume(ck)?,
        None => prepare(load_scene(&a.scene)?)?,
    };
    // a resume goes on writing what the run it continues wrote, unless told otherwise
    let saved = job.resume.as_ref().and_then(|r| r.header.outputs);
    let opts = match saved {
        Some(saved) => {
            let (opts, taken) = opts.continuing(a.keep_checkpoints, saved);
            if !taken.is_empty() && !a.quiet {
                eprintln!("resuming with the run's own output options: {}", taken.join(" "));
            }
            opts
        }
        None => opts,
    };
    match execute(job, &opts) {
        Ok(o) => {
            let s = &o.summary;
            let peak = match (s.peak_q_over_p, s.eps_a_at_peak, s.peak_tau_over_sigma_n, s.gamma_at_peak) {
                (Some(q), Some(e), _, _) => format!("peak q/p = {q:.4} at eps_a = {e:.4}"),
                (_, _, Some(t), Some(g)) => format!("peak tau/sigma_n = {t:.4} at gamma = {g:.4}"),
                _ => "peak q/p = n/a (no shear stage)".to_string(),
            };
            out!("ok: {} steps in {:.1} s ({}); {peak}; outputs in {}", s.steps, s.wall_s, s.kernel, a.out.display());
            let st = &s.step;
            if st.time_step.kind == "adaptive" {
                let f = |x: Option<f64>| x.unwrap_or(f64::NAN);
                out!(
                    "adaptive step: dt = {:.4} to {:.4} T0 (mean {:.4}); the paper's dt_c = {:.4} T0, and 0.3 dt_c would have taken {} steps",
                    f(st.dt_min),
                    f(st.dt_max),
                    f(st.dt_mean),
                    st.dt_paper,
                    st.steps_at_0_3_dt_c
                );
            }
            Ok(())
        }
        Err(f) if f.outcome.is_some() => {
            let code = f.error.exit_code();
            let message = format!("{} (history.csv and summary.json kept in {})", f.error, a.out.display());
            Err(Exit { code, message })
        }
        Err(f) => Err(f.into()),
    }
}

fn cmd_units(a: UnitsArgs) -> Result<(), Exit> {
    let i = UnitsInput {
        density: a.density,
        youngs: a.youngs,
        poisson: a.poisson,
        r_min: a.r_min,
        r_max: a.r_max,
        l0: a.l0,
        strain_rate: a.strain_rate,
        stress: a.stress,
        xi: a.xi,
        alpha: a.alpha,
        strain: a.strain,
        dt_fraction: a.dt_fraction,
    };
    let o = compute(&i)?;
    if a.json {
        out!("{}", serde_json::to_string(&o).map_err(InputError::new)?);
    } else {
        print!("{}", text(&i, &o));
    }
    Ok(())
}

fn cmd_scale(a: ScaleArgs) -> Result<(), Exit> {
    let t = match (a.density, a.stiffness, a.size) {
        (Some(s), None, None) => Technique::Density(s),
        (None, Some(s), None) => Technique::Stiffness(s),
        (None, None, Some(s)) => Technique::Size(s),
        _ => return Err(InputError::new("give exactly one of --density, --stiffness, --size").into()),
    };
    let scene = load_scene(&a.scene)?;
    let scaled = scale_scene(&scene, t)?;
    // both resolved (and so checked) before either runs
    let jobs = [prepare(scene)?, prepare(scaled)?];
    print!("{}", report(&jobs[0].resolved, &jobs[1].resolved, t));
    if !a.run {
        return Ok(());
    }
    let axes = dimdem::output::Axes::of(jobs[0].scene.judged_kind());
    let mut runs = Vec::new();
    for (name, job) in ["original", "scaled"].into_iter().zip(jobs) {
        runs.push(run_for_curve(name.to_string(), job, &a.out.join(name))?);
    }
    let d = curve_difference(&runs[0].curve, &runs[1].curve);
    let ok: Vec<&CurveRun> = runs.iter().filter(|r| r.error.is_none()).collect();
    let series: Vec<dimdem::output::Series> = ok
        .iter()
        .map(|r| dimdem::output::Series {
            label: if r.name == "original" { r.name.clone() } else { t.describe() },
            points: r.curve.clone(),
        })
        .collect();
    let chart = a.out.join("scaling.svg");
    dimdem::output::stress_strain_chart_with(&chart, &t.describe(), &series, axes)
        .map_err(|source| Error::Chart { path: chart.clone(), source })?;
    let (o, s) = (&runs[0], &runs[1]);
    let (x, y) = (axes.strain, axes.ratio);
    out!(
        "measured: steps {} -> {} (speed-up {:.3}), wall {:.2} s -> {:.2} s; over {x} {} ({} overlap): max |d({y})| = {:.4}, |d peak {y}| = {:.4}, |d eps_v(end)| = {:.5}; chart {}",
        o.steps,
        s.steps,
        o.steps as f64 / s.steps.max(1) as f64,
        o.wall_s,
        s.wall_s,
        d.range.map_or("none".to_string(), |(lo, hi)| format!("{lo:.4}..{hi:.4}")),
        d.coverage(),
        d.max_dq,
        d.d_peak,
        d.d_eps_v_end,
        chart.display()
    );
    failed_runs(&runs)
}

/// One run of `compare` or `scale --run`: its curve (whatever part of it was computed), its
/// cost, and its failure if it failed.
struct CurveRun {
    name: String,
    curve: Vec<(f64, f64, f64)>,
    steps: u64,
    wall_s: f64,
    status: &'static str,
    error: Option<Error>,
}

/// Runs `job` into `out` and reads its judged curve back; a run that fails mid-way is kept with
/// what it computed (the others still run, and are tabulated and charted); bad input and
/// Ctrl-C stop the command.
fn run_for_curve(name: String, job: Job, out: &std::path::Path) -> Result<CurveRun, Exit> {
    let (stage, kind) = (job.scene.judged_stage(), job.scene.judged_kind());
    let opts = RunOptions { progress: true, warnings: true, ..RunOptions::quiet(out.to_path_buf()) };
    let (outcome, status, error) = match execute(job, &opts) {
        Ok(o) => (o, "ok", None),
        Err(Failure { error, outcome: Some(o) }) if !matches!(error, Error::Interrupted { .. }) => {
            (*o, error.status(), Some(error))
        }
        Err(f) => return Err(f.into()),
    };
    let (steps, wall_s) = (outcome.summary.steps, outcome.summary.wall_s);
    Ok(CurveRun { name, curve: outcome.history.curve(stage, kind).points, steps, wall_s, status, error })
}

/// Exit code 1 naming every run that failed, after the others were reported.
fn failed_runs(runs: &[CurveRun]) -> Result<(), Exit> {
    let failed: Vec<String> =
        runs.iter().filter_map(|r| r.error.as_ref().map(|e| format!("{}: {e}", r.name))).collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Exit { code: 1, message: format!("{} of {} runs failed: {}", failed.len(), runs.len(), failed.join("; ")) })
    }
}

fn cmd_pack(a: PackArgs) -> Result<(), Exit> {
    let uses_radius_range = a.distribution != "discrete" && a.distribution != "gradation";
    let keys = DistributionKeys {
        kind: Some(&a.distribution),
        radius_min: a.radius_min.or(uses_radius_range.then_some(0.5)),
        radius_max: a.radius_max.or(uses_radius_range.then_some(0.75)),
        radii: (!a.radii.is_empty()).then_some(&a.radii[..]),
        fractions: (!a.fractions.is_empty()).then_some(&a.fractions[..]),
        radius_median: a.median,
        log_sigma: a.log_sigma,
        sizes: (!a.sizes.is_empty()).then_some(&a.sizes[..]),
        passing: (!a.passing.is_empty()).then_some(&a.passing[..]),
    };
    let dist = Distribution::from_keys(&keys).map_err(|e| {
        let flag = match e.key {
            "radius_min" => "--radius-min",
            "radius_max" => "--radius-max",
            "radius_median" => "--median",
            "log_sigma" => "--log-sigma",
            "radii" => "--radii",
            "fractions" => "--fractions",
            "sizes" => "--sizes",
            "passing" => "--passing",
            _ => "--distribution",
        };
        InputError { file: None, line: None, key: Some(flag.into()), message: e.message }
    })?;
    if !(a.solid_fraction > 0.0 && a.solid_fraction <= 0.35) {
        return Err(InputError::new(format!(
            "--solid-fraction = {}: allowed 0 < phi <= 0.35 for a loose packing",
            dimdem_core::Number(a.solid_fraction)
        ))
        .into());
    }
    // what `run` cannot take is refused here too: more spheres than its largest capacity, or
    // too few for a periodic cell (with the default skin, 0.1·L0 = 0.2·R_min)
    let largest = dimdem::run::LARGEST;
    if a.count as usize > largest {
        return Err(InputError {
            file: None,
            line: None,
            key: Some("--count".into()),
            message: format!(
                "= {}: exceeds the largest capacity of `dimdem run`, {largest}{}",
                a.count,
                dimdem::run::LARGEST_NOTE
            ),
        }
        .into());
    }
    let p = generate(a.count as usize, &dist, a.solid_fraction, a.seed, 0.2 * dist.r_min())
        .map_err(|e| InputError { file: None, line: None, key: Some("--count".into()), message: e.to_string() })?;
    // what was drawn, on stderr (stdout may be the packing itself)
    let diameters: Vec<f64> = p.particles.iter().map(|q| 2.0 * q.radius).collect();
    if let Some(c) = dimdem::packing::Characteristic::of(&diameters) {
        eprintln!("dimdem pack: {} spheres, {}", p.particles.len(), c.line());
    }
    if let Some(w) = dist.coarse_end_warning(p.particles.len()) {
        eprintln!("warning: {w}");
    }
    let csv = write_csv(&p);
    match a.out {
        Some(path) => std::fs::write(&path, csv).map_err(|e| dimdem::error::cannot_write(&path, e))?,
        None => print!("{csv}"),
    }
    Ok(())
}

fn cmd_compare(a: CompareArgs) -> Result<(), Exit> {
    // every scene is read, checked and resolved before the first run (a bad last file is
    // not found after the others have run)
    let mut jobs: Vec<(&PathBuf, Job)> = Vec::new();
    for path in &a.scenes {
        jobs.push((path, prepare(load_scene(&Some(path.clone()))?)?));
    }
    // every curve is judged as the first is: q/p against eps_a, or tau/sigma_n against gamma
    let axes = dimdem::output::Axes::of(jobs[0].1.scene.judged_kind());
    for (path, job) in &jobs[1..] {
        let other = dimdem::output::Axes::of(job.scene.judged_kind());
        if other.ratio != axes.ratio {
            let msg = format!(
                "its curve is {}-{} (its judged stage is {}) and the first scene's {}-{}: they cannot be compared",
                other.ratio,
                other.strain,
                job.scene.judged_kind().name(),
                axes.ratio,
                axes.strain
            );
            return Err(InputError::at(&path.display().to_string(), None, None, msg).into());
        }
    }
    let mut runs = Vec::new();
    for (k, (path, job)) in jobs.into_iter().enumerate() {
        let out = a.out.join(format!("{}-{}", k + 1, path.file_stem().map_or("scene".into(), |s| s.to_string_lossy())));
        runs.push(run_for_curve(path.display().to_string(), job, &out)?);
    }
    // every curve against the first, over the ε_a range both cover (and how much of them that
    // is: a difference over part of the curves, or none, is not an agreement)
    // (for simple shear the strain columns are gamma's and the ratio's tau/sigma_n: `curve`)
    out!("scene,status,steps,wall_s,eps_a_from,eps_a_to,overlap,max_dq_over_p_vs_first,d_peak_q_over_p,d_eps_v_end,curve");
    let e3 = |x: f64| if x.is_finite() { format!("{x:.3e}") } else { "n/a".into() };
    for r in &runs {
        let d = curve_difference(&runs[0].curve, &r.curve);
        let (from, to) =
            d.range.map_or(("n/a".to_string(), "n/a".to_string()), |(lo, hi)| (format!("{lo:.4}"), format!("{hi:.4}")));
        out!(
            "{},{},{},{:.2},{from},{to},{},{},{},{},{}-{}",
            r.name,
            r.status,
            r.steps,
            r.wall_s,
            d.coverage(),
            e3(d.max_dq),
            e3(d.d_peak),
            e3(d.d_eps_v_end),
            axes.ratio,
            axes.strain
        );
    }
    let series: Vec<dimdem::output::Series> = runs
        .iter()
        .filter(|r| r.error.is_none())
        .map(|r| dimdem::output::Series { label: r.name.clone(), points: r.curve.clone() })
        .collect();
    let chart = a.out.join("compare.svg");
    let title = format!("{} and eps_v against {}", axes.ratio, axes.strain);
    dimdem::output::stress_strain_chart_with(&chart, &title, &series, axes)
        .map_err(|source| Error::Chart { path: chart.clone(), source })?;
    out!("chart {}", chart.display());
    failed_runs(&runs)
}

fn cmd_sweep(a: SweepArgs) -> Result<(), Exit> {
    let scene = load_scene(&a.scene)?;
    dimdem::sweep::check(&scene)?;
    let mut opts = dimdem::sweep::Options::for_scene(&scene, a.jobs, a.replicas);
    if let Some(list) = &a.knobs {
        opts = opts.with_knobs(dimdem::sweep::Knobs::parse(list, "--knobs")?);
    }
    // an output directory that cannot be made is bad input (exit 2), as for `run`
    std::fs::create_dir_all(&a.out).map_err(|e| dimdem::error::cannot_write(&a.out, e))?;
    let rep = dimdem::sweep::sweep(&scene, &a.out, opts, &cli_threads(opts.threads))?;
    out!("knob,value,replicas,failed,wall_s,err_qp_small,se_qp_small,significant,status");
    for o in rep.outcomes.iter().filter(|o| !o.map) {
        let sig = o.significant.map_or("unknown", |s| if s { "yes" } else { "no" });
        let e = o.errors[0];
        out!(
            "{},{},{},{},{:.2},{:.4},{:.4},{sig},{}",
            o.knob,
            o.value,
            o.runs.len(),
            o.failed(),
            o.wall_s(),
            e.mean,
            e.se,
            o.status()
        );
    }
    for w in &rep.warnings {
        eprintln!("warning: {w}");
    }
    out!("noise floor (the reference's own standard error of q/p): {:.4}", rep.noise_floor);
    out!("sweep.csv, speed_accuracy.svg and stability_map.svg in {}", a.out.display());
    Ok(())
}

/// The sweep's threads, each labelled run's progress line on stderr.
fn cli_threads(threads: usize) -> dimdem::sweep::Threads {
    dimdem::sweep::Threads { threads, progress: |l| eprintln!("{l}") }
}

fn cmd_advise(a: AdviseArgs) -> Result<(), Exit> {
    let scene = load_scene(&a.scene)?;
    dimdem::sweep::check(&scene)?;
    dimdem::advise::check_tolerance(a.tolerance)?;
    let opts = dimdem::sweep::Options::for_scene(&scene, a.jobs, a.replicas);
    std::fs::create_dir_all(&a.out).map_err(|e| dimdem::error::cannot_write(&a.out, e))?;
    let batch = cli_threads(opts.threads);
    if a.sizes {
        let k = a.replicas.unwrap_or(dimdem::advise::sizes::DEFAULT_REPLICAS);
        let advice = dimdem::advise::sizes::advise_sizes(&scene, &a.out, a.tolerance, k, &batch)?;
        out!("{}", dimdem::advise::sizes::table(&advice).trim_end());
        out!("sizes.csv and size_advice.json in {}", a.out.display());
        return Ok(());
    }
    let advice =
        dimdem::advise::advise(&scene, a.from.as_deref(), &a.out, a.tolerance, opts, &batch, &|l| eprintln!("{l}"))?;
    out!("{}", dimdem::advise::table(&advice).trim_end());
    out!("advice.toml and advice.json in {}", a.out.display());
    Ok(())
}

fn cmd_bench(a: BenchArgs) -> Result<(), Exit> {
    let bench = |mix| dimdem::bench::bench(a.n, a.shorten, a.isa, mix).map_err(Error::Bench);
    if a.size_ratio.is_empty() {
        let r = bench(None)?;
        out!("dimdem stage1 ns_per_particle_step={:.1} ({} steps, {} particles)", r.ns[0], r.steps[0], r.n);
        out!("dimdem stage2 ns_per_particle_step={:.1} ({} steps, {} particles)", r.ns[1], r.steps[1], r.n);
        bench_footer(&r);
        return Ok(());
    }
    let mut first: Option<[f64; 2]> = None;
    for &ratio in &a.size_ratio {
        let mix = dimdem::bench::Mixture { size_ratio: ratio, fines: a.fines, order: a.order };
        let r = bench(Some(mix))?;
        let base = *first.get_or_insert(r.ns_per_contact);
        for k in 0..2 {
            out!(
                "dimdem size_ratio={ratio} fines={} order={} stage{} ns_per_particle_step={:.1} ns_per_contact_step={:.2} ({:.2}x the first) contacts_per_particle={:.2} ns_per_particle_build={} ({} steps, {} rebuilds, {} particles)",
                a.fines,
                a.order.name(),
                k + 1,
                r.ns[k],
                r.ns_per_contact[k],
                r.ns_per_contact[k] / base[k],
                r.contacts_per_particle[k],
                r.ns_per_particle_build[k].map_or("n/a".into(), |x| format!("{x:.1}")),
                r.steps[k],
                r.stage_rebuilds[k],
                r.n
            );
        }
        bench_footer(&r);
    }
    Ok(())
}

fn bench_footer(r: &dimdem::bench::BenchResult) {
    out!("dimdem bytes_per_particle={:.1} (capacity {})", r.bytes_per_particle, r.capacity);
    out!("dimdem peak_rss_mb={:.1}", r.peak_rss_mb);
    out!(
        "dimdem final p/E={:.4e} (contacts {}, pairs per particle {:.2}, {} neighbour rebuilds)",
        r.final_p,
        r.contacts,
        r.pairs_per_particle,
        r.rebuilds
    );
    out!("dimdem isa={} checksum={:016x}", r.isa.name(), r.checksum);
}

/// A clap error on one line: its first line and the indented lines that follow it (the missing
/// arguments of "the following required arguments were not provided:"), comma-separated.
fn one_line(msg: &str) -> String {
    let mut lines = msg.lines();
    let first = lines.next().unwrap_or("error: bad arguments").trim_end();
    let detail: Vec<&str> = lines.take_while(|l| l.starts_with(' ') && !l.trim().is_empty()).map(str::trim).collect();
    if detail.is_empty() {
        first.to_string()
    } else {
        format!("{first} {}", detail.join(", "))
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            eprintln!("{}", one_line(&e.to_string()));
            return ExitCode::from(2);
        }
    };
    // Ctrl-C: the runs stop after their current step and keep everything (a checkpoint there,
    // the history, the summary); a second Ctrl-C quits at once
    let _ = ctrlc::set_handler(|| {
        if dimdem::run::STOP.swap(true, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    let r = match cli.cmd {
        Cmd::Run(a) => cmd_run(a),
        Cmd::Units(a) => cmd_units(a),
        Cmd::Scale(a) => cmd_scale(a),
        Cmd::Pack(a) => cmd_pack(a),
        Cmd::Bench(a) => cmd_bench(a),
        Cmd::Sweep(a) => cmd_sweep(a),
        Cmd::Advise(a) => cmd_advise(a),
        Cmd::Compare(a) => cmd_compare(a),
    };
    let interrupted = dimdem::run::STOP.load(std::sync::atomic::Ordering::Relaxed);
    match r {
        Ok(()) if !interrupted => ExitCode::SUCCESS,
        // 128 + SIGINT, the shell's code for a run stopped by Ctrl-C
        Ok(()) => ExitCode::from(130),
        Err(Exit { code, message }) => {
            eprintln!("error: {message}");
            ExitCode::from(if interrupted && code == 1 { 130 } else { code })
        }
    }
}
