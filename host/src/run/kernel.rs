//! The kernel a job runs on: the world type for its precision, square-root backend, size and
//! rolling resistance, picked once ([`OnKernel`]: run it, or build a step-by-step cell's
//! world), and the thread the run steps in.

use dimdem_core::{Backend, Libm, Micromath, Real};

use crate::cell::CellWorld;
use crate::error::InputError;
use crate::scene::{Math, Precision};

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

/// The world of a step-by-step cell.
struct BuildCell<'j> {
    job: &'j Job,
}

impl OnKernel for BuildCell<'_> {
    type Out = Result<Box<dyn CellWorld>, InputError>;
    fn on<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(self) -> Self::Out {
        Ok(simulate::boxed::<R, N, P, B, PR>(self.job)?)
    }
}

/// Runs `job` on the kernel its scene asks for, in a thread of its own (the world is on the heap;
/// the thread keeps the driver's frames off the caller's stack, whatever it is).
pub(super) fn run_on_kernel(job: Job, attached: Attached<'_, '_>) -> Result<Outcome, Failure> {
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("dimdem-run".into())
            .stack_size(RUN_STACK)
            .spawn_scoped(s, move || on_kernel(&job, Simulate { job: &job, attached })?)
            .map_err(|e| Failure::from(InputError::new(format!("cannot start the run thread: {e}"))))?
            .join()
            .unwrap_or_else(|_| Err(InputError::new("the run thread panicked").into()))
    })
}

/// The world of a step-by-step cell for `job` (its particles, or its checkpoint's state), on
/// the heap.
pub(crate) fn build_cell_world(job: &Job) -> Result<Box<dyn CellWorld>, InputError> {
    on_kernel(job, BuildCell { job })?
}

fn on_kernel<K: OnKernel>(job: &Job, k: K) -> Result<K::Out, InputError> {
    match (job.resolved.precision, job.resolved.math) {
        (Precision::F64, Math::Libm) => by_size::<f64, Libm, K>(job, k),
        (Precision::F32, Math::Libm) => by_size::<f32, Libm, K>(job, k),
        (Precision::F32, Math::Micromath) => by_size::<f32, Micromath, K>(job, k),
        // the scene's checks refuse it; a typed error all the same
        (Precision::F64, Math::Micromath) => Err(InputError::new("math = \"micromath\" needs precision = \"f32\"")),
    }
}

fn by_size<R: Real, B: Backend<R>, K: OnKernel>(job: &Job, k: K) -> Result<K::Out, InputError> {
    let n = job.resume.as_ref().map_or(job.particles.len(), |r| r.header.count);
    const C: [usize; 4] = CAPACITIES;
    let rolling = job.resolved.params.material.has_rolling_resistance();
    Ok(if n <= C[0] {
        with_rolling::<R, { C[0] }, { C[0] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else if n <= C[1] {
        with_rolling::<R, { C[1] }, { C[1] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else if n <= C[2] {
        with_rolling::<R, { C[2] }, { C[2] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else if n <= C[3] {
        with_rolling::<R, { C[3] }, { C[3] * PAIRS_PER_PARTICLE }, B, K>(rolling, k)
    } else {
        let msg = format!("{n} particles exceed the largest capacity {}", C[3]);
        return Err(InputError::at(&job.resolved.source, None, None, msg));
    })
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
