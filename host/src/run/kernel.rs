//! The kernel a job runs on: the world type for its precision, square-root backend, size and
//! rolling resistance, picked once ([`OnKernel`]: run it, or build a step-by-step cell's
//! world), and the thread the run steps in.

#[cfg(not(fuzzing))]
use dimdem_core::Micromath;
use dimdem_core::{Backend, Libm, Real};

use crate::cell::{spawn_world, WorldThread};
use crate::error::InputError;
use crate::resolve::Resolved;
use crate::scene::{Math, Precision};
use crate::shim::Shim;

use super::{simulate, Failure, Job, Outcome, Reporter, Sink};

/// Particle capacities the host is compiled for; the pair capacity is 8 per particle.
pub const CAPACITIES: [usize; 4] = [1024, 8192, 32768, 131072];

/// Pair slots per particle slot.
pub const PAIRS_PER_PARTICLE: usize = 8;

/// Stack of the run thread: the same whatever the capacity (the world lives on the heap).
pub const RUN_STACK: usize = 1 << 20;

/// What a run is handed besides its job: the sinks and the reporter.
pub(super) type Attached<'a, 'b> = (&'a mut [&'b mut dyn Sink], &'a mut dyn Reporter);

/// What is done with the world type a job asks for, once it is known.
trait OnKernel {
    /// what doing it gives
    type Out;
    /// does it on `World<R, N, P, B, PR>`
    fn on<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(self) -> Self::Out;
}

/// A run of a job.
struct Simulate<'j, 'a, 'b> {
    job: &'j Job,
    attached: Attached<'a, 'b>,
}

impl OnKernel for Simulate<'_, '_, '_> {
    type Out = Result<Outcome, Failure>;
    fn on<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(self) -> Self::Out {
        simulate::simulate::<R, N, P, B, PR>(self.job, self.attached)
    }
}

/// The world of a step-by-step cell, on its thread.
struct BuildCell {
    job: Job,
    shim: Shim,
}

impl OnKernel for BuildCell {
    type Out = Result<(WorldThread, Job), InputError>;
    fn on<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(self) -> Self::Out {
        spawn_world::<R, N, P, B, PR>(self.job, self.shim)
    }
}

/// Runs `job` on the kernel its scene asks for, in a thread of its own (the world is on the heap;
/// the thread keeps the driver's frames off the caller's stack, whatever it is).
pub(super) fn run_on_kernel(job: Job, attached: Attached<'_, '_>) -> Result<Outcome, Failure> {
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("dimdem-run".into())
            .stack_size(RUN_STACK)
            .spawn_scoped(s, move || on_kernel(&job.resolved, count(&job), Simulate { job: &job, attached })?)
            .map_err(|e| Failure::from(InputError::new(format!("cannot start the run thread: {e}"))))?
            .join()
            .unwrap_or_else(|_| Err(InputError::new("the run thread panicked").into()))
    })
}

/// The world of a step-by-step cell for `job` (its particles, or its checkpoint's state), on a
/// thread of its own ([`crate::cell`]), its events counted from `shim`; `job` is given back
/// without its particles.
pub(crate) fn build_cell_world(job: Job, shim: Shim) -> Result<(WorldThread, Job), InputError> {
    let (resolved, n) = (job.resolved.clone(), count(&job));
    on_kernel(&resolved, n, BuildCell { job, shim })?
}

/// The particles of `job`'s world: its own, or its checkpoint's.
fn count(job: &Job) -> usize {
    job.resume.as_ref().map_or(job.particles.len(), |r| r.header.count)
}

/// `k` done on the kernel of the resolved scene's precision, square-root backend and rolling resistance,
/// sized for `n` particles.
fn on_kernel<K: OnKernel>(res: &Resolved, n: usize, k: K) -> Result<K::Out, InputError> {
    match (res.precision, res.math) {
        (Precision::F64, Math::Libm) => by_size::<f64, Libm, K>(res, n, k),
        #[cfg(not(fuzzing))]
        (Precision::F32, Math::Libm) => by_size::<f32, Libm, K>(res, n, k),
        #[cfg(not(fuzzing))]
        (Precision::F32, Math::Micromath) => by_size::<f32, Micromath, K>(res, n, k),
        // the fuzz targets (sanitizers, coverage) run no world through the host: their build
        // keeps one kernel, the f64 one of the first capacity
        #[cfg(fuzzing)]
        (Precision::F32, _) => Err(InputError::new("the f32 kernels are left out of fuzz builds")),
        // the scene's checks refuse it; a typed error all the same
        (Precision::F64, Math::Micromath) => Err(InputError::new("math = \"micromath\" needs precision = \"f32\"")),
    }
}

fn by_size<R: Real, B: Backend<R>, K: OnKernel>(res: &Resolved, n: usize, k: K) -> Result<K::Out, InputError> {
    const C: [usize; 4] = CAPACITIES;
    let rolling = res.params.material.has_rolling_resistance();
    Ok(if n <= C[0] {
        with_rolling::<R, { C[0] }, { C[0] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else if let Some(out) = larger::<R, B, K>(n, rolling, k) {
        out
    } else {
        let msg = format!("{n} particles exceed the largest capacity {}", LARGEST);
        return Err(InputError::at(&res.source, None, None, msg));
    })
}

/// The largest capacity this build holds.
const LARGEST: usize = if cfg!(any(test, fuzzing)) { CAPACITIES[0] } else { CAPACITIES[3] };

/// The capacities above the first. The host's own unit tests and the fuzz targets (built with
/// sanitizers and coverage) run no world above the first capacity: their builds leave out
/// the larger ones, a quarter of the kernel code to compile. Every other build, the binary's,
/// the library's and the integration tests', has them all.
#[cfg(not(any(test, fuzzing)))]
fn larger<R: Real, B: Backend<R>, K: OnKernel>(n: usize, rolling: bool, k: K) -> Option<K::Out> {
    const C: [usize; 4] = CAPACITIES;
    Some(if n <= C[1] {
        with_rolling::<R, { C[1] }, { C[1] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else if n <= C[2] {
        with_rolling::<R, { C[2] }, { C[2] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else if n <= C[3] {
        with_rolling::<R, { C[3] }, { C[3] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else {
        return None;
    })
}

#[cfg(any(test, fuzzing))]
#[allow(clippy::extra_unused_type_parameters)] // the signature of the full build's `larger`
fn larger<R: Real, B: Backend<R>, K: OnKernel>(_n: usize, _rolling: bool, _k: K) -> Option<K::Out> {
    None
}

/// A world with room for the pairs' rolling histories only when the material has rolling
/// resistance (`PR` = `P`; otherwise nothing is stored for it).
fn with_rolling<R: Real, const N: usize, const P: usize, B: Backend<R>, K: OnKernel>(rolling: bool, k: K) -> K::Out {
    if rolling {
        k.on::<R, N, P, B, P>()
    } else {
        k.on::<R, N, P, B, 0>()
    }
}
