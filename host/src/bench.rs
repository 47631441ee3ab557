//! `dimdem bench`: the speed reference scene of `bench/REFERENCE.md`, the same scene the
//! LAMMPS peer runs, timed stage by stage.
//!
//! Dimensionless units E = ρ = 1, smallest diameter 1 (L0 = 1): 16³ spheres on a simple cubic
//! lattice of spacing (1/0.35)^{1/3} in a periodic cube, a random half of diameter 1.0 and the
//! rest 1.3, Gaussian velocities of about 0.04 per component with zero net momentum,
//! Hertz–Mindlin with history, ν = 0.3, μ = 0.5, mass damping α̃ = 0.05, Δt̃ = 0.2. Stage 1:
//! each side shrinks linearly in time to 0.8 of its length over 50,000 steps. Stage 2: 20,000
//! steps of constant-volume shear, the axial side shrinking at 1e-5 of its stage-start length
//! per unit time, the lateral sides following to keep the volume.
//!
//! `--size-ratio R [--fines F]` replaces the lattice by a bidisperse mixture ([`mixture`]):
//! diameters 1 and R, a volume fraction F of fines, placed at random (no overlap) at the same
//! solid fraction 0.29 with the same velocities; everything else is the reference scene. Each
//! stage then also reports ns per contact-step (per touching pair per step), the cost of the
//! search and the forces that a size ratio must not raise.

use std::time::Instant;

use dimdem_core::{
    AddError, AxisControl, Backend, CellControl, ConfigError, Damping, EventCounts, Isa, Libm, Params, Particle, Real,
    StepError, TimeStep, World,
};

use crate::packing::{sort_spatially, GenerateError, Order, SplitMix64};

/// Why the benchmark could not run its scene.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// the mixture's spheres could not be placed
    #[error("{0}")]
    Packing(#[from] GenerateError),
    /// the kernel refused the world or a control
    #[error("{0}")]
    Config(ConfigError),
    /// the kernel cannot run the step compiled for the `--isa` asked for
    #[error("--isa: {0}")]
    Isa(ConfigError),
    /// the kernel refused a sphere
    #[error("{0}")]
    Add(AddError<Particle>),
    /// the kernel refused the starting state or a step
    #[error("{}{error}", stage.map_or_else(String::new, |(s, k)| format!("stage {s} step {k}: ")))]
    Step {
        /// stage (from 1) and step within it, none for the starting state
        stage: Option<(usize, u64)>,
        /// the kernel's reason
        error: StepError,
    },
    /// more particles than the largest benchmark world
    #[error("{count} particles: at most {largest} in the benchmark")]
    TooMany {
        /// particles asked for
        count: usize,
        /// the largest capacity of this build ([`crate::run::CAPACITIES`])
        largest: usize,
    },
    /// the benchmark thread could not start, or panicked
    #[error("the benchmark thread {0}")]
    Thread(String),
}

/// What one benchmark run measured.
#[derive(Debug, Clone)]
pub struct BenchResult {
    /// particles
    pub n: usize,
    /// particle capacity of the world type used
    pub capacity: usize,
    /// ns per particle-step, stage 1 and 2
    pub ns: [f64; 2],
    /// ns per contact-step (per touching pair per step, counted every step), stage 1 and 2
    pub ns_per_contact: [f64; 2],
    /// what a neighbour-list rebuild adds to a step, per particle (ns): the median wall time
    /// of the stage's steps that rebuilt less the median of those that did not; `None` for a
    /// stage without rebuilds
    pub ns_per_particle_build: [Option<f64>; 2],
    /// rebuilds in each stage
    pub stage_rebuilds: [u64; 2],
    /// contacts per particle averaged over each stage
    pub contacts_per_particle: [f64; 2],
    /// static footprint of the world divided by its particle capacity
    pub bytes_per_particle: f64,
    /// peak resident memory of the process (MB)
    pub peak_rss_mb: f64,
    /// p/E at the end
    pub final_p: f64,
    /// pairs listed at the end, per particle
    pub pairs_per_particle: f64,
    /// contacts at the end
    pub contacts: usize,
    /// steps of each stage
    pub steps: [u64; 2],
    /// neighbour-list rebuilds over both stages
    pub rebuilds: u64,
    /// the instruction set the step ran with
    pub isa: Isa,
    /// digest of the final state ([`World::checksum`]): equal for every instruction set
    pub checksum: u64,
}

/// The lattice of `m³` spheres (seeded as the peer's: the same recipe, not the same draw).
pub fn lattice(m: usize, seed: u64) -> (f64, Vec<Particle>) {
    let a = (1.0f64 / 0.35).cbrt();
    let mut rng = SplitMix64(seed);
    let mut parts = Vec::with_capacity(m * m * m);
    for k in 0..m * m * m {
        let (x, y, z) = ((k % m) as f64, ((k / m) % m) as f64, (k / (m * m)) as f64);
        let r = if rng.uniform() < 0.5 { 0.5 } else { 0.65 };
        let v = [0.04 * rng.normal(), 0.04 * rng.normal(), 0.04 * rng.normal()];
        parts.push(Particle { position: [x * a, y * a, z * a], radius: r, velocity: v, spin: [0.0; 3] });
    }
    zero_momentum(&mut parts);
    (m as f64 * a, parts)
}

/// Removes the net momentum of `parts`.
fn zero_momentum(parts: &mut [Particle]) {
    let mut p = [0.0; 3];
    let mut mass = 0.0;
    for q in parts.iter() {
        let mq = dimdem_core::sphere_mass(q.radius);
        mass += mq;
        for k in 0..3 {
            p[k] += mq * q.velocity[k];
        }
    }
    for q in parts.iter_mut() {
        for k in 0..3 {
            q.velocity[k] -= p[k] / mass;
        }
    }
}

/// A bidisperse mixture for `--size-ratio`: diameters 1 and `size_ratio`, a volume fraction
/// `fines` of the solids in fines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixture {
    /// R = D_coarse/D_fine, in [1, [`dimdem_core::MAX_SIZE_RATIO`]]
    pub size_ratio: f64,
    /// volume fraction of fines F in [0, 1] (default 0.3)
    pub fines: f64,
    /// the spheres' order in memory (the same spheres and velocities either way)
    pub order: Order,
}

/// The solid fraction of the reference scene's start (0.35 of the lattice's cubes times the
/// mean sphere of diameters 1 and 1.3: ≈ 0.29).
pub const START_SOLID_FRACTION: f64 = 0.29;

/// The narrowest the cell gets over the two stages, as a fraction of its starting side (0.8
/// after stage 1, then 4 % less on the axis in stage 2).
const NARROWEST: f64 = 0.8 * 0.96;

/// About `n` spheres of the mixture `mix` (at least as many as a periodic cell of its coarse
/// spheres needs through both stages, and one of each size), placed at random without overlap
/// at [`START_SOLID_FRACTION`] in a cube, with the reference's velocities. Returns the side and
/// the spheres.
pub fn mixture(n: usize, mix: Mixture, seed: u64) -> Result<(f64, Vec<Particle>), BenchError> {
    let (r_f, r_c) = (0.5, 0.5 * mix.size_ratio);
    let (v_f, v_c) = (dimdem_core::sphere_mass(r_f), dimdem_core::sphere_mass(r_c));
    // number fraction of coarse spheres: (1 − F)/v_c over (1 − F)/v_c + F/v_f
    let x_c = ((1.0 - mix.fines) / v_c) / ((1.0 - mix.fines) / v_c + mix.fines / v_f);
    let mean_v = x_c * v_c + (1.0 - x_c) * v_f;
    let skin = Params::default().skin;
    // the narrowest of the run, or of the packing's own check at its densest
    let densest = (START_SOLID_FRACTION / crate::packing::DENSEST_SOLID_FRACTION).cbrt();
    // (2 % over, for the rounding of the coarse count)
    let side_min = 2.0 * (2.0 * r_c + skin) / NARROWEST.min(densest) * 1.02;
    let n_min = (START_SOLID_FRACTION * side_min.powi(3) / mean_v).ceil() as usize;
    let count = n.max(n_min);
    let mut n_c = (count as f64 * x_c).round() as usize;
    if mix.fines < 1.0 {
        n_c = n_c.max(1);
    }
    if mix.fines > 0.0 {
        n_c = n_c.min(count - 1);
    }
    let radii: Vec<f64> = (0..count).map(|k| if k < n_c { r_c } else { r_f }).collect();
    let mut rng = SplitMix64(seed);
    let p = crate::packing::place(radii, START_SOLID_FRACTION, &mut rng, skin)?;
    let side = p.cell.map_or(0.0, |c| c[0]);
    let mut parts = p.particles;
    for q in &mut parts {
        q.velocity = [0.04 * rng.normal(), 0.04 * rng.normal(), 0.04 * rng.normal()];
    }
    zero_momentum(&mut parts);
    if mix.order == Order::Spatial {
        sort_spatially(&mut parts, [side; 3]);
    }
    Ok((side, parts))
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Runs the reference scene's two stages on the spheres `parts` in a cube of side `side`, on a
/// world of capacity `N`, `P`; the step counts of the two stages are divided by `shorten` (the
/// same strains over fewer steps).
pub fn run<R: Real, const N: usize, const P: usize, B: Backend<R>>(
    side: f64,
    parts: Vec<Particle>,
    shorten: u64,
    isa: Isa,
) -> Result<BenchResult, BenchError> {
    let n = parts.len();
    // the spins damped too, as the reference scene was first run (its checksum ties benchmark
    // runs across versions; the cost is the same either way)
    let params = Params {
        damping: Damping::Coefficient(0.05),
        damp_rotations: true,
        time_step: TimeStep::Absolute(0.2),
        ..Params::default()
    };
    // built in place on the heap: no world-sized value on the stack
    let mut slot = Box::<World<R, N, P, B>>::new_uninit();
    let w = World::new_in_place(&mut slot, params, [side; 3]).map_err(BenchError::Config)?;
    w.set_isa(isa).map_err(BenchError::Isa)?;
    for q in parts {
        w.add_particle(q).map_err(BenchError::Add)?;
    }
    w.prepare().map_err(|error| BenchError::Step { stage: None, error })?;
    let dt = 0.2;
    let s1 = 50_000 / shorten;
    let s2 = 20_000 / shorten;
    let erate1 = 2e-5 * shorten as f64;
    let erate2 = 1e-5 * shorten as f64;
    let mut events = EventCounts::default();
    let mut touching = [0u64; 2];
    // each step's wall time, by whether it rebuilt the list: [stage][rebuilt]
    let mut times: [[Vec<f64>; 2]; 2] = Default::default();
    // one stage: `steps` steps of the side h(t) = h0 (1 − erate·t), linear in time, applied
    // through `control` as the log rate of each step; returns the stage's wall time
    let mut stage = |s: usize, steps: u64, erate: f64, control: fn(f64) -> CellControl| {
        let t0 = Instant::now();
        for k in 0..steps {
            let (a, b) = (1.0 - erate * dt * k as f64, 1.0 - erate * dt * (k + 1) as f64);
            w.set_control(control((a / b).ln() / dt)).map_err(BenchError::Config)?;
            let (before, t) = (events.rebuilds, Instant::now());
            w.step_with(&mut events).map_err(|error| BenchError::Step { stage: Some((s + 1, k)), error })?;
            times[s][usize::from(events.rebuilds > before)].push(t.elapsed().as_secs_f64());
            touching[s] += w.contact_count() as u64;
        }
        Ok::<f64, BenchError>(t0.elapsed().as_secs_f64())
    };
    // stage 1: every side shrinks; stage 2: the axial side shrinks, the laterals keep the volume
    let e1 = stage(0, s1, erate1, |rate| CellControl::axes([AxisControl::Rate(rate); 3]))?;
    let e2 = stage(1, s2, erate2, CellControl::constant_volume)?;
    let build = |st: &mut [Vec<f64>; 2]| -> Option<f64> {
        let [plain, rebuilt] = st;
        Some((median(rebuilt)? - median(plain)?) * 1e9 / n as f64)
    };
    let m = w.measure();
    Ok(BenchResult {
        n,
        capacity: N,
        ns: [e1 * 1e9 / (s1 as f64 * n as f64), e2 * 1e9 / (s2 as f64 * n as f64)],
        ns_per_contact: [e1 * 1e9 / touching[0].max(1) as f64, e2 * 1e9 / touching[1].max(1) as f64],
        stage_rebuilds: [times[0][1].len() as u64, times[1][1].len() as u64],
        ns_per_particle_build: [build(&mut times[0]), build(&mut times[1])],
        contacts_per_particle: [
            touching[0] as f64 / (s1.max(1) as f64 * n as f64),
            touching[1] as f64 / (s2.max(1) as f64 * n as f64),
        ],
        bytes_per_particle: World::<R, N, P, B>::BYTES as f64 / N as f64,
        peak_rss_mb: peak_rss_mb(),
        final_p: m.p,
        pairs_per_particle: m.pairs as f64 / n as f64,
        contacts: m.contacts,
        steps: [s1, s2],
        rebuilds: events.rebuilds,
        isa,
        checksum: w.checksum(),
    })
}

/// The median of `x` (reordered); `None` when empty.
fn median(x: &mut [f64]) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    x.sort_by(f64::total_cmp);
    let m = x.len() / 2;
    Some(if x.len() % 2 == 1 { x[m] } else { 0.5 * (x[m - 1] + x[m]) })
}

/// The benchmark on the world of the smallest run capacity that holds its particles.
struct Bench {
    side: f64,
    parts: Vec<Particle>,
    shorten: u64,
    isa: Isa,
}

impl crate::run::OnSize for Bench {
    type Out = Result<BenchResult, BenchError>;
    fn on<const N: usize, const P: usize>(self) -> Self::Out {
        run::<f64, N, P, Libm>(self.side, self.parts, self.shorten, self.isa)
    }
}

/// Runs the benchmark for about `n` particles (rounded to a cube for the lattice; raised to
/// what the cell of a mixture's coarse spheres needs), f64/libm, with the step compiled for
/// `isa`, on a thread with a stack large enough for the world.
pub fn bench(n: usize, shorten: u64, isa: Isa, mix: Option<Mixture>) -> Result<BenchResult, BenchError> {
    let (side, parts) = match mix {
        None => {
            let m = ((n as f64).cbrt().round() as usize).max(4);
            lattice(m, 4321)
        }
        Some(mix) => mixture(n, mix, 4321)?,
    };
    let count = parts.len();
    let go = move || {
        crate::run::by_capacity(count, Bench { side, parts, shorten, isa })
            .unwrap_or(Err(BenchError::TooMany { count, largest: crate::run::LARGEST }))
    };
    std::thread::Builder::new()
        .name("dimdem-bench".into())
        .stack_size(crate::run::RUN_STACK)
        .spawn(go)
        .map_err(|e| BenchError::Thread(format!("could not start: {e}")))?
        .join()
        .unwrap_or_else(|_| Err(BenchError::Thread("panicked".into())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_benchmark_beyond_its_largest_world_is_refused_by_variant() {
        // 58³ = 195,112 spheres on the lattice, more than 110,592
        let e = bench(200_000, 10, Isa::Baseline, None).unwrap_err();
        let largest = crate::run::LARGEST;
        assert!(matches!(e, BenchError::TooMany { count: 195_112, largest: l } if l == largest), "{e:?}");
        let e = crate::error::Error::from(e);
        assert_eq!((e.status(), e.exit_code()), ("failed", 1));
        assert!(e.to_string().starts_with(&format!("bench: 195112 particles: at most {largest} in")), "{e}");
    }

    #[test]
    fn median_of_a_table() {
        let cases: [(&[f64], Option<f64>); 4] =
            [(&[], None), (&[3.0], Some(3.0)), (&[5.0, 1.0, 3.0], Some(3.0)), (&[4.0, 1.0, 3.0, 2.0], Some(2.5))];
        for (x, m) in cases {
            assert_eq!(median(&mut x.to_vec()), m, "{x:?}");
        }
    }

    #[test]
    fn the_order_of_a_mixture_permutes_the_same_spheres() {
        let mix = |order| Mixture { size_ratio: 4.0, fines: 0.3, order };
        let (s1, drawn) = mixture(500, mix(Order::Drawn), 9).unwrap();
        let (s2, spatial) = mixture(500, mix(Order::Spatial), 9).unwrap();
        assert_eq!(s1, s2);
        let key = |q: &Particle| (q.position.map(f64::to_bits), q.radius.to_bits(), q.velocity.map(f64::to_bits));
        let mut a: Vec<_> = drawn.iter().map(key).collect();
        let mut b: Vec<_> = spatial.iter().map(key).collect();
        assert_ne!(a, b, "reordered");
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "the same spheres with the same velocities");
    }

    #[test]
    fn a_world_of_the_largest_capacity_needs_no_large_stack() {
        // World<f64, 131072, 1048576> is ≈ 53 MB; built in place on the heap it runs on a
        // thread with a 256 KiB stack (a world built by value would overflow it at once).
        const N: usize = crate::run::CAPACITIES[2];
        const P: usize = N * crate::run::PAIRS_PER_PARTICLE;
        let big = World::<f64, N, P, Libm>::BYTES;
        assert!(big > 50_000_000, "{big}");
        let r = std::thread::Builder::new()
            .stack_size(256 << 10)
            .spawn(|| {
                let (side, parts) = lattice(4, 4321);
                run::<f64, N, P, Libm>(side, parts, 1000, Isa::Baseline)
            })
            .unwrap()
            .join()
            .expect("the run thread must not overflow its stack");
        let r = r.unwrap();
        assert_eq!((r.n, r.capacity), (64, N));
    }
}
